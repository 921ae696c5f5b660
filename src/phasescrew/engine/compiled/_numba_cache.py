"""The two numba caches phasescrew puts on its kernels when their folder cannot be written: a read-only cache
(loads from the folder, saves nothing) and numba's own ``NullCache`` (neither loads nor saves).

numba internals (justified; ``tests/reliability/test_kernel_cache_modes.py`` fails if numba changes them):

* a dispatcher's cache is its ``_cache`` attribute, which :meth:`Dispatcher.enable_caching` sets to a
  ``numba.core.caching.FunctionCache``; phasescrew sets it to one of these instead;
* numba finds a cache's folder through its locator classes, the first of which
  (``UserProvidedCacheLocator``, ``numba.config.CACHE_DIR``) refuses a folder it cannot write into (it writes
  a temporary file there), and the next ones put the files elsewhere (``__pycache__`` beside the source, or
  the user's numba cache), where phasescrew's checksums never look. :class:`_FolderLocator` takes the folder
  as it is, so that a complete read-only cache is read, and only there.

Imported only once numba is (:func:`._runtime.kernels`).
"""

from __future__ import annotations

import os

from numba.core import config
from numba.core.caching import CompileResultCacheImpl, FunctionCache, NullCache, UserProvidedCacheLocator

__all__ = ["ReadOnlyCache", "NullCache", "read_only_cache", "COMPILED_HERE"]

#: Functions a read-only cache did not hold, compiled in this process (their files cannot be written).
COMPILED_HERE: list[str] = []


class _FolderLocator(UserProvidedCacheLocator):
    """``numba.config.CACHE_DIR``'s locator, without its test that the folder can be written."""

    def ensure_cache_path(self) -> None:
        if not os.path.isdir(self.get_cache_path()):
            raise OSError(f"no cache folder {self.get_cache_path()}")


class _FolderImpl(CompileResultCacheImpl):
    _locator_classes = [_FolderLocator]


class ReadOnlyCache(FunctionCache):
    """Loads a function's compiled code from phasescrew's folder; a function compiled here is not saved."""

    _impl_class = _FolderImpl

    def save_overload(self, sig, data) -> None:
        COMPILED_HERE.append(self._name)


def read_only_cache(py_func, folder) -> ReadOnlyCache:
    """A :class:`ReadOnlyCache` of ``py_func`` in ``folder`` (``numba.config.CACHE_DIR`` set for the moment)."""
    previous = config.CACHE_DIR
    config.CACHE_DIR = str(folder)
    try:
        return ReadOnlyCache(py_func)
    finally:
        config.CACHE_DIR = previous
