"""The CUDA path against the CPU: the same mixed ensemble, its wear and a short study, to 1e-9 relative.

Runs wherever a CUDA device is present (a worker process initialises Taichi on CUDA); skipped elsewhere.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).parent


def cuda_present() -> bool:
    if not (os.path.exists("/proc/driver/nvidia/version") or shutil.which("nvidia-smi")):
        return False
    probe = "import taichi as ti; ti.init(arch=ti.cuda, enable_fallback=False, log_level=ti.ERROR)"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True).returncode == 0


pytestmark = pytest.mark.skipif(not cuda_present(), reason="no CUDA device here")


def run_worker(tmp_path, arch):
    out = tmp_path / f"{arch}.npz"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]))
    subprocess.run([sys.executable, str(HERE / "ensemble_case.py"), "2", str(out), arch], check=True, env=env,
                   cwd=str(HERE))
    return np.load(out)


def test_cuda_equals_cpu(tmp_path):
    cpu, cuda = run_worker(tmp_path, "cpu"), run_worker(tmp_path, "cuda")
    for name in ("normal_force_n", "creepage", "rail_deflection_m", "wear", "total", "study_profiles"):
        a, b = cuda[name], cpu[name]
        ok = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), ok), name
        scale = np.max(np.abs(b[ok]))
        assert np.max(np.abs(a[ok] - b[ok])) <= 1e-9 * scale, name
