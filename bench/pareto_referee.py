"""The front of a multi-objective tuning run on a fast engine, run again on OpenSim (the referee), with
the reference points: is each front point still non-dominated by the thesis preset on OpenSim?

    python bench/pareto_referee.py TUNING_DIR [--points N] [--workers 2]

--points N re-runs N points spread along the front (sorted by its first objective; default all).
Writes TUNING_DIR/referee_front.csv (each point's objectives on both engines and whether the thesis
preset dominates it on each) and prints it with the wall and CPU time of the OpenSim runs.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from fessim.config.scenario import load_scenario
from fessim.execution.pareto_run import evaluated_scenario, measured_run, reference_points
from fessim.execution.study import compute_runs, dask_client
from fessim.execution.tuning_run import with_parameters
from fessim.store.study_folder import StudyFolder
from fessim.tuning.nondominated import dominates
from fessim.tuning.objectives import parse_objective


def on_opensim(scenario):
    return scenario.model_copy(update={"simulation": scenario.simulation.model_copy(update={"engine": "opensim"})})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tuning_dir", type=Path)
    parser.add_argument("--points", type=int, default=None)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    folder = args.tuning_dir
    summary = json.loads((folder / "pareto.json").read_text())
    objectives = [parse_objective(label) for label in summary["objectives"]]
    names = [o.name for o in objectives]
    front = pd.read_parquet(folder / "pareto.parquet").sort_values(names[0]).reset_index(drop=True)
    if args.points and args.points < len(front):
        front = front.iloc[np.unique(np.linspace(0, len(front) - 1, args.points).round().astype(int))].reset_index(drop=True)
    scenario = load_scenario(folder / "scenario.toml")
    evaluated = on_opensim(evaluated_scenario(scenario, names))
    points = reference_points(evaluated)
    thesis_label = next(label for label in points if label.startswith("thesis preset"))
    scenarios = [with_parameters(evaluated, {p: float(row[p]) for p in summary["parameters"]}) for _, row in front.iterrows()]
    scenarios += list(points.values())
    study = StudyFolder(folder)
    folders = [study.run_of(s).path for s in scenarios]
    started = time.perf_counter()
    with dask_client(workers=args.workers) as client:
        computed = compute_runs(client, list(zip(scenarios, folders)), lambda f: None, "auto")
    wall_s = time.perf_counter() - started
    measured = [measured_run(f, names) for f in folders]
    run_wall_s = sum(json.loads((f / "metrics.json").read_text()).get("wall_time_s") or 0.0 for f in folders)
    reference = dict(zip(points, measured[len(front):]))
    markers = pd.read_csv(folder / "markers.csv").set_index("label")

    def minimised(values):
        return np.array([o.minimised(values[o.name]) for o in objectives])

    thesis_opensim = minimised(reference[thesis_label].values)
    thesis_fast = minimised(markers.loc[thesis_label])
    rows = []
    for (_, row), result in zip(front.iterrows(), measured):
        record = {"generation": int(row.generation), "individual": int(row.individual)}
        record.update({f"{n}_{summary['engine']}": float(row[n]) for n in names})
        if result.values is None:
            record.update(status="failed", reason=result.reason)
        else:
            record.update({f"{n}_opensim": result.values[n] for n in names})
            record.update(status="ok", dominated_by_thesis_opensim=dominates(thesis_opensim, minimised(result.values)))
        record["dominated_by_thesis_" + summary["engine"]] = dominates(thesis_fast, minimised(row))
        rows.append(record)
    table = pd.DataFrame(rows)
    table.to_csv(folder / "referee_front.csv", index=False)
    pd.set_option("display.width", 200)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    for label, result in reference.items():
        print(f"{label} on OpenSim: " + (", ".join(f"{n} {result.values[n]:.4g}" for n in names)
                                         if result.values else f"failed: {result.reason}"))
    ok = table[table.status == "ok"]
    print(f"{len(ok)} of {len(table)} front points re-run on OpenSim; dominated by the thesis preset there: "
          f"{int(ok.dominated_by_thesis_opensim.sum())}; {computed} OpenSim runs computed in {wall_s:.0f} s wall "
          f"on {args.workers} workers, {run_wall_s:.0f} s summed over the runs")


if __name__ == "__main__":
    main()
