"""Whether the kernels run, and how they are compiled and cached.

numba is optional (the readable paths give the same bits): without it, on CPython 3.12+
(whose ``math.hypot`` and float ``sum`` differ from the 3.11 algorithms the kernels
reproduce), where numpy's OpenBLAS or libmujoco cannot be loaded, or with
``BIPED_KERNELS=0`` in the environment, :func:`enabled` is false and the loop runs the
readable paths; :func:`disabled` switches them on for a block (the bench's side by side,
the tests).

:func:`jit` compiles without fast-math (nothing reassociated, no fused multiply-adds) and
caches on disk (``__pycache__`` beside the package's files, or ``NUMBA_CACHE_DIR``). numba's
own cache is stamped with the hash of the one file that defines a function; a kernel here
also reads other files' functions and the layouts' offsets (frozen into its code as
constants), so this package's cache is stamped with the hash of all its files: any change
to any of them recompiles every kernel.
"""

from __future__ import annotations

import functools
import glob
import hashlib
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

numba: Any  # the module, or None where the kernels cannot run
llvm: Any
types: Any
_caching: Any
try:  # the accelerator is optional: the readable paths give the same bits
    import llvmlite.binding as _llvm_binding
    import numba as _numba
    from numba import types as _numba_types
    from numba.core import caching as _caching

    numba, llvm, types = _numba, _llvm_binding, _numba_types
except ImportError:  # pragma: no cover - exercised where numba is not installed
    numba = llvm = types = _caching = None
if sys.version_info >= (3, 12):  # pragma: no cover
    # CPython 3.12 changed math.hypot's algorithm (fma-based); only 3.11's is ported here
    numba = None

PACKAGE_DIR = Path(__file__).resolve().parent


def numpy_openblas() -> tuple[str, str]:
    """numpy's own OpenBLAS library and its symbol convention ("64": ILP64, ``64_`` suffix)."""
    libs = os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs")
    found = sorted(glob.glob(os.path.join(libs, "libscipy_openblas64_*.so")))
    if found:
        return found[0], "64"
    found = sorted(glob.glob(os.path.join(libs, "libscipy_openblas-*.so")))
    if found:
        return found[0], ""
    raise ImportError("numpy's bundled OpenBLAS was not found (numpy.libs)")


BLAS_WIDTH = ""  # "64" for numpy's ILP64 OpenBLAS (kernels.native declares its functions)
if numba is not None:
    try:  # the C libraries the kernels call, resolved by symbol name (cacheable)
        _blas_path, BLAS_WIDTH = numpy_openblas()
        llvm.load_library_permanently(_blas_path)
        _mujoco_libs = sorted(
            glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*"))
        )
        if not _mujoco_libs:
            raise ImportError("libmujoco not found beside the mujoco package")
        llvm.load_library_permanently(_mujoco_libs[0])
    except (ImportError, RuntimeError, OSError):  # pragma: no cover
        numba = None

_ENABLED = numba is not None and os.environ.get("BIPED_KERNELS", "1") != "0"


def available() -> bool:
    """Whether the compiled kernels can run here (numba importable, libraries found)."""
    return numba is not None


def enabled() -> bool:
    """Whether the loop uses the compiled kernels now (see :func:`disabled`)."""
    return _ENABLED


@contextmanager
def disabled() -> Iterator[None]:
    """Run the readable paths inside this block (the bench's side-by-side, the tests)."""
    global _ENABLED
    saved = _ENABLED
    _ENABLED = False
    try:
        yield
    finally:
        _ENABLED = saved


def sources_stamp(directory: Path) -> bytes:
    """The hash of the names and contents of every ``*.py`` file in ``directory``."""
    digest = hashlib.sha256()
    for path in sorted(directory.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.digest()


@functools.cache
def package_stamp() -> bytes:
    """:func:`sources_stamp` of this package (the on-disk cache's freshness), once a process."""
    return sources_stamp(PACKAGE_DIR)


if _caching is not None:

    class _PackageStamped:
        """A numba cache locator for this package's files, stamped by :func:`package_stamp`."""

        def get_source_stamp(self) -> bytes:
            return package_stamp()

        @classmethod
        def from_function(cls, py_func: Callable[..., Any], py_file: str) -> Any:
            if Path(py_file).resolve().parent != PACKAGE_DIR:
                return None
            return super().from_function(py_func, py_file)  # type: ignore[misc]

    class _UserDirLocator(_PackageStamped, _caching.UserProvidedCacheLocator):
        """``NUMBA_CACHE_DIR``, where set."""

    class _InTreeLocator(_PackageStamped, _caching.InTreeCacheLocator):
        """``__pycache__`` beside the package's files."""

    class _UserWideLocator(_PackageStamped, _caching.UserWideCacheLocator):
        """The user's cache directory, where ``__pycache__`` is not writable."""

    class _PackageCacheImpl(_caching.CompileResultCacheImpl):
        _locator_classes = [  # noqa: RUF012 - numba's own attribute, read per function
            _UserDirLocator,
            _InTreeLocator,
            _UserWideLocator,
        ]

    class PackageCache(_caching.FunctionCache):
        """numba's function cache, located and stamped by this package's locators."""

        _impl_class = _PackageCacheImpl


def jit(function: Callable[..., Any]) -> Any:
    """``numba.njit`` with the package's on-disk cache: no fast-math, so no reassociation
    and no FMA contraction; the plain function where numba is unavailable."""
    if numba is None:  # pragma: no cover
        return function
    dispatcher = numba.njit(nogil=False)(function)
    # what njit(cache=True) does (Dispatcher.enable_caching), with this package's cache
    dispatcher._cache = PackageCache(dispatcher.py_func)
    return dispatcher
