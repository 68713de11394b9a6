"""The data layer is light: validating a scenario with a tuning table imports neither OpenSim nor the
optimizers (issue 22: the schema checks a fitness name and a parameter space without importing the optimizers)."""

import subprocess
import sys


def test_a_tuned_scenario_validates_without_opensim_or_the_optimizers():
    code = ("import sys; import fessim; "
            "fessim.build_scenario({'tuning': {'fitness': 'balanced', 'fitness_options': {'unstimulated_weight': 0.5}}}).digest(); "
            "print(sorted(m for m in ('opensim', 'cma', 'pymoo', 'fessim.tuning.ga', 'fessim.tuning.cmaes', 'fessim.tuning.nsga', 'fessim.sim', 'matplotlib') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"
