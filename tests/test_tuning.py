"""Tuning core: Algorithm 4.1 GA, CMA-ES, fitness functions, checkpointing driver (no OpenSim)."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from fessim.analysis.fitness import balanced, fitness_function, rowing_speed, stimulation_total, velocity_error
from fessim.tuning.cmaes import CMAES
from fessim.tuning.driver import Evaluation, run_tuning
from fessim.tuning.ga import GeneticAlgorithm, roulette_wheel, selection_probabilities
from fessim.tuning.space import ParameterSpace, parse_window_bound, window_bound_name, window_bounds

SPACE = ParameterSpace({"kp": (0.0, 10.0), "ki": (0.0, 5.0), **window_bounds(["RQ"])})
TARGET = {"kp": 4.0, "ki": 1.0, "windows_deg.RQ.0": 300.0, "windows_deg.RQ.1": 40.0}


def quadratic_cost(params):
    """Squared distance to TARGET in unit coordinates."""
    unit_distance = (SPACE.to_vector(params) - SPACE.to_vector(TARGET)) / (SPACE.highs - SPACE.lows)
    return float(np.sum(unit_distance**2))


def evaluate_quadratic(population):
    return [Evaluation(quadratic_cost(p), metrics={"kp_squared": p["kp"] ** 2}, run_folder=f"runs/{i}")
            for i, p in enumerate(population)]


# --- parameter space ---------------------------------------------------------------------------

def test_space_round_trips_and_names_window_bounds():
    assert window_bound_name("RQ", 0) == "windows_deg.RQ.0"
    assert parse_window_bound("windows_deg.RH.1") == ("RH", 1)
    assert parse_window_bound("kp") is None
    vector = SPACE.to_vector(TARGET)
    assert SPACE.to_dict(vector) == TARGET
    assert SPACE.clip(np.array([-1.0, 9.0, 400.0, 10.0])).tolist() == [0.0, 5.0, 360.0, 10.0]
    assert SPACE.subset(["ki", "kp"]).names == ("ki", "kp")
    assert ParameterSpace(SPACE.to_json()) == SPACE
    with pytest.raises(ValueError, match="low < high"):
        ParameterSpace({"kp": (1.0, 1.0)})
    with pytest.raises(ValueError, match="unknown parameter 'kd'"):
        SPACE.subset(["kd"])


# --- Algorithm 4.1 -----------------------------------------------------------------------------

def test_selection_probabilities_are_algorithm_4_1_min_max_normalised():
    # f = [3, 1, 2, 5]: f_n = [0.5, 0, 0.25, 1], S = 1.75, p = f_n / S
    expected = [2 / 7, 0.0, 1 / 7, 4 / 7]
    assert selection_probabilities([3.0, 1.0, 2.0, 5.0]) == pytest.approx(expected)
    # the GA's fitness is -cost: costs [2, 4, 3, 0] rank the same individuals the same way
    assert selection_probabilities(-np.array([2.0, 4.0, 3.0, 0.0])) == pytest.approx(expected)
    assert selection_probabilities([7.0, 7.0]) == pytest.approx([0.5, 0.5])


def test_roulette_wheel_picks_the_section_holding_each_random_number():
    probabilities = selection_probabilities([3.0, 1.0, 2.0, 5.0])  # q = [2/7, 2/7, 3/7, 1]
    chosen = roulette_wheel(probabilities, [0.0, 0.1, 0.3, 0.5, 0.9, 0.999])
    assert chosen.tolist() == [0, 0, 2, 3, 3, 3]  # the worst individual (p = 0) is never chosen


def test_ga_defaults_are_the_thesis_settings():
    ga = GeneticAlgorithm(SPACE)
    assert (ga.population_size, ga.crossover_probability, ga.mutation_probability, ga.elite_count) == (
        10, 0.8, 0.15, 1)
    assert len(ga.ask()) == 10


def test_elitism_keeps_the_best_individual():
    ga = GeneticAlgorithm(SPACE, seed=3)
    for _ in range(15):
        population = ga.ask()
        costs = [quadratic_cost(p) for p in population]
        ga.tell(costs)
        best = population[int(np.argmin(costs))]
        assert best in ga.ask()
    best_per_generation = [h["best_cost"] for h in ga.history]
    assert best_per_generation == sorted(best_per_generation, reverse=True)
    assert ga.best[1] == best_per_generation[-1]


@pytest.mark.parametrize("make_optimizer", [lambda: GeneticAlgorithm(SPACE, seed=1),
                                            lambda: CMAES(SPACE, seed=1, sigma0=2.0)], ids=["ga", "cmaes"])
def test_every_individual_respects_the_bounds(make_optimizer):
    optimizer = make_optimizer()
    rng = np.random.default_rng(0)
    for _ in range(40):
        population = optimizer.ask()
        assert all(SPACE.contains(SPACE.to_vector(p)) for p in population)
        optimizer.tell(rng.random(len(population)))


def test_initial_params_is_the_first_individual():
    assert GeneticAlgorithm(SPACE, initial_params=TARGET).ask()[0] == TARGET


# --- CMA-ES ------------------------------------------------------------------------------------

def test_cmaes_improves_a_quadratic():
    cmaes = CMAES(SPACE, seed=0, population_size=8)
    for _ in range(40):
        population = cmaes.ask()
        cmaes.tell([quadratic_cost(p) for p in population])
    assert cmaes.history[0]["best_cost"] > 1e-2
    assert cmaes.best[1] < 1e-4
    assert cmaes.best[0]["kp"] == pytest.approx(TARGET["kp"], abs=0.1)


def test_cmaes_is_seeded_and_leaves_the_global_random_state_alone():
    np.random.seed(5)
    before = np.random.random()
    np.random.seed(5)
    first = CMAES(SPACE, seed=2).ask()
    assert np.random.random() == before
    assert CMAES(SPACE, seed=2).ask() == first
    assert CMAES(SPACE, seed=3).ask() != first


# --- driver: checkpoint and resume -------------------------------------------------------------

class Interrupted(Exception):
    pass


def interrupt_after(generations):
    """evaluate_quadratic that raises at the call after `generations` calls."""
    calls = []

    def evaluate(population):
        if len(calls) == generations:
            raise Interrupted
        calls.append(1)
        return evaluate_quadratic(population)
    return evaluate


@pytest.mark.parametrize("make_optimizer", [lambda: GeneticAlgorithm(SPACE, seed=7),
                                            lambda: CMAES(SPACE, seed=7, population_size=6)], ids=["ga", "cmaes"])
def test_resume_after_interruption_reaches_the_uninterrupted_result(tmp_path, make_optimizer):
    uninterrupted = run_tuning(make_optimizer(), evaluate_quadratic, 6, tmp_path / "full.json")
    checkpoint = tmp_path / "stopped" / "checkpoint.json"
    with pytest.raises(Interrupted):
        run_tuning(make_optimizer(), interrupt_after(3), 6, checkpoint)
    assert len(json.loads(checkpoint.read_text())["optimizer"]["told_costs"]) == 3
    evaluated_after_resume = []
    resumed = run_tuning(make_optimizer(), evaluate_quadratic, 6, checkpoint,
                         on_evaluation=evaluated_after_resume.append)
    assert {row["generation"] for row in evaluated_after_resume} == {3, 4, 5}
    assert resumed.best_params == uninterrupted.best_params
    assert resumed.best_cost == uninterrupted.best_cost
    pd.testing.assert_frame_equal(resumed.history, uninterrupted.history)
    pd.testing.assert_frame_equal(resumed.evaluations, uninterrupted.evaluations)
    assert not list(checkpoint.parent.glob("*.tmp"))


def test_resume_refuses_a_checkpoint_of_another_configuration(tmp_path):
    checkpoint = tmp_path / "checkpoint.json"
    run_tuning(GeneticAlgorithm(SPACE, seed=1), evaluate_quadratic, 1, checkpoint)
    with pytest.raises(ValueError, match="another optimizer or configuration"):
        run_tuning(GeneticAlgorithm(SPACE, seed=2), evaluate_quadratic, 2, checkpoint)


def test_state_dict_is_json_and_rebuilds_the_same_optimizer():
    ga = GeneticAlgorithm(SPACE, seed=4)
    for _ in range(3):
        ga.tell([quadratic_cost(p) for p in ga.ask()])
    restored = GeneticAlgorithm.from_state_dict(json.loads(json.dumps(ga.state_dict())))
    assert restored.ask() == ga.ask()
    assert restored.best == ga.best and restored.history == ga.history


def test_result_table_holds_every_individual(tmp_path):
    rows = []
    result = run_tuning(GeneticAlgorithm(SPACE, seed=0, population_size=4), evaluate_quadratic, 3,
                        None, on_evaluation=rows.append)
    table = result.evaluations
    assert len(table) == len(rows) == 12
    assert table["generation"].tolist() == [0] * 4 + [1] * 4 + [2] * 4
    assert {"kp", "ki", "windows_deg.RQ.0", "cost", "status", "reason", "run_folder",
            "kp_squared"} <= set(table.columns)
    assert result.best_cost == table["cost"].min()
    assert result.history["generation"].tolist() == [0, 1, 2]


# --- driver: failures --------------------------------------------------------------------------

def test_failed_evaluations_get_the_worst_cost_of_their_generation():
    def evaluate(population):
        evaluations = evaluate_quadratic(population)
        evaluations[1] = Evaluation(None, reason="simulation diverged at 3.1 s")
        evaluations[2] = Evaluation(math.nan)
        return evaluations

    result = run_tuning(GeneticAlgorithm(SPACE, seed=0, population_size=5), evaluate, 2, None)
    for _, generation in result.evaluations.groupby("generation"):
        ok = generation[generation["status"] == "ok"]
        failed = generation[generation["status"] == "failed"]
        assert failed["cost"].tolist() == [ok["cost"].max()] * 2
        assert failed["reason"].tolist() == ["simulation diverged at 3.1 s", "non-finite cost"]
    assert result.best_cost == result.evaluations.query("status == 'ok'")["cost"].min()


def test_a_generation_that_fails_entirely_gets_the_earlier_worst_cost():
    calls = []

    def evaluate(population):
        calls.append(1)
        if len(calls) == 1:
            return evaluate_quadratic(population)
        return [Evaluation(None, reason="crashed") for _ in population]

    result = run_tuning(GeneticAlgorithm(SPACE, seed=0, population_size=4), evaluate, 2, None)
    first, second = (g["cost"] for _, g in result.evaluations.groupby("generation"))
    assert second.tolist() == [first.max()] * 4
    with pytest.raises(RuntimeError, match="crashed"):
        run_tuning(GeneticAlgorithm(SPACE), lambda population: [Evaluation(None, "crashed")] * 10, 1, None)


# --- fitness functions -------------------------------------------------------------------------

@pytest.fixture
def cycling_trace():
    return pd.DataFrame({
        "time_s": [0.0, 0.02, 0.04, 0.06],
        "reference_velocity_rad_s": [1.0, 1.0, 1.0, 1.0],
        "crank_velocity_rad_s": [0.0, 0.5, 1.5, 1.0],  # |error| = 1, 0.5, 0.5, 0
        "stim_RQ": [0.5, 0.5, 0.0, 0.0],  # total 1.0, 2 stimulated samples
        "stim_LQ": [0.0, 0.0, 0.3, 0.3],  # total 0.6, 2
        "stim_RH": [0.0, 0.0, 0.2, 0.0],  # total 0.2, 1
        "stim_LH": [0.1, 0.0, 0.0, 0.0],  # total 0.1, 1
    })


def test_velocity_error_sums_the_absolute_error(cycling_trace):
    assert velocity_error(cycling_trace) == pytest.approx(2.0)
    assert fitness_function("velocity-error")(cycling_trace) == pytest.approx(2.0)


def test_balanced_adds_the_three_terms_of_section_5_3_2_1(cycling_trace):
    same_leg = abs(1.0 - 0.2) + abs(0.6 - 0.1)      # RQ-RH, LQ-LH totals
    between_legs = abs(1.0 - 0.6) + abs(0.2 - 0.1)  # RQ-LQ, RH-LH totals
    unstimulated = 4 - (2 + 2 + 1 + 1) / 4          # samples - mean stimulated samples
    assert balanced(cycling_trace) == pytest.approx(2.0 + same_leg + between_legs + unstimulated)  # 6.3
    weighted = fitness_function("balanced", unstimulated_weight=0.0)(cycling_trace)
    assert weighted == pytest.approx(2.0 + same_leg + between_legs)
    with pytest.raises(ValueError, match="'balanced' takes no option 'unstimulated'; it takes: same_leg_weight"):
        fitness_function("balanced", unstimulated=0.0)


def test_balanced_compares_every_pair_of_groups_of_a_leg(cycling_trace):
    trace = cycling_trace.assign(stim_RG=[0.4, 0.0, 0.0, 0.0], stim_LG=[0.0, 0.0, 0.4, 0.0])
    same_leg = (0.8 + 0.6 + 0.2) + (0.5 + 0.2 + 0.3)  # Q-H, Q-G, H-G of each leg
    between_legs = 0.4 + 0.1 + 0.0
    unstimulated = 4 - 8 / 6
    assert balanced(trace) == pytest.approx(2.0 + same_leg + between_legs + unstimulated)


def test_stimulation_cost_term_is_weighted(cycling_trace):
    assert stimulation_total(cycling_trace) == pytest.approx(1.9)
    assert fitness_function("velocity-error", stimulation_weight=2.0)(cycling_trace) == pytest.approx(2.0 + 3.8)


def test_rowing_speed_is_the_negated_speed_with_the_angle_unwrapped():
    trace = pd.DataFrame({
        "time_s": [0.0, 0.02, 0.04, 0.06],
        "seat_velocity_m_s": [0.1, -0.2, 0.3, 0.0],
        "motion_angle_rad": [6.0, 6.2, 0.1, 0.3],  # wraps through 2 pi between samples 1 and 2
        "stim_Q": [0.5, 0.5, 0.0, 0.0],
        "stim_H": [0.0, 0.0, 0.5, 0.5],
    })
    angle_travel_rad = 0.3 + 2 * math.pi - 6.0  # every step forward, 0.2 + 0.1832 + 0.2
    expected = -(0.6 + angle_travel_rad / 0.02)
    assert rowing_speed(trace) == pytest.approx(expected)
    assert fitness_function("rowing-speed", stimulation_weight=1.0)(trace) == pytest.approx(expected + 2.0)


def test_rowing_strokes_counts_complete_strokes_only():
    states = ["catch", "drive", "drive", "recovery", "drive", "drive", "recovery", "drive"]
    trace = pd.DataFrame({
        "time_s": [0.02 * k for k in range(8)],
        "seat_velocity_m_s": [9.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 9.0],
        "motion_angle_rad": [0.0, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 5.0],
        "fsc_state": states,
    })
    # Drive is entered at samples 1, 4 and 7: samples 1-6 hold the two complete strokes
    expected = -((0.1 + 0.2 + 0.3 + 0.4 + 0.5 + 0.6) + 5 * 0.1 / 0.02)
    assert fitness_function("rowing-strokes")(trace) == pytest.approx(expected)
    one_stroke = trace.assign(fsc_state=["catch"] + ["drive"] * 7)  # a seat swinging inside Drive
    assert fitness_function("rowing-strokes")(one_stroke) == 0.0


def test_user_fitness_function_by_module_name(tmp_path, monkeypatch, cycling_trace):
    (tmp_path / "my_costs.py").write_text(
        "def final_error(trace):\n"
        "    return abs(trace['reference_velocity_rad_s'].iloc[-1] - trace['crank_velocity_rad_s'].iloc[-1]) + 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert fitness_function("my_costs:final_error")(cycling_trace) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="cannot load"):
        fitness_function("my_costs:missing")
    with pytest.raises(ValueError, match="unknown fitness function"):
        fitness_function("speed")
