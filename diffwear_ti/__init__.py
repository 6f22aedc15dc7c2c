"""diffwear_ti: differential rail wear along the running surface.

Parameters (:mod:`diffwear_ti.parameters`) are data; the float64 physics
references live in :mod:`diffwear_ti.physics`; Taichi is initialised only
through :func:`diffwear_ti.backend.init_taichi`.
"""

from .config.parameters import (Config, Contact, Numerics, ParameterError, Plasticity, Rail, Section, Study, Track, Traffic,
                         Variant, Vehicle, WearLaw, config_to_toml, load_config, preset, save_config)

__version__ = "0.1.0"

__all__ = ["Config", "Contact", "Numerics", "ParameterError", "Plasticity", "Rail", "Section", "Study", "Track", "Traffic", "Variant",
           "Vehicle", "WearLaw",
           "config_to_toml", "load_config", "preset", "save_config", "__version__"]
