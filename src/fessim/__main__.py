"""`python -m fessim` runs the command line, as the `fessim` command does."""

from fessim.cli import main

main()
