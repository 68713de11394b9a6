"""Controllers of Figure 4.2, pure Python: no OpenSim import anywhere in this package."""
