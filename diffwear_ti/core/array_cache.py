"""Arrays computed once and kept on disk between processes: the elastic limit tables of a Poisson's ratio the
package does not ship, the track's modes, the Hertz shape table. Each is a ``.npz`` file in the cache folder
(``$DIFFWEAR_CACHE_DIR``, default ~/.cache/diffwear_ti) named by a key of everything its values come from, so a
file is read back only for the same inputs, the same code and the same linear algebra, and the values read are
the bits the computation gave. A cache that cannot be read is computed again; one that cannot be written is
skipped."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_info

from .atomic import atomic_path, exclusive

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
    """What a dense eigensolution's last bits depend on besides its inputs: NumPy's version and each BLAS library
    it loaded (its kind, version, the kernels it picked for this CPU, and its thread count)."""
    blas = tuple(
        (info.get("internal_api"), info.get("version"), info.get("architecture"), info.get("num_threads"))
        for info in threadpool_info()
        if info.get("user_api") == "blas"
    )
    return np.__version__, blas


def read_arrays(path) -> dict | None:
    """The arrays of the ``.npz`` file at ``path``, or None where it is missing or cannot be read."""
    try:
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    except (OSError, KeyError, ValueError, EOFError):
        return None


def cached_arrays(path, compute) -> dict:
    """The dict of arrays kept at ``path``, or ``compute()``'s, then kept there. Processes sharing the cache folder
    compute it one at a time: one that waited reads the file the first wrote."""
    path = Path(path)
    arrays = read_arrays(path)
    if arrays is not None:
        return arrays
    with exclusive(path):
        arrays = read_arrays(path)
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
