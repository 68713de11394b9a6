"""The simulation: the Figure 4.2 loop, the plant seam and its engines, environment modifications, references."""
