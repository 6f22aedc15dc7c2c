"""The physics: float64 NumPy references and their Taichi ``ti.func`` twins."""

from ..core.source_lookup import register_import_frames

register_import_frames()  # before the modules' Taichi functions are decorated
