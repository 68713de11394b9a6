"""Synthetic study folders on which every thesis claim fails, so that every reason runs.

Every value is chosen by hand to break its claim (the comments say how); the traces hold only the
columns the reasons read.
"""

from pathlib import Path

import pandas as pd

QH = ("qh-manual", "qh-pi1", "qh-pi2")
QHG = ("qhg-pi", "qhg-pid", "qhg-fuzzy", "qhg-pi-osc")
BUSHINGS = tuple(f"bushing {n}" for n in range(1, 6))
FATIGUE = ("fatigue T_r 30 s", "fatigue T_r 60 s", "fatigue T_f 3 s")
ROWING = ("constant-0.25", "constant-0.50", "constant-0.75", "att", "att-amp", "att-osc", "att-osc-amp",
          "att-osc re-tuned")


def _run(controller: str, environment: str, subject: str, **metrics) -> dict:
    key = f"{controller}-{environment}-{subject}".replace(" ", "_")
    return {"run": key, "controller": controller, "environment": environment, "subject": subject, "seed": 0,
            "status": "completed", "reason": None, **metrics}


def _cycling_metrics(controller: str, environment: str) -> dict:
    metrics = {"overshoot_deg_s": 20.0, "rise_time_s": 0.1, "t1_max_error_deg_s": 10.0, "t2_max_error_deg_s": 10.0,
               "t1_rmse_deg_s": 3.0, "t2_rmse_deg_s": 3.0, "t1_rmse_rad_s": 0.05, "t1_mean_velocity_deg_s": 200.0,
               "t2_mean_velocity_deg_s": 300.0, "stim_mean_Q": 0.2, "stim_nonzero_mean_Q": 0.5,
               "stim_mean_RQ": 0.1, "stim_nonzero_mean_RQ": 0.4}
    if controller in ("qh-manual", "qh-pi1"):  # 30 with torque: at or below 50
        metrics["overshoot_deg_s"] = 30.0 if environment == "torque" else 60.0
    if controller == "qh-pi2":
        metrics["overshoot_deg_s"] = 60.0  # not below 50
        if environment == "none":  # smaller than QH-Manual with torque, and than QH-PI 1 in one of 8
            metrics["t1_max_error_deg_s"] = 8.0
    if controller == "qhg-pi-osc":
        metrics["overshoot_deg_s"] = 40.0  # above 30, and above QHG-Fuzzy's
        if environment == "torque":  # 12 > 1.1 x QHG-PI's 10
            metrics["t2_max_error_deg_s"] = 12.0
    if controller == "qhg-fuzzy" and environment == "none":
        metrics["overshoot_deg_s"] = 15.0
    if controller == "qhg-pid":
        metrics["rise_time_s"] = 0.2
    if controller == "qhg-fuzzy" and environment == "torque":  # slower than QHG-PID
        metrics["rise_time_s"] = 0.3
    if controller == "qhg-pi" and environment in BUSHINGS:  # falls from no load to bushing 1
        n = int(environment[-1])
        metrics.update(t1_max_error_deg_s=[9.0, 11.0, 12.0, 13.0, 14.0][n - 1],
                       stim_mean_Q=[0.19, 0.21, 0.22, 0.23, 0.24][n - 1],
                       t1_mean_velocity_deg_s=[201.0, 199.0, 198.0, 197.0, 196.0][n - 1])
    if controller == "qhg-fuzzy" and environment in BUSHINGS:  # falls steadily
        metrics["t1_mean_velocity_deg_s"] = 200.0 - int(environment[-1])
    if controller == "qh-manual" and environment == "fatigue T_r 60 s":
        metrics["stim_mean_Q"] = 0.19
    if controller == "qh-manual" and environment == "fatigue T_f 3 s":
        metrics["t1_max_error_deg_s"] = 8.0
    return metrics


def cycling_summary() -> pd.DataFrame:
    rows = [_run(c, e, "1.80 m", **_cycling_metrics(c, e))
            for c in QH + QHG for e in ("none", "noise", "torque", *BUSHINGS, *FATIGUE)]
    rows += [_run(c, e, h, **_cycling_metrics(c, e))
             for c in ("qhg-pi", "qhg-pi-osc", "qhg-fuzzy") for e in ("none", "torque") for h in ("1.70 m", "1.90 m")]
    return pd.DataFrame(rows)


def rowing_summary() -> pd.DataFrame:
    values = {  # max seat velocity, strokes/min, strokes, nonzero Q, nonzero H, efficiency %, work, metabolic
        "constant-0.25": (0.3, 12.0, 2, 0.25, 0.25, 2.0, 0.5, 10.0),
        "constant-0.50": (0.5, 18.0, 3, 0.5, 0.5, 2.5, 0.8, 15.0),
        "constant-0.75": (0.4, 15.0, 3, 0.75, 0.75, 3.0, 1.0, 20.0),
        "att": (0.45, 18.0, 3, 0.6, 0.6, 5.0, 1.0, 20.0),
        "att-amp": (0.6, 12.0, 2, 0.55, 0.55, 6.0, 1.1, 18.0),
        "att-osc": (0.35, 12.0, 2, 0.3, 0.3, 4.0, 1.2, 24.0),
        "att-osc-amp": (0.3, 15.0, 2, 0.2, 0.2, 3.0, 0.9, 30.0),
        "att-osc re-tuned": (0.5, 24.0, 4, 0.4, 0.4, 7.0, 1.5, 21.0),
    }
    names = ("max_seat_velocity_m_s", "strokes_per_minute", "strokes", "stim_nonzero_mean_Q", "stim_nonzero_mean_H",
             "efficiency_percent", "work_rate_w_kg", "metabolic_rate_w_kg")
    return pd.DataFrame([_run(c, "none", "base", **dict(zip(names, v))) for c, v in values.items()])


def _write_trace(study_dir: Path, run: str, columns: dict) -> None:
    folder = Path(study_dir) / "runs" / run
    folder.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(columns).to_parquet(folder / "trace.parquet")


def cycling_study(study_dir: Path) -> pd.DataFrame:
    """The cycling summary, and in study_dir the traces and the scenario.toml its reasons read."""
    table = cycling_summary()
    first = Path(study_dir) / "runs" / table.run.iloc[0]
    first.mkdir(parents=True, exist_ok=True)
    (first / "scenario.toml").write_text('[equipment]\npreset = "lab-2016"\ndrivetrain_inertia_kg_m2 = 2.0\n')
    time_s = [0.0, 10.0, 15.0, 19.0, 25.0]
    _write_trace(study_dir, "qhg-pi-osc-none-1.80_m",  # peaks at 4 rad/s = 229 deg/s before 20 s
                 {"time_s": time_s, "oscillator_velocity_rad_s": [0.0, 4.0, 3.5, 3.0, 9.0]})
    _write_trace(study_dir, "qhg-pi-osc-bushing_3-1.80_m",  # in t1 (14-19 s): -12 and -14 N m
                 {"time_s": time_s, "load_torque_n_m": [0.0, -5.0, -12.0, -14.0, -30.0]})
    _write_trace(study_dir, "qh-manual-fatigue_T_r_30_s-1.80_m", {"time_s": time_s, "fatigue_RQ": [0.0, 0.01, 0.02, 0.03, 0.04],
                                                               "fatigue_LQ": [0.0, 0.0, 0.01, 0.02, 0.05]})
    _write_trace(study_dir, "qh-manual-fatigue_T_f_3_s-1.80_m", {"time_s": time_s, "fatigue_RQ": [0.0, 0.2, 0.4, 0.5, 0.6]})
    return table
