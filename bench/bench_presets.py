"""Every controller preset on the default 30 s cycling scenario: the issue's comparison table.

    python bench/bench_presets.py [--duration 30] [--workers 2] [--out runs/presets] [NAME ...]

Each run's wall time is measured inside its own process (one core each with --workers 2 on a
2-core machine). Prints a Markdown table; each run's folder lands under --out.
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import fessim
from fessim.controllers.presets import PRESETS

COLUMNS = [
    ("status", "status", None), ("t1 mean (deg/s)", "t1_mean_velocity_deg_s", 1),
    ("t1 max err (deg/s)", "t1_max_error_deg_s", 1), ("t1 RMSE (deg/s)", "t1_rmse_deg_s", 1),
    ("t2 mean (deg/s)", "t2_mean_velocity_deg_s", 1), ("t2 max err (deg/s)", "t2_max_error_deg_s", 1),
    ("t2 RMSE (deg/s)", "t2_rmse_deg_s", 1), ("rise (s)", "rise_time_s", 3),
    ("overshoot (deg/s)", "overshoot_deg_s", 1),
]
GROUPS = ["Q", "H", "G"]


def run_one(name: str, duration_s: float, out: Path) -> tuple[str, str, dict, float]:
    scenario = fessim.build_scenario({"duration_s": duration_s, "controller": {"name": name}})
    run = fessim.simulate(scenario, out_dir=out / name)
    return name, run.status, run.metrics, run.wall_time_s


def cell(value, digits) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}" if digits is not None else str(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("names", nargs="*", default=[n for n in PRESETS if not n.endswith("@thesis")]
                        + ["qhg-fuzzy@thesis"])
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("runs/presets"))
    args = parser.parse_args()
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(run_one, args.names, [args.duration] * len(args.names),
                                [args.out] * len(args.names)))
    header = ["preset"] + [c[0] for c in COLUMNS] + [
        f"{kind} avg / nonzero" for kind in GROUPS] + ["wall (s)"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for name, status, metrics, wall_s in results:
        values = [name] + [status if key == "status" else cell(metrics.get(key), digits)
                           for _, key, digits in COLUMNS]
        for kind in GROUPS:
            mean, nonzero = metrics.get(f"stim_mean_{kind}"), metrics.get(f"stim_nonzero_mean_{kind}")
            values.append("-" if mean is None else f"{mean:.3f} / {nonzero:.3f}")
        values.append(f"{wall_s:.1f}")
        print("| " + " | ".join(values) + " |")


if __name__ == "__main__":
    main()
