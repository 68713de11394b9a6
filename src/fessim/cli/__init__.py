"""The `fessim` command line: one Typer app over the layers below."""
