"""From a config to a result: sweep planning, the checks before a run, the one runner (in process or on a Dask
cluster)."""
