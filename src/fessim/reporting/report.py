"""The study report: Figure 5.8-style bar charts, every run's time series, one HTML page.

Bar charts: one panel per metric, a group of bars per controller, one colour per environment,
one figure per subject and section; the sections and their panels are each exercise's
(Exercise.report_sections). Everything is read from the study's summary table and run folders.
With animations, each run's figure has a short animation beside it: its last ANIMATION_S seconds
at ANIMATION_FPS (fessim.reporting.animation), in report/<run>.gif.
"""

from __future__ import annotations

import html
import math
import multiprocessing
import os
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Callable

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from fessim.analysis.figures import QUICK_PNG, plot_energetics
from fessim.exercises import exercise_for
from fessim.exercises.registry import DEFAULT_EXERCISE
from fessim.reporting.animation import AnimationError, animate
from fessim.store.results_folder import ResultsFolder
from fessim.store.study_folder import StudyFolder

SUMMARY_COLUMNS = ("run", "controller", "environment", "subject", "seed", "status", "reason")
ANIMATION_S = 3.0  # the end of each run, animated in the report
ANIMATION_FPS = 10.0
POOL_FROM_FIGURES = 8  # fewer are drawn here: the pool's start would cost more than it saves


def bar_chart(table: pd.DataFrame, panels: list[tuple[str, str]], title: str, path: Path) -> bool:
    """Grouped bars (controllers x environments) per metric; False when no panel has data."""
    panels = [(column, label) for column, label in panels if column in table and table[column].notna().any()]
    if not panels:
        return False
    controllers = list(dict.fromkeys(table.controller))
    environments = list(dict.fromkeys(table.environment))
    columns = 2 if len(panels) > 1 else 1
    rows = math.ceil(len(panels) / columns)
    legend_columns = min(len(environments), 5)
    legend_in = 0.3 + 0.22 * math.ceil(len(environments) / legend_columns)  # below the panels: covers no bar
    figure = Figure(figsize=(6.5 * columns, 2.8 * rows + legend_in))
    axes = figure.subplots(rows, columns, squeeze=False)
    width = 0.8 / len(environments)
    colours = environment_colours(len(environments))
    means = table.groupby(["controller", "environment"], sort=False)[[column for column, _ in panels]].mean()
    means = means.reindex(pd.MultiIndex.from_product([controllers, environments]))  # a missing pair: NaN, no bar
    for axis, (column, label) in zip(axes.flat, panels):
        heights = means[column].to_numpy(dtype=float).reshape(len(controllers), len(environments))
        for e in range(len(environments)):
            left = np.arange(len(controllers)) + (e - len(environments) / 2) * width
            axis.add_collection(_bars(left, width, heights[:, e], colours(e)))
        axis.autoscale_view()
        axis.set_xticks(np.arange(len(controllers)), controllers, fontsize="small",
                        rotation=25 if len(controllers) > 4 else 0, ha="right" if len(controllers) > 4 else "center")
        axis.set_title(label, fontsize="medium")
    for axis in list(axes.flat)[len(panels):]:
        axis.set_visible(False)
    figure.legend([Patch(color=colours(e)) for e in range(len(environments))], environments, loc="lower center",
                  ncols=legend_columns, fontsize="small", frameon=False)
    figure.suptitle(title)
    figure.tight_layout(rect=(0, legend_in / figure.get_size_inches()[1], 1, 1))
    figure.savefig(path, dpi=110, pil_kwargs=QUICK_PNG)
    return True


def _bars(left: np.ndarray, width: float, heights: np.ndarray, colour) -> PolyCollection:
    """Bars from 0 to each finite height, one artist for all (a Rectangle each costs matplotlib about 1 ms
    to add and draw: most of a 6-panel chart of 99 bars)."""
    shown = np.isfinite(heights)
    x0, x1, y = left[shown], left[shown] + width, heights[shown]
    corners = np.stack([np.stack([x0, np.zeros_like(y)], 1), np.stack([x0, y], 1), np.stack([x1, y], 1),
                        np.stack([x1, np.zeros_like(y)], 1)], axis=1)
    bars = PolyCollection(corners, facecolors=colour, edgecolors="none")
    bars.sticky_edges.y.append(0.0)  # the axis starts at the bars' base, as Axes.bar's do
    return bars


def environment_colours(count: int):
    """`count` distinct colours: tab10, tab20 beyond 10, evenly spaced viridis beyond 20."""
    if count <= 10:
        return matplotlib.colormaps["tab10"]
    if count <= 20:
        return matplotlib.colormaps["tab20"]
    cmap = matplotlib.colormaps["viridis"]
    return lambda e: cmap(e / (count - 1))


class ReportError(ValueError):
    """A study folder holds no summary table the report can read; the message is one line."""


def read_summary(study_dir: Path) -> pd.DataFrame:
    """The study's summary table (summary.parquet, else summary.csv); ReportError says why none is readable."""
    study_dir = Path(study_dir)
    problems = []
    for suffix, read in (("parquet", pd.read_parquet), ("csv", pd.read_csv)):
        path = StudyFolder(study_dir).summary_path(suffix)
        name = path.name
        try:
            table = read(path)
        except FileNotFoundError:
            problems.append(f"no {name}")
            continue
        except Exception as error:  # noqa: BLE001 - any unreadable file: try the other, then say so
            problems.append(f"{name} is unreadable ({type(error).__name__})")
            continue
        missing = [column for column in SUMMARY_COLUMNS if column not in table]
        if not missing:
            return table
        problems.append(f"{name} lacks the column {missing[0]!r}")
    raise ReportError(f"{study_dir}: {'; '.join(problems)}: run `fessim study` on it first")


def verified(study_dir: Path, table: pd.DataFrame) -> pd.DataFrame:
    """The table with every completed run whose folder no longer holds the files it wrote (truncated,
    replaced, missing) marked 'unreadable', with why: the report shows it but reads none of it."""
    table = table.astype({"status": object, "reason": object})
    for index, row in table[table.status == "completed"].iterrows():
        content, why_not = StudyFolder(study_dir).run(row.run).finished()
        if content is None:
            table.loc[index, ["status", "reason"]] = ["unreadable", why_not]
    return table


def exercise_panels(study_dir: Path, table: pd.DataFrame) -> list[tuple[str, list[tuple[str, str]]]]:
    """(section name, its panels) of the report sections of each exercise the study's runs ran
    (Exercise.report_sections), read from the runs' scenario.toml; a section two exercises share
    (e.g. stimulation) once, with both's panels."""
    names = set()
    for run in table[table.status == "completed"].run:
        path = StudyFolder(study_dir).run_path(run) / "scenario.toml"
        if path.is_file():
            names.add(tomllib.loads(path.read_text()).get("exercise", DEFAULT_EXERCISE))
    sections: dict[str, list[tuple[str, str]]] = {}
    for name in sorted(names):
        try:
            exercise = exercise_for(name)
        except ValueError:  # its code is no longer where the run found it: its figures still show
            continue
        for section, panels in exercise.report_sections().items():
            shared = sections.setdefault(section, [])
            shared += [panel for panel in panels if panel not in shared]
    return list(sections.items())


def run_animation(folder: ResultsFolder, out: Path) -> str:
    """The run's last ANIMATION_S seconds animated into `out`: the HTML that shows it, or why not."""
    content, _ = folder.read_metrics()
    end_s = float(content.get("simulated_time_s") or 0.0) if isinstance(content, dict) else 0.0
    try:
        animate(folder.path, out, fps=ANIMATION_FPS, start_s=end_s - ANIMATION_S if end_s > ANIMATION_S else None)
    except AnimationError as error:
        return f"<p>no animation: {html.escape(str(error))}</p>"
    return f"<img src='report/{out.name}'>"


def write_report(study_dir: Path, table: pd.DataFrame, title: str = "fessim study", claims_html: str = "",
                 animations: bool = False) -> Path:
    """Draw the bar charts per subject and write report.html beside them, after claims_html (the
    thesis claims' table, when there is one); return its path. animations: a short one of each
    run beside its figure.

    Runs whose files are not as they were written are listed as unreadable and left out."""
    study_dir = Path(study_dir)
    table = verified(study_dir, table)
    figures_dir = study_dir / "report"
    figures_dir.mkdir(exist_ok=True)
    sections = [claims_html] if claims_html else []
    counts = table.status.value_counts().to_dict()
    sections.append("<h2>Runs</h2><p>" + ", ".join(f"{n} {s}" for s, n in counts.items()) + "</p>")
    failed = table[table.status != "completed"]
    if len(failed):
        sections.append("<ul>" + "".join(
            f"<li>{html.escape(f'{r.controller} / {r.environment} / {r.subject} / seed {r.seed}')}: "
            f"{html.escape(str(r.status))}, {html.escape(str(r.reason))}</li>" for r in failed.itertuples()) + "</ul>")
    readable = table[table.status != "unreadable"]
    figures = []  # (heading, path, function, its arguments): drawn together below
    for subject in dict.fromkeys(readable.subject):
        part = readable[readable.subject == subject]
        for name, panels in exercise_panels(study_dir, part):
            path = figures_dir / f"{_slug(subject)}-{name}.png"
            figures.append((f"{name}: subject {subject}", path, bar_chart,
                            (part, panels, f"{name}, subject {subject}", path)))
    for (subject, environment), part in table[table.status == "completed"].groupby(["subject", "environment"], sort=False):
        path = figures_dir / f"{_slug(subject)}-{_slug(environment)}-energetics.png"
        figures.append((f"energetics: subject {subject}, {environment}", path, energetics_figure,
                        (study_dir, {r.controller: r.run for r in part.itertuples()}, path)))
    drawn = draw_all([(function, arguments) for _, _, function, arguments in figures])
    sections += [f"<h2>{html.escape(heading)}</h2><img src='report/{path.name}'>"
                 for (heading, path, _, _), shown in zip(figures, drawn) if shown]
    cells = "".join(
        f"<figure><a href='runs/{r.run}/figure.png'><img src='runs/{r.run}/figure.png'></a>"
        + (run_animation(StudyFolder(study_dir).run(r.run), figures_dir / f"{_slug(r.run)}.gif") if animations else "")
        + f"<figcaption>{html.escape(f'{r.controller} / {r.environment} / {r.subject} / seed {r.seed} ({r.status})')}"
        "</figcaption></figure>" for r in readable.itertuples() if (StudyFolder(study_dir).run_path(r.run) / "figure.png").exists())
    sections.append(f"<h2>Every run (Figure 5.7 layout)</h2><div class='grid'>{cells}</div>")
    page = study_dir / "report.html"
    page.write_text(f"""<!doctype html><html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1400px;margin:auto}}img{{max-width:100%}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 8px;vertical-align:top}}
.yes{{background:#d8f5d0}}.no{{background:#f8d4d0}}.unknown{{background:#eee}}
.grid{{display:grid;grid-template-columns:repeat(3,1fr);gap:8px}}figure{{margin:0}}</style></head>
<body><h1>{html.escape(title)}</h1>{''.join(sections)}</body></html>
""")
    return page


def energetics_figure(study_dir: Path, runs: dict[str, str], path: Path) -> bool:
    """plot_energetics of the runs (run folder name by controller) that hold a trace; False when none has energetics."""
    folders = {controller: StudyFolder(study_dir).run(run) for controller, run in runs.items()}
    return plot_energetics({controller: folder.trace() for controller, folder in folders.items() if folder.has_trace()},
                           path)


def draw_all(jobs: list[tuple[Callable, tuple]]) -> list:
    """Each job's function(*arguments), in order; from POOL_FROM_FIGURES jobs on, in one process per core (a
    report's figures are independent, and each costs matplotlib 0.3-1 s; the pool's start, about 2 s, is paid
    once)."""
    processes = min(len(jobs), os.cpu_count() or 1)
    if processes < 2 or len(jobs) < POOL_FROM_FIGURES:
        return [function(*arguments) for function, arguments in jobs]
    context = multiprocessing.get_context("forkserver")  # no fork of a process that ran Dask's threads
    context.set_forkserver_preload([__name__])
    with ProcessPoolExecutor(processes, mp_context=context) as pool:
        return list(pool.map(_call, jobs))


def _call(job: tuple[Callable, tuple]):
    function, arguments = job
    return function(*arguments)


def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() else "-" for ch in str(text)).strip("-") or "subject"
