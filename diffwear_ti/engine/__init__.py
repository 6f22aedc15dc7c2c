"""The Taichi engine: backend start-up, the rail beam and track models, contact rows, the ensemble kernel and its
host (the float64 references beside it are in :mod:`diffwear_ti.contact`)."""

from ..core.source_lookup import register_import_frames

register_import_frames()  # before the modules' Taichi functions are decorated
