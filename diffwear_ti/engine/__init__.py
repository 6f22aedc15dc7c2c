"""The Taichi engine: backend start-up, the rail beam and track models, contact rows, the ensemble kernel and its
host (the float64 references beside it are in :mod:`diffwear_ti.contact`)."""
