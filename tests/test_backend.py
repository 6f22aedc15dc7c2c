"""The one init function's changes to Taichi's compile: what a kernel's error says is what Taichi says."""

import pytest
import taichi as ti


@ti.func
def _reads_an_undefined_name(x: ti.f64) -> ti.f64:
    return x + not_defined_anywhere  # noqa: F821  # the compile error under test


@ti.kernel
def _fails_to_compile(a: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    for i in range(a.shape[0]):
        a[i] = _reads_an_undefined_name(a[i]) + _reads_an_undefined_name(1.0)


def _compile_error(array):
    with pytest.raises(ti.TaichiNameError) as error:
        _fails_to_compile(array)
    return str(error.value)


def test_remembered_source_positions_word_errors_as_taichi_does(taichi_cpu):
    """Each node's position is worded once per process (engine.backend.remember_source_positions), and a compile
    error still names the file, the line and the node, in the same words as Taichi's own wording."""
    import numpy as np
    from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext

    remembered = ASTTransformerContext.get_pos_info
    assert remembered.remembers
    array = np.zeros(3)
    message = _compile_error(array)
    assert message == _compile_error(array)  # worded from what is remembered the second time
    ASTTransformerContext.get_pos_info = remembered.__wrapped__
    try:
        taichis_own = _compile_error(array)
    finally:
        ASTTransformerContext.get_pos_info = remembered
    assert message == taichis_own
    assert __file__ in message and "not_defined_anywhere" in message and "^" in message
