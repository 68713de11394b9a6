"""A long FES session at a glance: cadence, stimulation and force capacity at chosen minutes.

For each run folder, prints per mark (default 0.5, 5 and 10 min): the mean crank velocity (deg/s
and rpm) and reference over the 10 s before the mark, the mean pulse width or current sent while
firing, the share of firing steps at saturation, and each group's force capacity at the mark.

    python bench/session_summary.py RUN_DIR ... [--marks 0.5 5 10] [--window 10]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd


def summary_rows(trace: pd.DataFrame, marks_min: list[float], window_s: float) -> list[dict[str, float]]:
    time_s = trace["time_s"].to_numpy()
    groups = [c.removeprefix("force_capacity_") for c in trace.columns if c.startswith("force_capacity_")]
    rows = []
    for mark_min in marks_min:
        end_s = min(mark_min * 60.0, time_s[-1])
        inside = (time_s > end_s - window_s) & (time_s <= end_s)
        velocity_deg_s = math.degrees(float(trace["crank_velocity_rad_s"].to_numpy()[inside].mean()))
        row = {"minute": end_s / 60.0, "cadence_deg_s": velocity_deg_s, "cadence_rpm": velocity_deg_s / 6.0,
               "reference_deg_s": math.degrees(float(trace["reference_velocity_rad_s"].to_numpy()[inside].mean()))}
        fired = np.concatenate([trace[f"frequency_hz_{g}"].to_numpy()[inside] > 0 for g in groups])
        for column in ("pulse_width_us", "current_ma"):
            sent = np.concatenate([trace[f"{column}_{g}"].to_numpy()[inside] for g in groups])[fired]
            row[column] = float(sent.mean()) if sent.size else 0.0
        command = np.concatenate([trace[f"stim_{g}"].to_numpy()[inside] for g in groups])[fired]
        row["saturated_percent"] = 100.0 * float(np.mean(command >= 1.0)) if command.size else 0.0
        at_mark = int(np.searchsorted(time_s, end_s, side="right")) - 1
        for group in groups:
            row[f"capacity_{group}"] = float(trace[f"force_capacity_{group}"].iloc[at_mark])
        rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--marks", nargs="+", type=float, default=[0.5, 5.0, 10.0], help="minutes")
    parser.add_argument("--window", type=float, default=10.0, help="averaging window before each mark (s)")
    args = parser.parse_args()
    for folder in args.runs:
        rows = summary_rows(pd.read_parquet(folder / "trace.parquet"), args.marks, args.window)
        print(f"\n{folder}")
        header = list(rows[0])
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for row in rows:
            print("| " + " | ".join(f"{row[k]:.3f}" if "capacity" in k else f"{row[k]:.1f}" for k in header) + " |")


if __name__ == "__main__":
    main()
