"""Automatic tuning: parameter spaces, the thesis's GA and CMA-ES (ask/tell, minimising a cost of a
trace: fessim.analysis.fitness), NSGA-II/III over several objectives and constraints, and
checkpointing drivers. No simulation happens here."""

from fessim.tuning.cmaes import CMAES
from fessim.tuning.driver import Evaluation, TuningResult, run_tuning
from fessim.tuning.ga import GeneticAlgorithm, roulette_wheel, selection_probabilities
from fessim.tuning.nsga import NSGA
from fessim.tuning.optimizer import AskTellOptimizer
from fessim.tuning.space import ParameterSpace, parse_window_bound, window_bound_name, window_bounds

OPTIMIZERS: dict[str, type[AskTellOptimizer]] = {"ga": GeneticAlgorithm, "cmaes": CMAES}

__all__ = ["AskTellOptimizer", "CMAES", "Evaluation", "GeneticAlgorithm", "NSGA", "OPTIMIZERS",
           "ParameterSpace", "TuningResult", "parse_window_bound", "roulette_wheel",
           "run_tuning", "selection_probabilities", "window_bound_name", "window_bounds"]
