"""What is read from a run's trace: the section 5.3 metrics, energetics measures, costs and figures."""
