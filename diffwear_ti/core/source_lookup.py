"""Where Taichi's decorators look up source lines, made a dictionary look-up.

``ti.func`` and ``ti.kernel`` read the source line two frames above the function they decorate, to tell a method
(that frame runs a ``class`` statement) from a function. For a function at a module's top that frame is importlib's,
which runs the module, and its file name, ``<frozen importlib._bootstrap>``, is one ``inspect.getmodule`` cannot map
to a module: it scans every loaded module at each decoration (about 0.1 s of importing the package's several hundred
Taichi functions). :func:`register_import_frames` enters importlib's frozen modules in inspect's own file-to-module
map, so the look-up is one hit; the answer is the same (a frozen module has no source lines, so not a method)."""

import inspect
import sys

IMPORT_MODULES = ("importlib._bootstrap", "importlib._bootstrap_external")


def register_import_frames():
    """Maps the file names of importlib's frozen modules to the modules, in ``inspect.modulesbyfile``."""
    for name in IMPORT_MODULES:
        if name in sys.modules:
            inspect.modulesbyfile.setdefault(f"<frozen {name}>", name)
