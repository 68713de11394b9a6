"""A reduced-plant period whose ARK4 solve fails at the default 10 ms step is taken again in halves, not
reported as the plant's failure: the state a PPO policy drove the crank into (rl-ppo's scenario, 1.80 m, no load,
both hamstrings at full drive at 238 deg of crank angle and 278 deg/s, t = 20.56 s), where one 10 ms step has a
muscle's Newton solve without a root and 5 ms steps do not."""

import numpy as np
import pytest

import fessim
from fessim.exercises import exercise_for
from fessim.exercises.cycling import CRANK_COORDINATE
from fessim.sim.reduced import integration
from fessim.sim.reduced.batch import ReducedBatch
from fessim.sim.reduced.group_drive import GroupDrive
from fessim.sim.reduced.reduction import DEFAULT_CACHE_DIR, reduce_model
from fessim.sim.stepping import prepare_model

pytestmark = pytest.mark.opensim  # the reduction is sampled from the built model (cached)

STATE = [
    -73.26994641315586, -4.85855429412226, 0.1270944968309436, 0.12209264458938121, 0.142267073987608,
    0.04870810039376533, 0.09134160553453041, 0.1145417917110627, 0.03318600341486759, 0.04599812352860647,
    0.08074996926046528, 0.1427398060226476, 0.14892182117315494, 0.13649370270624925, 0.04724971066601243,
    0.06919876562269892, 0.07954980376033795, 0.045406942336120894, 0.0459981235286293, 0.08074996926044135,
    0.42173995770851896, 0.42173995770851896, 0.17078130564738558, -2.621658133397351, 0.19042374993371877,
    0.19042374993371877, -2.621658133397351, -2.621658133397351, -2.621658133397351, -0.043106553186551724,
    -0.043106553186551724, 0.048083916663437136, -2.621658133397351, 0.4217399577085187, 0.4217399577085187,
    -2.621658133397351, -2.621658133397351, -2.621658133397351,
]
GUESSES = [
    0.20599012497124222, 0.011294246307832283, 0.033801102796265164, -0.005373733575522582, -0.03532844958578689,
    0.027107595943809536, -0.025010881884578208, -1.4014380221906808e-12, 1.937802017603787e-12,
    -0.01769320350653003, 0.03733136036548037, -0.027534557282878576, 0.07697773364438532, 0.06718349069287752,
    -0.04062369241476895, 0.060309839461607125, 2.164479986800159e-12, -2.641139042852738e-12,
]
TIME_S = 20.56


def batch(step_s: float, method: str = "ark4") -> ReducedBatch:
    scenario = fessim.build_scenario({"controller": {"name": "qhg-pi"}, "simulation": {"engine": "reduced"},
                                      "environment": {"load": {"kind": "bushing", "damping_n_m_s_rad": 0.0}}})
    exercise = exercise_for("cycling")
    _, fsc = scenario.controller.build(0.02)
    model, _ = prepare_model(scenario, exercise, fsc.groups, None, energetics=False)
    reduction = reduce_model(model, CRANK_COORDINATE, exercise.actuators(scenario), DEFAULT_CACHE_DIR)
    plants = ReducedBatch(reduction, 1, step_s=step_s, method=method)
    plants.states[0], plants.guesses[0], plants.time_s = STATE, GUESSES, TIME_S
    drive = GroupDrive(reduction.muscle_names, {g: exercise.group_muscles(g) for g in fsc.groups})
    plants.hold(drive.hold({"RQ": 0.0, "LQ": 0.0, "RH": 1.0, "LH": 1.0, "RG": 0.0, "LG": 0.0})[None, :])
    return plants


def test_a_failing_step_is_taken_again_in_halves():
    reference = batch(0.001, "rk4")
    reference.advance(TIME_S + 0.02)
    plants = batch(0.01)
    plants.advance(TIME_S + 0.02)
    assert plants.alive[0] and np.isfinite(plants.states[0]).all()
    # the halved steps (5 ms) land where RK4 at 1 ms does
    assert abs(np.degrees(plants.states[0, 1] - reference.states[0, 1])) < 0.1


def test_without_the_retry_that_step_is_the_plants_failure(monkeypatch):
    # the kernel's Python twin reads RETRY_HALVINGS at run time (the compiled one took it when compiled)
    monkeypatch.setattr(integration, "RETRY_HALVINGS", 0)
    plants = batch(0.01)
    integration.advance_batch.py_func(plants.states, plants.time_s, np.array([TIME_S + 0.02]), plants.step_s,
                                      integration.ARK4, plants.tables, plants.times_s, plants.levels,
                                      plants.actuator_n_m, plants.guesses, plants.guess_rates, plants.guess_time_s,
                                      plants.alive)
    assert not plants.alive[0]
    assert np.array_equal(plants.states[0], STATE)  # a dead plant is left as it was
