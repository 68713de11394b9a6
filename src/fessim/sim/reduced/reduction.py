"""The reduction of one model: every table the kernel needs, built with OpenSim or read from disk.

`reduce_model(model, ...)` hashes the model's XML with the sampling settings; a reduction already
on disk under that hash (an .npz in cache_dir) is read back, otherwise the model is initialised
(initSystem + equilibrateMuscles, the OpenSim plant's initial state), sampled and written there.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np
import opensim as osim

import fessim.sim.reduced.millard as millard
from fessim.sim.reduced.curves import CURVE_POINTS, distinct_curves, muscle_curves
from fessim.sim.reduced.forces import inventory
from fessim.sim.reduced.probes import metabolic_probes
from fessim.sim.reduced.sampling import sample_crank
from fessim.sim.reduced.tables import crank_tables, moment_arm_tables, path_tables

# Bump when the tables' meaning changes, so old cache files are not reused.
FORMAT_VERSION = 6  # 6: moment arms about the hips and knees
# Crank grid (points per turn): cubic Hermite through OpenSim's values and exact slopes; at 720
# points the length tables are within 1e-9 m of OpenSim mid-interval (bench_reduced.py --grid).
GRID_POINTS = 720
DEFAULT_CACHE_DIR = Path(os.environ.get("FESSIM_REDUCED_CACHE", Path.home() / ".cache" / "fessim" / "reduced"))


@dataclass
class Reduction:
    """Tables and facts of one model's reduction (arrays as the kernel takes them)."""

    key: str
    crank_name: str
    crank_body: str
    coordinate_names: list[str]
    crank_index: int
    muscle_names: list[str]
    state_labels: list[str]
    handling: list[str]
    probes: list[dict]  # Umberger 2010 probes' settings (sim.reduced.probes)
    actuators: dict[str, float]
    damping_n_m_s_rad: float
    build_time_s: float
    step_rad: float
    coordinates: np.ndarray  # (n_c, n, 2) value and dq_j/dq
    inertia: np.ndarray  # (n, 2)
    inertia_rate: np.ndarray  # (n, 2)
    gravity: np.ndarray  # (n, 2)
    length: np.ndarray  # (n_m, n, 2)
    split: np.ndarray  # (n_m, n)
    splits: np.ndarray  # (k, 5)
    parameters: np.ndarray  # (n_m, millard.PARAMETERS)
    curves: np.ndarray  # (k, points, 2): the distinct curve tables
    curve_index: np.ndarray  # (n_m, 4): each muscle's table of each curve (curves.CURVES order)
    curve_x0: np.ndarray  # (k,)
    curve_dx: np.ndarray  # (k,)
    arm_coordinate_names: list[str]  # the free coordinates but the crank
    moment_arm: np.ndarray  # (n_j, n_m, n): each muscle's arm about each of them at each grid node (m)
    moment_arm_splits: np.ndarray  # (k, n_j, 2): left and right of each switch of `splits` (m)
    initial_state: np.ndarray  # OpenSim's initial state variables, state_labels order
    initial_time_s: float
    # position-dependent coordinate forces (the knee orthoses) and their (n_f, n, 2) generalised forces on the crank
    # coordinate; files written before them hold none, as their models had none (the inventory refused them)
    coordinate_forces: list[str] = field(default_factory=list)
    coordinate_force: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))

    def __post_init__(self) -> None:
        # C-ordered, as a reduction loaded from its file is: numba compiles its kernels once per array layout, so a
        # freshly sampled table in another layout would cost every kernel a second compilation (about 24 s)
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray) and not value.flags.c_contiguous:
                setattr(self, f.name, np.ascontiguousarray(value))

    def save(self, path: Path) -> None:
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if isinstance(getattr(self, f.name), np.ndarray)}
        facts = {k: v for k, v in asdict(self).items() if k not in arrays}
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".npz", delete=False) as handle:
            np.savez(handle, facts=np.array(json.dumps(facts)), **arrays)
        os.replace(handle.name, path)

    @classmethod
    def load(cls, path: Path) -> "Reduction":
        with np.load(path) as data:
            facts = json.loads(str(data["facts"]))
            arrays = {name: data[name] for name in data.files if name != "facts"}
        return cls(**facts, **arrays)


def model_xml(model: osim.Model) -> str:
    """The model's XML as OpenSim writes it."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "model.osim"
        model.printToXML(str(path))
        return path.read_text()


def reduction_key(model: osim.Model, settings: dict) -> str:
    """Hash of the model's XML, the sampling settings and FORMAT_VERSION."""
    text = model_xml(model) + json.dumps({**settings, "format": FORMAT_VERSION}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def reduce_model(model: osim.Model, crank_name: str = "crankSetToGround", extra_actuators=("crank_load",),
                 cache_dir: Path | None = DEFAULT_CACHE_DIR, grid_points: int = GRID_POINTS,
                 curve_points: int = CURVE_POINTS) -> Reduction:
    """The reduction of a built, not initialised model: from cache_dir when there, else built
    (which initialises the model) and written there (cache_dir None: never cached)."""
    settings = {"crank": crank_name, "actuators": list(extra_actuators), "grid": grid_points, "curves": curve_points}
    key = reduction_key(model, settings)
    path = Path(cache_dir) / f"reduction_{key}.npz" if cache_dir is not None else None
    if path is not None and path.exists():
        return Reduction.load(path)
    reduction = build_reduction(model, key, crank_name, tuple(extra_actuators), grid_points, curve_points)
    if path is not None:
        reduction.save(path)
    return reduction


def build_reduction(model: osim.Model, key: str, crank_name: str, extra_actuators: tuple[str, ...],
                    grid_points: int, curve_points: int) -> Reduction:
    """Initialise the model, equilibrate its muscles and sample everything (sim.reduced.sampling)."""
    started = time.perf_counter()
    level = osim.Logger.getLevelString()
    osim.Logger.setLevelString("off")
    try:
        state = model.initSystem()
        model.equilibrateMuscles(state)
    finally:
        osim.Logger.setLevelString(level)
    crank = model.getCoordinateSet().get(crank_name)
    crank_body = crank.getJoint().getChildFrame().findBaseFrame().getName()
    found = inventory(model, crank_body, extra_actuators)
    probes, skipped_probes = metabolic_probes(model, state)
    samples = sample_crank(model, state, crank_name, grid_points, found.coordinate_forces)
    if samples.muscle_names != found.muscles:
        raise NotImplementedError("the model has muscles outside its ForceSet order")
    muscles = [osim.Millard2012EquilibriumMuscle.safeDownCast(model.getMuscles().get(name)) for name in found.muscles]
    curves = distinct_curves([muscle_curves(muscle, curve_points) for muscle in muscles])
    names = model.getStateVariableNames()
    labels = [names.get(i) for i in range(names.getSize())]
    return Reduction(
        key=key, crank_name=crank_name, crank_body=crank_body, coordinate_names=samples.coordinate_names,
        crank_index=samples.crank_index, muscle_names=found.muscles, state_labels=labels,
        handling=found.handling + skipped_probes, probes=probes, actuators=found.actuators, damping_n_m_s_rad=found.damping_n_m_s_rad,
        build_time_s=time.perf_counter() - started, step_rad=samples.step_rad,
        coordinates=np.stack([samples.coordinates_rad, samples.jacobian], axis=2),
        **crank_tables(samples), **path_tables(samples),
        parameters=np.array([muscle_parameters(muscle) for muscle in muscles]),
        **curves,
        arm_coordinate_names=samples.arm_coordinate_names, **moment_arm_tables(samples),
        initial_state=model.getStateVariableValues(state).to_numpy(), initial_time_s=state.getTime(),
        coordinate_forces=found.coordinate_forces)


def muscle_parameters(muscle: osim.Millard2012EquilibriumMuscle) -> np.ndarray:
    """One row of the kernel's muscle table (sim.reduced.millard column order)."""
    row = np.zeros(millard.PARAMETERS)
    row[millard.FISO_N] = muscle.getMaxIsometricForce()
    row[millard.OPTIMAL_M] = muscle.getOptimalFiberLength()
    row[millard.SLACK_M] = muscle.getTendonSlackLength()
    penn = muscle.getPennationAngleAtOptimalFiberLength()
    row[millard.HEIGHT_M] = muscle.getOptimalFiberLength() * math.sin(penn) if penn > np.finfo(float).eps else 0.0
    row[millard.VMAX_OPTIMAL_S] = muscle.getMaxContractionVelocity()
    row[millard.DAMPING] = muscle.getFiberDamping()
    if not muscle.getUseFiberDamping():
        raise NotImplementedError(f"{muscle.getName()}: the undamped Millard model is not in the reduction")
    row[millard.MIN_FIBER_M] = muscle.getMinimumFiberLength()
    row[millard.TAU_ACT_S] = muscle.getActivationTimeConstant()
    row[millard.TAU_DEACT_S] = muscle.getDeactivationTimeConstant()
    row[millard.MIN_ACTIVATION] = muscle.getMinimumActivation()
    row[millard.BYPASS] = float(muscle.get_ignore_activation_dynamics())
    max_pennation = muscle.get_maximum_pennation_angle()
    row[millard.MAX_SIN_PENNATION] = math.sin(max_pennation)
    row[millard.RIGID] = float(muscle.get_ignore_tendon_compliance())
    # MuscleFixedWidthPennationModel's own minimum fibre length, and along the tendon
    row[millard.PENNATION_MIN_M] = (row[millard.HEIGHT_M] / math.sin(max_pennation) if max_pennation > millard.SIGNIFICANT_REAL
                                    else 0.01 * muscle.getOptimalFiberLength())
    row[millard.PENNATION_MIN_ALONG_M] = row[millard.PENNATION_MIN_M] * math.cos(max_pennation)
    return row
