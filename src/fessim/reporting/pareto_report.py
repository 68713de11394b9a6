"""`fessim report TUNING_DIR` for a multi-objective tuning: the front's figure, the hypervolume per
generation, the reference points and the front's table, on one HTML page."""

from __future__ import annotations

import html
import json
from pathlib import Path

import pandas as pd

from fessim.reporting.report import ReportError


def is_pareto_tuning(folder: Path) -> bool:
    """Whether the folder holds a finished multi-objective tuning (its pareto.json)."""
    return (Path(folder) / "pareto.json").is_file()


def front_table(folder: Path) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """(pareto.json, the front's parameters and objectives sorted by the first objective, markers.csv)."""
    folder = Path(folder)
    try:
        summary = json.loads((folder / "pareto.json").read_text(encoding="utf-8"))
        front = pd.read_parquet(folder / "pareto.parquet")
        markers = pd.read_csv(folder / "markers.csv")
    except (OSError, ValueError) as error:
        raise ReportError(f"{folder}: the multi-objective tuning's files are unreadable ({type(error).__name__})") from None
    names = [label.removeprefix("max(").removesuffix(")") for label in summary["objectives"]]
    constrained = [label.split()[0] for label in summary["constraints"]]
    columns = ["generation", "individual", *dict.fromkeys(names + constrained), *summary["parameters"]]
    return summary, front[columns].sort_values(names[0]).reset_index(drop=True), markers


def write_pareto_report(folder: Path) -> Path:
    """report.html beside the tuning's figures; return its path."""
    folder = Path(folder)
    summary, front, markers = front_table(folder)
    hypervolume = ", ".join(f"{v:.4f}" for v in summary["hypervolume"])
    sections = [
        f"<p>{html.escape(summary['optimizer'])} {summary['population']} x {summary['generations']} on the "
        f"{html.escape(summary['engine'])} engine; objectives {html.escape(', '.join(summary['objectives']))}"
        + (f"; constraints {html.escape('; '.join(summary['constraints']))}" if summary["constraints"] else "")
        + f"; {summary['front_size']} of {summary['evaluations']} evaluations on the front.</p>",
        "<h2>Front</h2><img src='pareto.png'>",
        f"<h2>Hypervolume per generation</h2><img src='hypervolume.png'><p>{hypervolume}</p>",
        "<h2>Reference points</h2>" + markers.drop(columns=["run_folder"]).to_html(index=False, float_format="%.4g"),
        "<h2>The front</h2>" + front.to_html(index=False, float_format="%.4g"),
    ]
    page = folder / "report.html"
    page.write_text(f"""<!doctype html><html><head><meta charset="utf-8"><title>fessim tuning {html.escape(folder.name)}</title>
<style>body{{font-family:sans-serif;max-width:1400px;margin:auto}}img{{max-width:100%}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 8px}}</style></head>
<body><h1>fessim tuning {html.escape(folder.name)}</h1>{''.join(sections)}</body></html>
""")
    return page
