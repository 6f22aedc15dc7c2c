"""Taichi's decorators tell a method from a function by the source line two frames up; with importlib's frozen
modules mapped to their file names (core.source_lookup) the look-up is a dictionary hit and the answer the same."""

import importlib.util
import inspect
import sys
import textwrap

from diffwear_ti.core.source_lookup import IMPORT_MODULES, register_import_frames

DECORATED = textwrap.dedent(
    """
    import taichi as ti


    @ti.func
    def at_the_top(x):
        return x + 1


    @ti.data_oriented
    class Holder:
        @ti.func
        def in_a_class(self, x):
            return x + 2
    """
)


def test_importlib_frames_map_to_their_modules():
    register_import_frames()
    for name in IMPORT_MODULES:
        assert inspect.getmodule(None, f"<frozen {name}>") is sys.modules[name]


def test_decorators_still_tell_a_method_from_a_function(tmp_path):
    register_import_frames()
    path = tmp_path / "decorated_module.py"
    path.write_text(DECORATED)
    spec = importlib.util.spec_from_file_location("decorated_module", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.at_the_top.func.classfunc is False
    assert module.Holder.in_a_class.func.classfunc is True
