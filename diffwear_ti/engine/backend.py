"""The one place where Taichi is initialised.

Taichi's ``ti.init`` destroys every field made before it, and a kernel called on
such a field crashes the process rather than raising. So the engine initialises
Taichi once per process, here, and engine objects create their fields after it.

The same call pins NumPy's BLAS/LAPACK to one thread for the process. The track's
modes come from an eigensolution whose last bits depend on how many threads the
BLAS splits it over, and a Dask worker runs with one BLAS thread: pinned, a
result is the same bits in a worker as in a single process (the engine's linear
algebra is a few small matrices set up once; it gains nothing from threads).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from contextlib import contextmanager, nullcontext

import numpy as np
from threadpoolctl import threadpool_limits

_state: dict = {}

ARCHS = ("cpu", "cuda", "auto")


def init_taichi(arch: str = "cpu", threads: int | None = None, debug: bool = False):
    """Initialise Taichi once for this process (float64, ``fast_math=False``).

    arch: ``"cpu"``, ``"cuda"`` or ``"auto"`` (CUDA when present, else CPU).
    threads: CPU worker threads (``None``: Taichi's default, all cores).
    A second call with the same settings returns the running backend; one with
    other settings raises, because re-initialising would invalidate every field.
    Returns the name of the backend in use ("cpu" or "cuda").
    """
    if arch not in ARCHS:
        raise ValueError(f"arch: must be one of {ARCHS}, got {arch!r}")
    if threads is not None and (not isinstance(threads, int) or isinstance(threads, bool) or threads < 1):
        raise ValueError(f"threads: must be a positive integer, got {threads!r}")
    settings = (arch, threads, bool(debug))
    if _state:
        if _state["settings"] != settings:
            raise RuntimeError(
                f"Taichi is already initialised with arch/threads/debug={_state['settings']}; "
                f"cannot re-initialise with {settings} in the same process"
            )
        return _state["backend"]
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
    import taichi as ti

    blas_limit = threadpool_limits(limits=1, user_api="blas")
    remember_source_positions()

    kwargs = {"default_fp": ti.f64, "default_ip": ti.i32, "fast_math": False, "debug": debug, "log_level": ti.WARN}
    # Taichi's own control-flow-graph passes (store-to-load forwarding, dead stores) scale worse than linearly with
    # a kernel's size: they were 2/3 of a 3-axle bogie kernel's 25 s compile. LLVM's optimiser does the same work on
    # the lowered code in a fraction of the time; the kernels run as fast, and bit-identically (studies/same_bits.py).
    kwargs["cfg_optimization"] = False
    if threads is not None:
        kwargs["cpu_max_num_threads"] = threads
    if arch == "cpu":
        ti.init(arch=ti.cpu, **kwargs)
    elif arch == "cuda":
        ti.init(arch=ti.cuda, enable_fallback=False, **kwargs)
    else:
        ti.init(arch=ti.gpu, **kwargs)
    backend = running_backend()
    _state.update(settings=settings, backend=backend, blas_limit=blas_limit)
    return backend


def remember_source_positions():
    """Taichi's front end, which turns a kernel's Python into Taichi IR at every process start (the offline cache
    only spares the back end), words each AST node's source position for its error messages: file, line and the
    line with a caret under the node, wrapped by textwrap. That was about half the front end's time, and a
    ``ti.func`` called in several places is transformed, and its positions worded, at each. Here each position
    is worded once per process: the same text, kept by everything that makes it (Taichi 1.7's
    ``ASTTransformerContext.get_pos_info``; nothing is changed where Taichi has it no more)."""
    from taichi.lang.ast import ast_transformer_utils

    context = getattr(ast_transformer_utils, "ASTTransformerContext", None)
    worded = getattr(context, "get_pos_info", None)
    if worded is None or getattr(worded, "remembers", False):
        return
    positions = {}

    def get_pos_info(ctx, node):
        body = getattr(node, "body", None)
        key = (
            ctx.file,
            ctx.func.func.__name__,
            ctx.lineno_offset,
            ctx.indent,
            type(node).__name__,
            node.lineno,
            node.end_lineno,
            node.col_offset,
            node.end_col_offset,
            body[0].lineno if isinstance(body, list) and body else None,
        )
        text = positions.get(key)
        if text is None:
            text = positions[key] = worded(ctx, node)
        return text

    get_pos_info.remembers, get_pos_info.__wrapped__ = True, worded
    context.get_pos_info = get_pos_info


def running_backend() -> str:
    """The running Taichi's backend: "cpu", "cuda", or Taichi's own name of another arch."""
    import taichi as ti

    arch_name = str(ti.lang.impl.current_cfg().arch).split(".")[-1]
    return "cpu" if arch_name in ("x64", "arm64") else arch_name


def on_cpu() -> bool:
    """Whether the running Taichi backend is the CPU."""
    return running_backend() == "cpu"


def nvidia_driver_present() -> bool:
    """Whether this machine has an NVIDIA driver (its /proc entry or nvidia-smi)."""
    return os.path.exists("/proc/driver/nvidia/version") or shutil.which("nvidia-smi") is not None


def cuda_usable() -> bool:
    """Whether Taichi starts on a CUDA device here: an NVIDIA driver, and ``ti.init(arch=ti.cuda)`` tried in
    a child process (a failed or a second ``ti.init`` cannot be undone in this one)."""
    if not nvidia_driver_present():
        return False
    probe = "import taichi as ti; ti.init(arch=ti.cuda, enable_fallback=False, log_level=ti.ERROR)"
    env = dict(os.environ, TI_SKIP_VERSION_CHECK="ON")
    return subprocess.run([sys.executable, "-c", probe], capture_output=True, env=env).returncode == 0


def taichi_settings():
    """(arch, threads, debug) of the running Taichi, or None before ``init_taichi``."""
    return _state.get("settings")


@contextmanager
def children_ignore_interrupts():
    """SIGINT ignored while the block starts child processes, which inherit it: a terminal's Ctrl-C reaches the
    whole process group, and this process alone answers it (each child would print its own traceback); the
    children end when this process closes them. Outside the main thread, where no handler can be set, this does
    nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextmanager
def held_interrupts():
    """Hold Ctrl-C back until the block ends, then raise it (KeyboardInterrupt).

    Taichi's decorators and compiler swallow an exception raised in some of their steps (bare
    ``except:`` in ``taichi.lang.kernel_impl._inside_class``, which every ``ti.func`` and ``ti.kernel``
    runs as it is defined, and in ``taichi.lang.util``, which the compiler runs); a KeyboardInterrupt
    raised there is lost and the run goes on. So imports of kernel modules and compiles run with SIGINT
    only noted, and the handler that was in place gets it when they end (Python's raises KeyboardInterrupt).
    Outside the main thread (a Dask worker's task), where Python delivers no signal, and where SIGINT is
    ignored, this does nothing."""
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or previous in (signal.SIG_IGN, None):
        yield
        return
    received = []
    signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        if callable(previous):
            previous(signal.SIGINT, None)
        else:  # SIG_DFL, back in place: the default action
            os.kill(os.getpid(), signal.SIGINT)


class LaunchClock:
    """Seconds spent in an engine object's kernel launches, by kind (``"dynamics"``, ``"rows"``, ...).

    Taichi compiles a kernel at its first call, so the first launch of each kind counts as compile
    (``compile_s``) and runs with Ctrl-C held back (:func:`held_interrupts`), and the later ones count as
    kernel time (``kernel_s[kind]``). A timed block ends with its results read back (or ``ti.sync()``),
    so a GPU's asynchronous launch is timed whole.
    """

    def __init__(self):
        self.compile_s = 0.0
        self.kernel_s: dict = {}

    @contextmanager
    def launch(self, kind: str):
        first = kind not in self.kernel_s
        start = time.perf_counter()
        with held_interrupts() if first else nullcontext():
            yield
        elapsed = time.perf_counter() - start
        if not first:
            self.kernel_s[kind] += elapsed
        else:
            self.compile_s += elapsed
            self.kernel_s[kind] = 0.0

    @property
    def total_kernel_s(self) -> float:
        return sum(self.kernel_s.values())


class KernelArrays:
    """The arrays an engine object hands its kernels, by name, each kept while its shape holds.

    On the CPU they are NumPy arrays, which a Taichi kernel reads and writes in place: no copy, and no
    launch of Taichi's own copy kernel, which costs about a millisecond a call, a dozen times a wear step.
    On a GPU they are device ndarrays, uploaded and read back explicitly, and they stay on the device
    between the launches that share them (a wear step's contact rows).
    """

    def __init__(self, host: bool | None = None):
        """host: NumPy arrays (default: on the CPU) or device ndarrays."""
        self.on_cpu = on_cpu() if host is None else bool(host)
        self._arrays: dict = {}
        self._held: dict = {}

    def constant(self, array, dtype=np.float64, vectors=False):
        """A table the kernels only read (not kept by name); ``vectors``: each row along the last axis is one
        element of a vector ndarray."""
        array = np.ascontiguousarray(array, dtype=dtype)
        if self.on_cpu:
            return array.copy()
        out = self._make_vectors(array.shape, dtype) if vectors else self._make(array.shape, dtype)
        out.from_numpy(array)
        return out

    def buffer(self, name, shape, dtype=np.float64):
        """The named array of this shape (its values are whatever the last use left)."""
        shape = tuple(int(n) for n in shape)
        held = self._arrays.get(name)
        if held is None or tuple(held.shape) != shape or held.dtype != self._dtype(dtype):
            held = self._make(shape, dtype)
            self._arrays[name] = held
        return held

    def upload(self, name, array, dtype=np.float64):
        """The named array holding ``array``'s values."""
        array = np.ascontiguousarray(array, dtype=dtype)
        out = self.buffer(name, array.shape, dtype)
        if self.on_cpu:
            np.copyto(out, array)
        else:
            out.from_numpy(array)
        return out

    def upload_unchanged(self, name, array, dtype=np.float64):
        """Like upload, but skips the copy when the same values are already there (a study's hardness
        rows, which every wear step uses)."""
        held = self._held.get(name)
        if held is not None and held.shape == array.shape and np.array_equal(held, array):
            return self._arrays[name]
        self._held[name] = np.array(array, copy=True)
        return self.upload(name, array, dtype)

    @staticmethod
    def to_host(array) -> np.ndarray:
        """A NumPy copy of a kernel array's values."""
        return np.array(array, copy=True) if isinstance(array, np.ndarray) else array.to_numpy()

    def _make(self, shape, dtype):
        if self.on_cpu:
            return np.empty(shape, dtype=dtype)
        import taichi as ti

        return ti.ndarray(dtype=self._dtype(dtype), shape=shape)

    def _make_vectors(self, shape, dtype):
        """A device ndarray of shape[:-1] vectors of shape[-1] values."""
        import taichi as ti

        return ti.Vector.ndarray(shape[-1], self._dtype(dtype), shape[:-1])

    def _dtype(self, dtype):
        """The element type of this kind's arrays for a NumPy dtype (float64 or int32)."""
        if self.on_cpu:
            return np.dtype(dtype)
        import taichi as ti

        return ti.i32 if np.dtype(dtype) == np.int32 else ti.f64
