"""Automatic tuning: parameter spaces (space), the thesis's GA (ga) and CMA-ES (cmaes) as ask/tell
optimizers minimising a cost of a trace (fessim.analysis.fitness), NSGA-II/III over several objectives
and constraints (nsga, pareto_driver), and checkpointing drivers (driver). No simulation happens here.

Import from the modules: this package imports none of them, so the scenario schema can read a parameter
space without loading the optimizers (cma, pymoo).
"""
