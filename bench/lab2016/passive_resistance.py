"""fessim's unloaded tricycle against the lab's recorded open-loop run (5 s, constant 0.5).

The lab's file: Results/cycling__Tf5_..._Open-loop_R250_FatRL0_0.sto of
anacsousa1/opensim-fes-cycling-control (pass its path). Variations, each one step closer to what
the lab's run actually drove:
  fessim / lab-2016   fessim run of open_loop*.toml: 0.5 to Q (rect_fem + vasti) and H
                      (hamstrings + bifemsh) in the lab's windows (trike: with equipment.resistance);
  lab drive           0.25 to rect_fem and hamstrings only, from 0.1 s: what reached the lab's
                      muscles (cycling_control_v2.m lines 312-319 name 'vas_int_r', a muscle the
                      model does not have, and no bifemsh; lines 263-277 multiply u in twice
                      between control instants, 0.5 x 0.5; lines 131-135 start at 0.1 s);
  lab muscles         and the lab model's maximum isometric forces (FESCyclingModel.osim lines 2246,
                      2369, 1825, 2021: rect_fem 2000 N, vasti 1000, hamstrings 1500, glut_max 1000
                      against 1169, 5000, 2700, 1944 in OpenSim 4's gait10dof18musc).
Usage: python bench/lab2016/passive_resistance.py LAB.sto OUT_DIR
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fessim  # noqa: E402
from fessim.config.scenario import read_toml  # noqa: E402
from fessim.exercises import cycling, exercise_for, registry  # noqa: E402
from fessim.exercises.cycling_exercise import Cycling  # noqa: E402

HERE = Path(__file__).parent
LAB_MAX_ISOMETRIC_FORCE_N = {"rect_fem": 2000.0, "vasti": 1000.0, "hamstrings": 1500.0, "glut_max": 1000.0}
LAB_GROUPS = {"Q": ("rect_fem",), "H": ("hamstrings",), "G": ("glut_max",)}
TIMES_S = (0.5, 1.0, 2.0, 3.0, 4.0, 5.0)


def read_lab(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Time (s) and forward crank velocity (deg/s) of the lab's .sto."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 1
    header = lines[start].split("\t")
    data = np.array([[float(x) for x in line.split()] for line in lines[start + 1:]])
    return data[:, 0], -np.degrees(data[:, header.index("gearToGround_coord_0_u")])


class LabCycling(Cycling):
    """The tricycle with what reached the lab's muscles (lab_drive: LAB_GROUPS) and the lab model's
    maximum isometric forces (lab_muscles)."""

    def __init__(self, lab_drive: bool, lab_muscles: bool):
        self.lab_drive, self.lab_muscles = lab_drive, lab_muscles

    def group_muscles(self, group: str) -> tuple[str, ...]:
        if not self.lab_drive:
            return super().group_muscles(group)
        side, kind = group[0], group[1:]
        return tuple(f"{name}_{cycling.SIDES[side]}" for name in LAB_GROUPS[kind])

    def build_model(self, scenario):
        model = super().build_model(scenario)
        if self.lab_muscles:
            muscles = model.updMuscles()
            for i in range(muscles.getSize()):
                force = LAB_MAX_ISOMETRIC_FORCE_N.get(muscles.get(i).getName()[:-2])
                if force:
                    muscles.get(i).setMaxIsometricForce(force)
        return model


def run(name: str, file: str, out: Path, lab_drive: bool = False, lab_muscles: bool = False):
    data = read_toml(HERE / file)
    if lab_drive:
        data["controller"] = {**data["controller"], "name": str(HERE / "lab_drive.py") + ":DelayedLevel",
                              "parameters": {"level": 0.25, "start_s": 0.1}}
    original = exercise_for("cycling")
    registry._LOADED["cycling"] = LabCycling(lab_drive, lab_muscles)  # what the loop finds as cycling
    try:
        result = fessim.simulate(fessim.build_scenario(data), out_dir=out / name)
    finally:
        registry._LOADED["cycling"] = original
    trace = result.trace
    return trace.time_s.to_numpy(), np.degrees(trace.crank_velocity_rad_s.to_numpy())


def main(lab_sto: str, out_dir: str) -> None:
    out = Path(out_dir)
    lab_t, lab_v = read_lab(Path(lab_sto))
    runs = {
        "fessim equipment": run("fessim", "open_loop.toml", out),
        "lab-2016 equipment": run("lab-2016", "open_loop_lab2016.toml", out),
        "fessim equipment + trike resistance": run("trike", "open_loop_trike.toml", out),
        "lab-2016, lab drive": run("lab-drive", "open_loop_lab2016.toml", out, lab_drive=True),
        "lab-2016, lab drive, lab muscles": run("lab-muscles", "open_loop_lab2016.toml", out, lab_drive=True,
                                                lab_muscles=True),
    }
    figure, axis = plt.subplots(figsize=(7, 4))
    axis.plot(lab_t, lab_v, "k", lw=2, label="lab's recorded run (OpenSim 3.3)")
    print("| run | " + " | ".join(f"{t:g} s" for t in TIMES_S) + " | mean 1-5 s | RMS off the lab's |")
    print("|---" * (len(TIMES_S) + 3) + "|")
    print("| lab's recorded | " + " | ".join(f"{np.interp(t, lab_t, lab_v):.0f}" for t in TIMES_S)
          + f" | {lab_v[lab_t >= 1].mean():.0f} | - |")
    for label, (t, v) in runs.items():
        axis.plot(t, v, label=label)
        off = np.sqrt(np.mean((v - np.interp(t, lab_t, lab_v)) ** 2))
        print(f"| {label} | " + " | ".join(f"{np.interp(x, t, v):.0f}" for x in TIMES_S)
              + f" | {v[t >= 1].mean():.0f} | {off:.0f} |")
    axis.set_xlabel("time (s)")
    axis.set_ylabel("crank velocity (deg/s)")
    axis.set_title("unloaded crank, open loop (lab's windows, no cadence phase shift)")
    axis.legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(out / "passive_resistance.png", dpi=110)
    print(f"figure: {out / 'passive_resistance.png'}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
