"""The integrators a scenario may name and the two fidelities, free of OpenSim (fessim.sim.opensim_plant maps
each name to OpenSim's Manager method; each exercise owns its settings per integrator).

"thesis" is OpenSim's default Runge-Kutta-Merson, as the thesis ran it; "default" is Runge-Kutta 3,
for cycling at a looser accuracy with a step bound (fessim.exercises.cycling_exercise). Measured
with bench/bench_speed_levers.py against a Runge-Kutta-Merson 1e-6 reference (cycling, 30 s) and
1e-7 (rowing, 10 s of constant-0.50: seat position at most 0.17 mm off at RK3 1e-5, 0.46 mm at
Merson 1e-5).
"""

INTEGRATOR_NAMES = (
    "runge-kutta-merson",  # OpenSim's default
    "runge-kutta-2",
    "runge-kutta-3",
    "runge-kutta-feldberg",
    "semi-explicit-euler-2",  # SCONE's default
    "cpodes",
)
FIDELITY = {"default": "runge-kutta-3", "thesis": "runge-kutta-merson"}
