"""One table and one figure from several `fessim benchmark controllers` folders (e.g. a matrix run in
parts, or on different base drives): rows in order, each labelled with its folder's base.

    python bench/benchmark_table.py OUT.md OUT.png FOLDER[=LABEL] ...
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from fessim.reporting.benchmark import figure, markdown


def main() -> None:
    md, png, *folders = sys.argv[1:]
    parts = []
    for spec in folders:
        folder, _, label = spec.partition("=")
        table = pd.read_csv(Path(folder) / "benchmark.csv")
        if label:
            table["variation"] = [f"{label} {v}" if v != "default" else label for v in table.variation]
        parts.append(table)
    table = pd.concat(parts, ignore_index=True)
    Path(md).write_text(markdown(table))
    figure(table, Path(png))
    print(markdown(table))


if __name__ == "__main__":
    main()
