"""The CUDA path against the CPU: the same mixed ensemble, its wear and a short study, to 1e-9 relative.

Runs wherever a CUDA device is present (a worker process initialises Taichi on CUDA); skipped elsewhere.
"""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest


def cuda_present() -> bool:
    if not (os.path.exists("/proc/driver/nvidia/version") or shutil.which("nvidia-smi")):
        return False
    probe = "import taichi as ti; ti.init(arch=ti.cuda, enable_fallback=False, log_level=ti.ERROR)"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True).returncode == 0


pytestmark = pytest.mark.skipif(not cuda_present(), reason="no CUDA device here")


def test_cuda_equals_cpu(tmp_path):
    from ensemble_case import run_worker

    cpu, cuda = (run_worker(tmp_path / f"{arch}.npz", threads=2, arch=arch) for arch in ("cpu", "cuda"))
    for name in ("normal_force_n", "creepage", "rail_deflection_m", "wear", "total", "study_profiles"):
        a, b = cuda[name], cpu[name]
        ok = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), ok), name
        scale = np.max(np.abs(b[ok]))
        assert np.max(np.abs(a[ok] - b[ok])) <= 1e-9 * scale, name
