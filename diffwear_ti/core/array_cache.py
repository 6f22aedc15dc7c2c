"""Arrays computed once and kept on disk between processes: the elastic limit tables of a Poisson's ratio the
package does not ship, the track's modes, the Hertz shape table. Each is a ``.npz`` file in the cache folder
(``$DIFFWEAR_CACHE_DIR``, default ~/.cache/diffwear_ti). The modes' and the Hertz table's files are named by a key
(:func:`content_key`) of everything their values come from (the inputs, the module's code, NumPy and its BLAS on
this CPU: :func:`linear_algebra_key`), so a file is read back only where computing afresh would give the same bits;
the limit tables' by their format version and Poisson's ratio. A file that cannot be read is computed again; a
folder that cannot be written is skipped. Nothing is removed: the folder can be deleted at any time."""

from __future__ import annotations

import hashlib
import os
import platform
import zipfile
from pathlib import Path

import numpy as np
from numpy.lib.introspect import opt_func_info
from threadpoolctl import threadpool_info

from .atomic import atomic_path, exclusive
from .version import VERSION

CACHE_DIR_ENV = "DIFFWEAR_CACHE_DIR"


def cache_folder() -> Path:
    """The folder the cached arrays live in (``$DIFFWEAR_CACHE_DIR``, default ~/.cache/diffwear_ti)."""
    return Path(os.environ.get(CACHE_DIR_ENV, Path.home() / ".cache" / "diffwear_ti"))


def content_key(*parts) -> str:
    """A hex digest of ``parts`` (arrays with their dtype and shape, bytes, strings and numbers, in order): the
    same parts give the same key, and a change of any value, type or order another."""
    digest = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            array = np.ascontiguousarray(part)
            digest.update(f"array {array.dtype.str} {array.shape}".encode())
            digest.update(array.tobytes())
        elif isinstance(part, bytes):
            digest.update(b"bytes %d " % len(part) + part)
        else:
            text = repr(part)
            digest.update(f"{type(part).__name__} {len(text)} {text}".encode())
    return digest.hexdigest()[:32]


def linear_algebra_key() -> tuple:
    """What a computation's last bits depend on besides its inputs and code: NumPy's version, the machine, the code
    paths NumPy dispatched to for this CPU (``numpy.lib.introspect.opt_func_info``: the same float64 function runs
    other SIMD code on another CPU, as ``NPY_DISABLE_CPU_FEATURES`` can change), and each BLAS library loaded (its
    kind, version, the kernels it picked for this CPU and its thread count: a multithreaded eigensolution differs
    in its last bits), in a fixed order."""
    blas = sorted(
        tuple(str(info.get(k)) for k in ("internal_api", "version", "architecture", "num_threads", "filepath"))
        for info in threadpool_info()
        if info.get("user_api") == "blas"
    )
    return np.__version__, platform.machine(), repr(opt_func_info()), tuple(blas)


def code_key(path) -> bytes:
    """The code of the module file at ``path``, as part of a key (where only its bytecode is installed, the package's
    version stands for it)."""
    try:
        return Path(path).read_bytes()
    except OSError:
        return f"diffwear_ti {VERSION} {Path(path).name}".encode()


def read_arrays(path, names=None) -> dict | None:
    """The arrays of the ``.npz`` file at ``path``, or None where it is missing, cannot be read (a truncated or
    damaged file) or lacks one of ``names``."""
    try:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
        return None
    if names is not None and not set(names) <= set(arrays):
        return None
    return arrays


def cached_arrays(path, compute, names=None) -> dict:
    """The dict of arrays kept at ``path`` (every one of ``names`` there), or ``compute()``'s, then kept there (a
    file that cannot be read is replaced). Processes sharing the cache folder compute it one at a time: one that
    waited reads the file the first wrote."""
    path = Path(path)
    arrays = read_arrays(path, names)
    if arrays is not None:
        return arrays
    with exclusive(path):
        arrays = read_arrays(path, names)
        if arrays is not None:
            return arrays
        arrays = compute()
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(path) as partial, open(partial, "wb") as fh:
                np.savez(fh, **arrays)
        except OSError:
            pass
    return arrays
