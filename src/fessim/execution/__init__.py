"""Running many simulations: studies on Dask, batch clusters, worker checks, results coming home, tuning runs."""
