"""`fessim calibrate` on a ride fessim simulated with hidden values: the recovery table of README
"Calibrating to a recorded ride".

The SCI rider on the ergometer (brake 2 N m), QHG-PI at 35 rpm under ding2007, on the reduced engine,
with hidden strengths and fatigue factor; the cadence gets a sensor's uniform +-0.5 rpm noise. The fit
starts from the sci preset (0.34 each, 1.66).

    python bench/calibration_recovery.py [DURATION_S]    # default 40 s
"""

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import tomli_w

import fessim
from fessim.analysis.metrics import RAD_S_TO
from fessim.execution.calibrate import calibrate

HIDDEN = {"Q": 0.30, "H": 0.40, "G": 0.28}
HIDDEN_FATIGUE = 2.2
SCENARIO = {"subject": {"rider": "sci"},
            "equipment": {"preset": "ergometer", "resistance": "ergometer", "resistance_n_m": 2.0},
            "stimulation": {"model": "ding2007"}, "controller": {"name": "qhg-pi"},
            "reference": {"kind": "step", "initial_velocity_deg_s": 210.0, "final_velocity_deg_s": 210.0,
                          "change_time_s": 10000.0, "ramp_end_time_s": 10001.0},
            "simulation": {"engine": "reduced", "energetics": False}}


def main(duration_s: float) -> None:
    folder = Path(tempfile.mkdtemp(prefix="calibration-"))
    scenario = {**SCENARIO, "duration_s": duration_s}
    hidden = {**scenario, "subject": {"rider": "sci", "strength": HIDDEN, "ding_fatigue_rate_factor": HIDDEN_FATIGUE}}
    trace = fessim.simulate(fessim.build_scenario(hidden)).trace
    noise = np.random.default_rng(1).uniform(-0.5, 0.5, len(trace))
    ride = {"time_s": trace["time_s"], "cadence_rpm": trace["crank_velocity_rad_s"] * RAD_S_TO["rpm"] + noise}
    for group in ("RQ", "LQ", "RH", "LH", "RG", "LG"):
        for column in ("pulse_width_us", "current_ma", "frequency_hz"):
            ride[f"{column}_{group}"] = trace[f"{column}_{group}"]
    pd.DataFrame(ride).to_csv(folder / "ride.csv", index=False)
    (folder / "scenario.toml").write_bytes(tomli_w.dumps(scenario).encode())
    started = time.process_time()
    result = calibrate(folder / "ride.csv", folder / "scenario.toml", folder / "out")
    print(f"{duration_s:g} s ride, {result.evaluations} replays, {time.process_time() - started:.0f} s CPU, "
          f"cadence {result.cadence_rms_rpm:.3f} rpm RMS off (noise alone: {np.sqrt(np.mean(noise ** 2)):.3f}); {folder}")
    truth = {**{f"strength_{k}": v for k, v in HIDDEN.items()}, "ding_fatigue_rate_factor": HIDDEN_FATIGUE}
    print("| parameter | hidden | start | fitted | standard error | off | identifiable |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    start = {"ding_fatigue_rate_factor": 1.66}
    for name, value, error, ok in zip(result.names, result.values, result.standard_errors, result.identifiable):
        print(f"| {name} | {truth[name]:g} | {start.get(name, 0.34):g} | {value:.4f} | {error:.2g} | "
              f"{100 * (value / truth[name] - 1):+.2f} % | {'yes' if ok else 'no'} |")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 40.0)
