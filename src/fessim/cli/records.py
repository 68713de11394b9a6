"""Tables that stay readable in a narrow terminal: a table when it fits, one block per row when not."""

from __future__ import annotations

from collections.abc import Sequence

from rich.console import Console
from rich.table import Table

WIDE_COLUMNS = 120  # below this many terminal columns a table of many text columns splits its words


def print_records(console: Console, title: str, columns: Sequence[str], rows: Sequence[Sequence[str]],
                  wide_columns: int = WIDE_COLUMNS) -> None:
    """The rows as a table on a console at least `wide_columns` wide; narrower, each row as a block
    headed by its first column, one 'column: value' line per other column, wrapped at words."""
    if console.width >= wide_columns:
        table = Table(title=title)
        for column in columns:
            table.add_column(column)
        for row in rows:
            table.add_row(*row)
        console.print(table)
        return
    console.print(f"[bold]{title}[/bold]")
    for row in rows:
        block = Table.grid(padding=(0, 1))
        block.add_column(no_wrap=True, style="dim")
        block.add_column(overflow="fold")
        for column, value in zip(columns[1:], row[1:]):
            block.add_row(f"  {column}:", value)
        console.print(f"[bold]{row[0]}[/bold]")
        console.print(block)
