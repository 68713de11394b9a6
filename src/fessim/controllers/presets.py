"""Named controller presets of the thesis (Tables 5.2-5.4): a low-level law and its FSC settings.

Every thesis preset is also registered as NAME@thesis with the thesis's values; where the thesis's GA,
re-run on this project's model, found better values (bench/retune/), NAME holds those.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from fessim.controllers.aliases import with_thesis_aliases
from fessim.controllers.fuzzy import FuzzyController
from fessim.controllers.fuzzy_oscillators import OscillatorFuzzyController
from fessim.controllers.ilc import LearningPIController
from fessim.controllers.learned import LearnedPolicy, LearnedPreset, Training
from fessim.controllers.oscillators import OscillatorPIController
from fessim.controllers.pid import PIDController

QH_MANUAL_WINDOWS = {"RQ": (250.0, 90.0), "RH": (20.0, 220.0)}
QHG_PI_WINDOWS = {"RQ": (303.00, 41.02), "RH": (60.71, 233.85), "RG": (54.38, 109.29)}


@dataclass(frozen=True)
class Preset:
    """A controller as the thesis tuned it.

    law: the low-level controller class; parameters: its constructor values;
    windows_deg: right-leg FSC windows; opposing_gain / opposing_groups: braking with the
    other leg's groups when the command is negative (0 = off).
    """

    description: str
    law: type
    parameters: Mapping[str, Any]
    windows_deg: Mapping[str, tuple[float, float]]
    opposing_gain: float = 0.0
    opposing_groups: tuple[str, ...] = field(default=("Q",))


_THESIS_PRESETS: dict[str, Preset] = {
    "qh-manual": Preset(
        "PI tuned by hand, quadriceps + hamstrings, off while negative (Table 5.2 QH-Manual)",
        PIDController, {"kp": 2.0, "ki": 1.0}, QH_MANUAL_WINDOWS),
    "qh-pi1": Preset(
        "PI tuned by GA, quadriceps + hamstrings, off while negative (Table 5.2 QH-PI 1)",
        PIDController, {"kp": 4.10, "ki": 1.04},
        {"RQ": (323.72, 367.61), "RH": (82.28, 143.49)}),
    "qh-pi2": Preset(
        "PI tuned by GA, quadriceps + hamstrings, opposing quadriceps brake (Table 5.2 QH-PI 2)",
        PIDController, {"kp": 1.07, "ki": 0.38, "u_min": -1.0},
        {"RQ": (237.001, 42.02), "RH": (66.23, 226.38)}, opposing_gain=0.9294),
    "qhg-pi": Preset(
        "PI tuned by GA, quadriceps + hamstrings + gluteus, opposing Q and G brake (Table 5.3 QHG-PI)",
        PIDController, {"kp": 0.35, "ki": 0.31, "u_min": -1.0}, QHG_PI_WINDOWS,
        opposing_gain=0.59, opposing_groups=("Q", "G")),
    "qhg-pid": Preset(
        "PID tuned by GA, quadriceps + hamstrings + gluteus, off while negative (Table 5.3 QHG-PID)",
        PIDController, {"kp": 0.67, "ki": 1.01, "kd": 0.07},
        {"RQ": (280.24, 27.17), "RH": (38.38, 203.07), "RG": (19.13, 110.22)}),
    # sigma and out_of_range: the lab's release (CyclingLibrary/cycling_fuzzy.m lines 16-20 and
    # 25-76), which the thesis takes G_e and G_de from; see controllers/fuzzy.py.
    "qhg-fuzzy": Preset(
        "Mamdani fuzzy controller, G_e 1.3, G_de 0.022, antisymmetric Table 5.4 (the lab's rule list), "
        "sigma 0.2, saturating outside [-1, 1], QHG-PI windows",
        FuzzyController, {"g_e": 1.3, "g_de": 0.022, "rule_table": "antisymmetric", "sigma": 0.2,
                          "out_of_range": "saturate"},
        QHG_PI_WINDOWS),
    "qhg-pi-osc": Preset(
        "QHG-PI tracking the coupled oscillators (eq 5.8-5.9, a_c1 1.42), opposing gain 0.75",
        OscillatorPIController, {"kp": 0.35, "ki": 0.31, "a_c1": 1.42, "u_min": -1.0},
        QHG_PI_WINDOWS, opposing_gain=0.75, opposing_groups=("Q", "G")),
}

# The thesis's GA (10 x 10, step input, no environment modification) re-run on this model.
# Its result ships where it lowers the GA's cost without a larger velocity error; qh-pi2 keeps
# Table 5.2, as its re-tune lowered the balanced cost (1011.8 against 1113.3) only by stimulating
# more, with a velocity error of 218.4 rad/s against 145.3 (bench/retune/qh-pi2.toml).
# qh-pi1: velocity-error cost 406.65 against 533.99 for Table 5.2's values (bench/retune/qh-pi1.toml).
_RETUNED_PRESETS: dict[str, Preset] = {
    "qh-pi1": Preset(
        "PI tuned by the thesis's GA on this model, quadriceps + hamstrings, off while negative "
        "(QH-PI 1 re-tuned)",
        PIDController, {"kp": 3.1466711869378665, "ki": 0.2718832229267554},
        {"RQ": (248.437843, 66.0229), "RH": (192.282133, 223.105242)}),
    # qhg-pi: balanced cost 1308.28 against 1579.11 (bench/retune/qhg-pi.toml).
    "qhg-pi": Preset(
        "PI tuned by the thesis's GA on this model, quadriceps + hamstrings + gluteus, opposing Q and G "
        "brake (QHG-PI re-tuned)",
        PIDController, {"kp": 2.8236107978571465, "ki": 5.065944502096793, "u_min": -1.0},
        {"RQ": (271.656028, 54.710162), "RH": (50.192842, 253.993828),
         "RG": (90.952307, 219.252744)},
        opposing_gain=0.24171197243269288, opposing_groups=("Q", "G")),
    # qhg-pi-osc: the GA on a_c1 and the opposing gain only, Table 5.3's QHG-PI gains and windows
    # kept as the thesis did (balanced cost 1586.31 against 1640.38, bench/retune/qhg-pi-osc.toml).
    "qhg-pi-osc": Preset(
        "QHG-PI tracking the coupled oscillators (eq 5.8-5.9), a_c1 and opposing gain tuned by the "
        "thesis's GA on this model",
        OscillatorPIController, {"kp": 0.35, "ki": 0.31, "a_c1": 0.32388687672399186, "u_min": -1.0},
        QHG_PI_WINDOWS, opposing_gain=0.6019669399490679, opposing_groups=("Q", "G")),
}

PRESETS: dict[str, Preset] = {
    **with_thesis_aliases(_THESIS_PRESETS, _RETUNED_PRESETS),
    "qhg-fuzzy@thesis": Preset(
        "QHG-Fuzzy with Table 5.4 exactly as printed (PB at e=PS/de=Z and e=PB/de=NS), sigma 0.2, "
        "saturating outside [-1, 1]",
        FuzzyController, {"g_e": 1.3, "g_de": 0.022, "rule_table": "printed", "sigma": 0.2,
                          "out_of_range": "saturate"}, QHG_PI_WINDOWS),
}

# Not the thesis's: its future work asks for "a controller which adapts its parameters". The re-tuned
# QHG-PI with a feedforward learned over crank revolutions (controllers/ilc.py, after Ghanbari et al.
# 2019 and Duenas et al. 2020); its learning values were chosen on the reduced plant (README, "Controllers").
_QHG = PRESETS["qhg-pi"]
BEYOND_THESIS: tuple[str, ...] = ("qhg-pi-ilc", "qhg-fuzzy-osc")
"""Presets the thesis has not (its future work): no NAME@thesis."""
PRESETS["qhg-pi-ilc"] = Preset(
    "re-tuned QHG-PI plus a stimulation feedforward per 10 deg crank bin learned each revolution from the "
    "velocity error (iterative learning control after Ghanbari et al. 2019, Duenas et al. 2020)",
    LearningPIController, {"kp": _QHG.parameters["kp"], "ki": _QHG.parameters["ki"], "u_min": -1.0,
                           "bins": 36, "learning_gain": 0.1, "bound": 0.5, "lead_s": 0.2, "forgetting": 0.05},
    _QHG.windows_deg, opposing_gain=_QHG.opposing_gain, opposing_groups=_QHG.opposing_groups)

# Not the thesis's either: the combination its conclusions ask for. QHG-Fuzzy's values kept; a_c1 and the
# opposing gain are fessim's tuning, not the thesis's: `fessim tune bench/retune/qhg-fuzzy-osc.toml` (the
# thesis's GA, 20 x 12, seed 0, balanced cost, on the reduced engine and fessim's tricycle, from QHG-PI+OSC's
# Table 5.3 a_c1 1.42 and opposing gain 0.75): cost 1563.45 against 1613.94 at that start and 1741.47 for
# qhg-fuzzy (README "Controllers").
PRESETS["qhg-fuzzy-osc"] = Preset(
    "QHG-Fuzzy tracking the coupled oscillators (eq 5.8-5.9), not in the thesis; a_c1 and opposing gain "
    "tuned by the thesis's GA on this model",
    OscillatorFuzzyController, {"g_e": 1.3, "g_de": 0.022, "a_c1": 0.3768187827887625,
                                "rule_table": "antisymmetric", "sigma": 0.2, "out_of_range": "saturate"},
    QHG_PI_WINDOWS, opposing_gain=0.6077734520865318, opposing_groups=("Q", "G"))

# Policies trained by `fessim learn` on the reduced plant (controllers/learned.py), through the re-tuned
# QHG-PI's windows and braking they were trained through (tests/test_learned_presets.py checks the
# files' own record of them and their SHA-256).
LEARNED_PRESETS: dict[str, LearnedPreset] = {
    "rl-ppo-ding2007": LearnedPreset(
        "rl-ppo-ding2007.npz", "eb8def68aba23fb03ebca0475435b4ab14541652b9c3a100132cacf47767d138", "ding2007",
        Training("rl-ppo-ding2007.toml", "ppo", 4000000, 8, 0)),
    "rl-ppo": LearnedPreset(
        "rl-ppo.npz", "dcc338ed70da77a582acefe2610a5c775c042750ff29d9548d6a0047144c9a4f", "excitation",
        Training("rl-ppo.toml", "ppo", 4000000, 8, 0)),
}
_QHG_PI = PRESETS["qhg-pi"]
for _name, _learned in LEARNED_PRESETS.items():
    PRESETS[_name] = Preset(_learned.description(), LearnedPolicy,
                            {"policy": _learned.policy, "sha256": _learned.sha256, "gain": 1.0},
                            _QHG_PI.windows_deg, opposing_gain=_QHG_PI.opposing_gain,
                            opposing_groups=_QHG_PI.opposing_groups)

DEFAULT_CONTROLLER = "qh-manual"
