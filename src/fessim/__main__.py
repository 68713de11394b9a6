"""`python -m fessim` runs the command line."""

from fessim.cli import app

app(prog_name="fessim")
