"""Before/after table of finished tunings: the scenario's own values against the best found.

    python bench/retune_table.py runs/retune/qh-pi2 runs/retune/att ...

The first individual of a GA tuning is the scenario's own values (for a preset, the thesis's),
so both rows come from the tuning's own run folders. Besides the tuning's cost and the metrics,
each row gives the parts of the exercise's thesis cost over the whole run: for cycling the
velocity error (rad/s summed over samples) and the three balance terms; for rowing the rowing
speed, its seat-speed sum (m/s) and its motion-angle-speed sum (rad/s).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from bench_presets import COLUMNS, ROWING_COLUMNS, cell

from fessim.analysis.fitness import balance_terms, rowing_speed, velocity_error


def cost_parts(trace: pd.DataFrame) -> dict[str, float]:
    """The parts of the exercise's thesis cost over the whole run, named with their units."""
    if "seat_velocity_m_s" in trace:
        speed, seat_sum = -rowing_speed(trace), float(np.abs(trace["seat_velocity_m_s"]).sum())
        return {"rowing speed": speed, "seat speed sum (m/s)": seat_sum, "angle speed sum (rad/s)": speed - seat_sum}
    terms = balance_terms(trace)
    return {"velocity error (rad/s)": velocity_error(trace), "same leg": terms["same_leg"],
            "between legs": terms["between_legs"], "unstimulated samples": terms["unstimulated_samples"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("tunings", nargs="+", type=Path)
    args = parser.parse_args()
    for folder in args.tunings:
        table = pd.read_parquet(folder / "evaluations.parquet")
        rows = {"own values": table.iloc[0], "tuned": table.loc[table["cost"].idxmin()]}
        parts = {label: cost_parts(pd.read_parquet(Path(row["run_folder"]) / "trace.parquet"))
                 for label, row in rows.items()}
        columns = ROWING_COLUMNS if "strokes" in table else COLUMNS
        columns = [c for c in columns if c[1] != "status"]
        header = [folder.name, "cost"] + list(parts["tuned"]) + [c[0] for c in columns]
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for label, row in rows.items():
            values = [label, f"{row['cost']:.1f}"] + [f"{v:.1f}" for v in parts[label].values()]
            values += [cell(row.get(key), digits) for _, key, digits in columns]
            print("| " + " | ".join(values) + " |")
        tuned_names = list(table.columns[2:list(table.columns).index("cost")])
        print("tuned values: " + ", ".join(f"{n} {rows['tuned'][n]:.4g}" for n in tuned_names) + "\n")


if __name__ == "__main__":
    main()
