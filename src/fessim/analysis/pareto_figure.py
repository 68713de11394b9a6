"""The figures of a multi-objective tuning: the front as pairwise scatters of its objectives, with
reference points marked, and the hypervolume per generation."""

from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib
import pandas as pd
from matplotlib.figure import Figure

MARKERS = ("*", "P", "X", "D", "^", "v")


def plot_front(evaluations: pd.DataFrame, front: pd.DataFrame, names: list[str], path: Path,
               marked: pd.DataFrame | None = None, title: str = "") -> None:
    """One panel per pair of objectives (their own values and units): every evaluation in grey,
    the front coloured by the first objective, each row of `marked` (a 'label' column and the
    objective columns) as a large symbol."""
    pairs = list(itertools.combinations(names, 2))
    columns = min(len(pairs), 3)
    rows = -(-len(pairs) // columns)
    figure = Figure(figsize=(4.6 * columns, 4.0 * rows))
    axes = figure.subplots(rows, columns, squeeze=False)
    ok = evaluations[evaluations.status == "ok"]
    colours = matplotlib.colormaps["tab10"]
    for axis, (x, y) in zip(axes.flat, pairs):
        axis.scatter(ok[x], ok[y], s=8, color="0.78", label="every evaluation")
        points = axis.scatter(front[x], front[y], s=22, c=front[names[0]], cmap="viridis",
                              edgecolors="black", linewidths=0.4, label="front")
        for i, row in enumerate((marked if marked is not None else pd.DataFrame()).itertuples(index=False)):
            values = row._asdict()
            axis.scatter([values[x]], [values[y]], s=170, marker=MARKERS[i % len(MARKERS)], color=colours(i + 1),
                         edgecolors="black", linewidths=0.6, label=values["label"], zorder=5)
        axis.set_xlabel(x)
        axis.set_ylabel(y)
        axis.grid(alpha=0.3)
    for axis in list(axes.flat)[len(pairs):]:
        axis.set_visible(False)
    figure.colorbar(points, ax=axes.flat[len(pairs) - 1], label=names[0])
    axes.flat[0].legend(fontsize="small", loc="best")
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=110)


def plot_hypervolume(history: pd.DataFrame, path: Path) -> None:
    """The hypervolume of the front so far per generation (normalised objectives, reference 1.1)."""
    figure = Figure(figsize=(6, 3.6))
    axis = figure.subplots()
    axis.plot(history.generation + 1, history.hypervolume, "o-")
    axis.set_xlabel("generation")
    axis.set_ylabel("hypervolume (normalised objectives)")
    axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
