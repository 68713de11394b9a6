"""How an exercise's measures are shown: the tables `fessim run` prints after a run and the bar
charts `fessim report` draws. Plain data, so exercises need no console or plotting library.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

# A bar chart's panels: (metric, label) each.
Panels = tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class SummaryTable:
    """One table of a run's summary: its title, column headings, rows of formatted cells, and the
    headings of the columns justified right (the others left)."""

    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    right_aligned: tuple[str, ...] = ()


def cell(metrics: Mapping[str, float], key: str, decimals: int = 3) -> str:
    """A metric with three decimals, a count (an int) as it is; '-' when absent or NaN."""
    value = metrics.get(key)
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return "-" if value is None or value != value else f"{value:.{decimals}f}"


def window_span(window_s: tuple[float, float]) -> str:
    """A metric window as its label shows it: (14.0, 19.0) -> '14-19 s'."""
    start_s, end_s = window_s
    return f"{start_s:g}-{end_s:g} s"


def measures_table(title: str, metrics: Mapping[str, float], labels: Mapping[str, str]) -> SummaryTable:
    """One measure a row, labelled, its value right-justified."""
    return SummaryTable(title, ("measure", "value"), tuple((label, cell(metrics, key)) for key, label in labels.items()),
                        right_aligned=("value",))


# The stimulation of each group kind summed over both legs (stim_mean_Q, ...), as cycling's and
# rowing's metrics give it.
BOTH_LEGS_STIMULATION_PANELS: Panels = tuple(
    (f"stim_{which}_{kind}", f"{label} {name} stimulation (both legs)")
    for kind, name in (("Q", "quadriceps"), ("H", "hamstrings"), ("G", "gluteus"))
    for which, label in (("mean", "average"), ("nonzero_mean", "nonzero average")))
