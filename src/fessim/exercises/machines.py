"""The machines' facts a scenario checks, free of OpenSim: the tricycle presets, the subject's
muscles and the ergometer's arm pull. fessim.exercises.cycling and .rowing build the models from them.
"""

from __future__ import annotations

from dataclasses import dataclass

# Inertia about the crank axle of the crankset and all it drives (wheel, trainer), reflected
# through the gearing. The thesis gives none; see DEFAULT_DRIVETRAIN_INERTIA_KG_M2's note in README.
DEFAULT_DRIVETRAIN_INERTIA_KG_M2 = 2.0


@dataclass(frozen=True)
class TricycleBodies:
    """Masses (kg) and inertias (kg m^2, about each body's origin, x y z) of the added bodies.

    crank_inertia_kg_m2 gives x and y; z (about the axle) is the scenario's drivetrain inertia.
    """

    crank_mass_kg: float
    crank_inertia_kg_m2: tuple[float, float]
    default_drivetrain_inertia_kg_m2: float
    pedal_mass_kg: float
    pedal_inertia_kg_m2: tuple[float, float, float]
    foot_support_mass_kg: float
    foot_support_inertia_kg_m2: tuple[float, float, float]


TRICYCLES = {
    # fessim's own: a 2 kg crank (thesis section 5.1.2) driving 2.0 kg m^2, light pedals and supports.
    "fessim": TricycleBodies(2.0, (1e-2, 1e-2), DEFAULT_DRIVETRAIN_INERTIA_KG_M2, 0.1, (1e-4,) * 3, 0.1, (1e-4,) * 3),
    # The lab's release (de Sousa et al. 2016, Model/FESCyclingModel.osim): Gear 2 kg, inertia 1 on
    # every axis (lines 1531-1538); Right/Left_Pedal 0.5 kg, 1 (lines 1608-1615, 1685-1692);
    # Right/Left_Foot_Support 0.25 kg, 1 (lines 1395-1402, 1463-1470). Its pedals turn on pins in
    # the gear and touch the supports by contact; here, as in the thesis (5.1.2), each pedal is
    # welded to its support, which is what the lab's contact does while it sticks.
    "lab-2016": TricycleBodies(2.0, (1.0, 1.0), 1.0, 0.5, (1.0,) * 3, 0.25, (1.0,) * 3),
}

# Every muscle of gait10dof18musc by base name (both sides): the stimulated groups' and the passive ones.
MUSCLE_NAMES = ("rect_fem", "vasti", "hamstrings", "bifemsh", "glut_max", "iliopsoas", "gastroc", "soleus", "tib_ant")

# Voluntary arm pull defaults for the rowing FSC's Handle Pull state: this force (N) pulls the handle
# ARM_PULL_STROKE_M back from where the drive leaves it (about -0.14 m, arms straight) to the finish
# (hands at the abdomen) in about 0.55 s.
ARM_PULL_FORCE_N = 200.0
ARM_PULL_STROKE_M = 0.30

# The stationary FES ergometer (`[equipment] preset = "ergometer"`): a light crank on a flywheel.
# Its bodies are a fessim choice (no FES ergometer's maker publishes them): the 2 kg crank of the
# tricycle with 0.02 kg m^2 about its axle (a bare crankset) and a flywheel welded to it whose
# inertia about the axle, ERGOMETER_FLYWHEEL_INERTIA_KG_M2, is what the crank feels of it through the gearing.
ERGOMETER_FLYWHEEL_INERTIA_KG_M2 = 0.5
ERGOMETER_FLYWHEEL_MASS_KG = 5.0
TRICYCLES["ergometer"] = TricycleBodies(2.0, (1e-2, 1e-2), 0.02, 0.1, (1e-4,) * 3, 0.1, (1e-4,) * 3)


@dataclass(frozen=True)
class Rider:
    """A rider preset: each stimulated group kind's maximum isometric forces as a fraction of the
    able-bodied model's, whether the rider is paralysed (every muscle at minimum activation 0: a muscle
    gives active force only while stimulated, the unstimulated ones their passive force alone), and the
    factor on the Ding models' three fatigue rates (alpha_A, alpha_tau1, alpha_Km)."""

    strength_by_kind: dict[str, float]
    paralysed: bool
    ding_fatigue_rate_factor: float


# The sources of every value are in README "Riders". SCI: quadriceps strength 34 % of able-bodied in
# trained riders (Neuromodulation 2010, 13(1):50-57); hamstrings and gluteus: no source measured them,
# the quadriceps ratio is a fessim choice. Fatigue: Bickel et al. 2004's protocol takes fessim's ding2007
# to their chronic-SCI drop (67 %) at 1.66 times the rates that take it to their able-bodied drop (44 %)
# (bench/sci_fatigue_rates.py): the paralysed quadriceps fatigues 1.66 times as fast as Ding et al.
# 2003's able-bodied one.
RIDERS: dict[str, Rider] = {
    "able-bodied": Rider({"Q": 1.0, "H": 1.0, "G": 1.0}, False, 1.0),
    "sci": Rider({"Q": 0.34, "H": 0.34, "G": 0.34}, True, 1.66),
}
DEFAULT_RIDER = "able-bodied"
