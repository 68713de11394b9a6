"""The simulation: the Figure 4.2 loop, the plant seam and its two engines (OpenSim, and the tricycle reduced to its crank)."""
