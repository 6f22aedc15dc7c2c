"""The one comparison of two study results, bit for bit, that the tests of reproducibility share."""

import numpy as np


def assert_same_result(a, b, labels=True):
    """Profiles, wear, MGT and every metric and diagnostic equal to the bit (and, with ``labels``, the variants'
    names)."""
    if labels:
        assert a.variant_names == b.variant_names
    for name in ("mgt", "profiles_m", "wear_m"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert set(a.metrics) == set(b.metrics) and set(a.diagnostics) == set(b.diagnostics)
    for k in b.metrics:
        assert np.array_equal(a.metrics[k], b.metrics[k]), k
    for k in b.diagnostics:
        assert np.array_equal(a.diagnostics[k], b.diagnostics[k]), k
