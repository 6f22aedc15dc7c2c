"""``diffwear info``: the backend Taichi starts on, the threads, the versions, whether a GPU is used."""

import os
import platform

import numpy
import taichi as ti

from ..core.version import VERSION
from ..engine.backend import cuda_usable, nvidia_driver_present
from ..runs.workflow import start_taichi


def cmd_info(arch="cpu", threads=None) -> int:
    """``diffwear info``: Taichi started on ``arch`` with ``threads``, and what it found, printed."""
    backend = start_taichi(arch, threads)
    driver = nvidia_driver_present()
    cuda = backend == "cuda" or cuda_usable()  # no probe without a driver (Taichi's own warns of libcuda)
    print(f"diffwear_ti {VERSION}")
    print(f"python {platform.python_version()}, numpy {numpy.__version__}, taichi {ti.__version__}")
    print(f"backend in use: {backend} (asked for {arch}), cpu threads: {threads or os.cpu_count()}")
    print(
        f"gpu: NVIDIA driver {'found' if driver else 'not found'}; Taichi starts on CUDA: "
        f"{'yes' if cuda else 'no'}; in use: {'yes' if backend == 'cuda' else 'no'}"
    )
    return 0
