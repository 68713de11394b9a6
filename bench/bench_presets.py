"""Every controller preset on its exercise's default scenario: the comparison tables.

    python bench/bench_presets.py [--exercise cycling|rowing] [--duration S] [--workers 2]
                                  [--stimulation MODEL ...] [--out runs/presets] [NAME ...]

Each run's wall time is measured inside its own process (one core each with --workers 2 on a
2-core machine). Prints a Markdown table, one row per preset and stimulation model (default:
excitation only); under an FES model it adds the mean pulse width and current sent and the share
of firing steps at saturation. Each run's folder lands under --out.
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import fessim
from fessim.controllers.aliases import distinct_presets
from fessim.controllers.presets import PRESETS
from fessim.controllers.rowing_presets import ROWING_PRESETS
from fessim.stimulation import MODELS

COLUMNS = [
    ("status", "status", None), ("t1 mean (deg/s)", "t1_mean_velocity_deg_s", 1),
    ("t1 max err (deg/s)", "t1_max_error_deg_s", 1), ("t1 RMSE (deg/s)", "t1_rmse_deg_s", 1),
    ("t2 mean (deg/s)", "t2_mean_velocity_deg_s", 1), ("t2 max err (deg/s)", "t2_max_error_deg_s", 1),
    ("t2 RMSE (deg/s)", "t2_rmse_deg_s", 1), ("rise (s)", "rise_time_s", 3),
    ("overshoot (deg/s)", "overshoot_deg_s", 1),
]
ROWING_COLUMNS = [
    ("status", "status", None), ("max seat velocity (m/s)", "max_seat_velocity_m_s", 3),
    ("strokes", "strokes", 0), ("strokes/min", "strokes_per_minute", 2),
    ("peak knee moment (N m)", "peak_knee_limit_moment_r_n_m", 0), ("efficiency 4-9 s (%)", "efficiency_percent", 2),
]
GROUPS = {"cycling": ["Q", "H", "G"], "rowing": ["Q", "H"]}


FES_COLUMNS = [("pulse width (us)", "pulse_width_mean_us", 0), ("current (mA)", "current_mean_ma", 1),
               ("at saturation (%)", "saturated_percent", 1)]


def run_one(exercise: str, name: str, stimulation: str, duration_s: float | None,
            out: Path) -> tuple[str, str, str, dict, float]:
    data = {"exercise": exercise, "controller": {"name": name}, "stimulation": {"model": stimulation}}
    if duration_s is not None:
        data["duration_s"] = duration_s
    run = fessim.simulate(fessim.build_scenario(data), out_dir=out / stimulation / name)
    metrics = dict(run.metrics)
    if "saturated_fraction" in metrics:
        metrics["saturated_percent"] = 100 * metrics["saturated_fraction"]
    return name, stimulation, run.status, metrics, run.wall_time_s


def cell(value, digits) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}" if digits is not None else str(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("names", nargs="*")
    parser.add_argument("--exercise", choices=["cycling", "rowing"], default="cycling")
    parser.add_argument("--duration", type=float, default=None, help="default: the exercise's (30 s, 10 s)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--stimulation", action="append", choices=list(MODELS),
                        help="stimulation model, repeatable (default: excitation)")
    parser.add_argument("--out", type=Path, default=Path("runs/presets"))
    args = parser.parse_args()
    presets = PRESETS if args.exercise == "cycling" else ROWING_PRESETS
    names = args.names or list(distinct_presets(presets))
    models = args.stimulation or ["excitation"]
    columns = (COLUMNS if args.exercise == "cycling" else ROWING_COLUMNS) + (
        FES_COLUMNS if set(models) != {"excitation"} else [])
    groups = GROUPS[args.exercise]
    jobs = [(name, model) for name in names for model in models]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(run_one, [args.exercise] * len(jobs), [n for n, _ in jobs], [m for _, m in jobs],
                                [args.duration] * len(jobs), [args.out] * len(jobs)))
    header = ["preset", "stimulation"] + [c[0] for c in columns] + [
        f"{kind} avg / nonzero" for kind in groups] + ["wall (s)"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for name, model, status, metrics, wall_s in results:
        values = [name, model] + [status if key == "status" else cell(metrics.get(key), digits)
                                  for _, key, digits in columns]
        for kind in groups:
            mean, nonzero = metrics.get(f"stim_mean_{kind}"), metrics.get(f"stim_nonzero_mean_{kind}")
            values.append("-" if mean is None else f"{mean:.3f} / {nonzero:.3f}")
        values.append(f"{wall_s:.1f}")
        print("| " + " | ".join(values) + " |")


if __name__ == "__main__":
    main()
