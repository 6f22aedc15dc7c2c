"""The CUDA path against the CPU: the same mixed ensemble, its wear and a short study, to 1e-9 relative.

Runs wherever a CUDA device is present (a worker process initialises Taichi on CUDA); skipped elsewhere.
"""

import numpy as np
import pytest

from diffwear_ti.engine.backend import cuda_usable

pytestmark = pytest.mark.skipif(not cuda_usable(), reason="no CUDA device here")


def test_cuda_equals_cpu(tmp_path):
    from ensemble_case import run_worker

    cpu, cuda = (run_worker(tmp_path / f"{arch}.npz", threads=2, arch=arch) for arch in ("cpu", "cuda"))
    for name in ("normal_force_n", "creepage", "rail_deflection_m", "wear", "total", "study_profiles"):
        a, b = cuda[name], cpu[name]
        ok = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), ok), name
        scale = np.max(np.abs(b[ok]))
        assert np.max(np.abs(a[ok] - b[ok])) <= 1e-9 * scale, name
