"""The inputs of Figure 4.2 around the plant, pure Python: the reference I (step, ramp), the environment
modifications P (sensor noise, fatigue, crank load), and building them and the stimulation layer from a
scenario's data."""
