"""diffwear_ti: differential rail wear along the running surface (Sichani & Bezin's method).

The public face: a config (:class:`Config`, :func:`load_config`, :func:`preset`), a run (:func:`run_configs`
checks and runs a config with its sweep; :func:`run_study` is the bare wear loop of one group of variants), its
result (:class:`StudyResult`), and the answers built on runs (:mod:`diffwear_ti.answers`: the acceptance
envelope, the assessment of measured welds). The layers underneath, in pipeline order: ``core``, ``config``,
``physics``, ``engine``, ``results``, ``study``, ``runs``, ``answers``, ``report`` (docs/developers.md).

The config names load at once; the names that need the engine load on first use, so that importing the
package starts no Taichi (the command line imports the engine itself, under held interrupts).
"""

import importlib

from .config.groups import Contact, Fatigue, Numerics, Plasticity, Rail, Section, Study, Track, Traffic, WearLaw
from .config.study_config import Config, config_to_toml, load_config, preset, save_config
from .config.variant import Variant
from .config.vehicle import Vehicle
from .core.errors import ParameterError
from .core.version import VERSION as __version__

ON_FIRST_USE = {
    "run_study": "diffwear_ti.study.run",
    "run_configs": "diffwear_ti.runs.runner",
    "StudyResult": "diffwear_ti.results.result",
    "envelope": "diffwear_ti.answers.envelope",
    "assess": "diffwear_ti.answers.assess",
    "contact_patch": "diffwear_ti.contact.quasi_static_contact",
    "passage": "diffwear_ti.runs.passage_run",
}
"""Public names whose modules import the engine (Taichi), by the module that defines them."""


def __getattr__(name):
    if name in ON_FIRST_USE:
        module = importlib.import_module(ON_FIRST_USE[name])
        return module if module.__name__.endswith("." + name) else getattr(module, name)
    raise AttributeError(f"module 'diffwear_ti' has no attribute {name!r}")


__all__ = [  # noqa: PLE0604  # with the names imported on first use
    "Config",
    "Contact",
    "Fatigue",
    "Numerics",
    "ParameterError",
    "Plasticity",
    "Rail",
    "Section",
    "Study",
    "Track",
    "Traffic",
    "Variant",
    "Vehicle",
    "WearLaw",
    "config_to_toml",
    "load_config",
    "preset",
    "save_config",
    "__version__",
    *ON_FIRST_USE,
]  # the names imported on first use
