"""Where the compiled kernels live on disk, and the checks that keep a damaged cache from giving a wrong number.

Folder
    phasescrew owns the folder numba caches its kernels in:
    ``<root>/kernels-<phasescrew version>-py<X.Y>-numba<version>-llvmlite<version>-<fingerprint>``,
    with ``<root>`` the environment variable ``PHASESCREW_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/phasescrew``, else ``~/.cache/phasescrew``, and
    ``<fingerprint>`` 16 hex digits of the SHA-256 of every ``.py`` file of
    :mod:`phasescrew.engine.compiled` (name and bytes). numba keys a cached
    function on its own source file only, while the kernels inline helpers of
    other files (``_passes.py`` inlines ``_state.py``'s, ``kernels.py`` both);
    a folder per fingerprint makes an edit of *any* file of the package (an
    upgrade, a patch) a new, empty cache instead of old code. Inside, numba
    keeps one sub-folder per source folder (``compiled_<sha1 of its path>``)
    with an index (``.nbi``) and object code (``.N.nbc``) per function.
    :func:`cache_folder` says where it is; clearing the cache is deleting that
    folder (or the whole root), at any time no phasescrew process is starting.

Integrity
    ``manifest.json`` in the folder holds the SHA-256 of every cache file,
    recorded (written atomically: a temporary file, then a rename) after the
    process that wrote the files checked them (:mod:`._selftest`). Before
    numba reads anything, :meth:`KernelCache.verify` compares every file with
    the manifest; a file that differs, cannot be read, or is not in it (a
    writer that died before recording) is discarded together with the other
    files of its function, which numba then compiles again. A load that still
    fails (an exception from numba) discards that function's files too and
    retries once. What a checksum cannot see (a file damaged before it was
    recorded) the self-test sees: it runs each kernel family once per process
    on a tiny fixed chain against stored values of the numpy engine.

Concurrency
    Every step that reads or writes the folder (verify, a kernel's first load
    or compile, record) holds an exclusive ``flock`` on ``<folder>/.lock``:
    processes starting together compile each kernel once, one after the
    other; the second loads what the first wrote. numba itself writes each
    file atomically.

Pruning
    Every process that loads kernels touches ``<folder>/last-used`` (its
    modification time is the folder's last use) and removes the other
    ``kernels-*`` folders of the root not used for :data:`PRUNE_AFTER_DAYS`
    (30) days (:func:`prune_unused`: the folders of earlier phasescrew,
    numba or llvmlite versions and of earlier sources; a folder without
    ``last-used``, written by a phasescrew before this, counts from its last
    change). A folder is removed only under its lock, taken without waiting
    (a process compiling in it keeps it), and after a last look at its age;
    it is renamed first (``<name>.deleting-<pid>``), so no process starts on
    a half-removed folder. Pruning never fails a run: whatever it cannot
    remove stays. A phasescrew version that still uses such a folder (one
    that does not touch ``last-used``) compiles its kernels there again.
    A compile worker's private root (``.build-*``, below) left by a killed
    process is removed after a day.

Compile workers
    Kernels compiled in worker processes (:mod:`._compile`: in parallel, or
    in the background while the numpy backend serves) are compiled into a
    private root each (``<root>/.build-*``: no lock is shared while they
    compile), self-tested there, and then adopted into the folder under its
    lock (:meth:`KernelCache.adopt`: every function the folder lacks, copied
    file by file, atomically, and recorded). A kernel's own files hold the
    code of every per-state pass it calls, so the passes' files are only what
    later compiles start from. :meth:`KernelCache.has_kernel` tells from the
    manifest alone, without importing numba, whether a kernel would load or
    compile.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import hashlib
import json
import os
import re
import shutil
import stat
import sys
import time
from pathlib import Path

from ..._io import atomic_write_text
from ...errors import KernelCacheError

__all__ = ["CACHE_ENV", "cache_root", "check_root", "cache_folder", "source_fingerprint", "KernelCache",
           "function_of", "prune_unused", "is_kernel_folder", "PRUNE_AFTER_DAYS", "FULL", "UNWRITABLE", "BUILD_PREFIX"]

CACHE_ENV = "PHASESCREW_CACHE_DIR"
MANIFEST = "manifest.json"
LOCK = ".lock"
LAST_USED = "last-used"
#: A kernel folder of the root not used for this many days is removed (:func:`prune_unused`).
PRUNE_AFTER_DAYS = 30
IN_USE = ".in-use"
_FOLDER_PREFIX = "kernels-"
_DELETING = ".deleting-"
#: The name of a folder :func:`cache_folder` makes (what pruning may remove, with phasescrew's manifest inside).
_FOLDER_NAME = re.compile(r"^kernels-[^/]+-py\d+\.\d+-numba[^/]+-llvmlite[^/]+-[0-9a-f]{16}$")
_DELETING_NAME = re.compile(r"^(?P<base>.+)\.deleting-(?P<pid>\d+)$")
#: errno values of a folder that cannot be written: read-only (the cache is read), or full (run uncached).
FULL = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
UNWRITABLE = FULL | {errno.EACCES, errno.EPERM, errno.EROFS}
#: Private cache roots of compile worker processes (:mod:`._compile`), in the root; removed after a day if left.
BUILD_PREFIX = ".build-"
_BUILD_DAYS = 1.0
_HERE = Path(__file__).resolve().parent
# numba's file names: ``<module>.<qualname>-<line>.py<ver>.nbi`` (the index) and ``...<ver>.<N>.nbc`` (object code).
_NUMBA_FILE = re.compile(r"^(?P<function>.+?)(?:\.\d+)?\.(?:nbi|nbc)$")


def cache_root() -> Path:
    """``PHASESCREW_CACHE_DIR``, else ``$XDG_CACHE_HOME/phasescrew``, else ``~/.cache/phasescrew``."""
    raw = os.environ.get(CACHE_ENV, "").strip()
    if raw:
        return Path(raw).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(xdg) if xdg else Path.home() / ".cache") / "phasescrew"


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _setup_error(path: Path, exc: OSError) -> KernelCacheError:
    return KernelCacheError(f"the compiled backend cannot use its kernel cache {path} ({_reason(exc)}); set "
                            f"{CACHE_ENV} to a folder it can use, or use backend='numpy' (PHASESCREW_BACKEND=numpy)")


def check_root(root) -> None:
    """:class:`~phasescrew.errors.KernelCacheError` naming the path when the cache's root cannot be a folder:
    below a file, a link that leads nowhere (a loop), a file. A root that does not exist yet is fine."""
    path = Path(root)
    if os.path.islink(path) and not path.exists():
        try:
            path.resolve(strict=True)
            why = "a symbolic link to nothing"
        except (OSError, RuntimeError):
            why = "a loop of symbolic links"
        raise KernelCacheError(f"the compiled backend's kernel cache root {path} is {why}; set {CACHE_ENV} to a "
                               "folder, or use backend='numpy' (PHASESCREW_BACKEND=numpy)")
    probe = path
    while not os.path.lexists(probe) and probe != probe.parent:
        probe = probe.parent
    if os.path.lexists(probe) and not probe.is_dir():
        what = "is a file" if probe == path else f"is below {probe}, which is not a folder"
        raise KernelCacheError(f"the compiled backend's kernel cache root {path} {what}; set {CACHE_ENV} to a "
                               "folder, or use backend='numpy' (PHASESCREW_BACKEND=numpy)")


def source_fingerprint() -> str:
    """SHA-256 (hex) of every ``.py`` file of this package, name and content, in name order."""
    h = hashlib.sha256()
    for path in sorted(_HERE.glob("*.py")):
        h.update(path.name.encode() + b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


@functools.cache
def _folder_name() -> str:
    """``kernels-<version>-py<X.Y>-numba<version>-llvmlite<version>-<fingerprint>``, computed at the first call
    of a process and kept: the sources, versions and interpreter of the kernels a process imports do not change
    while it runs, and a kernel's first use asks for the folder several times (2 ms each: the package metadata
    of numba and llvmlite, the sources read and hashed)."""
    from importlib.metadata import version

    from ..._version import __version__
    return (f"{_FOLDER_PREFIX}{__version__}-py{sys.version_info[0]}.{sys.version_info[1]}"
            f"-numba{version('numba')}-llvmlite{version('llvmlite')}-{source_fingerprint()[:16]}")


def cache_folder() -> Path:
    """The kernel cache of this phasescrew, Python, numba and llvmlite, and these sources (see the module doc)."""
    return cache_root() / _folder_name()


def function_of(rel: str) -> str:
    """The group of a cache file: its numba function (index and object code go together), else the file itself."""
    folder, _, name = rel.rpartition("/")
    m = _NUMBA_FILE.match(name)
    key = m.group("function") if m else name
    return f"{folder}/{key}" if folder else key


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class KernelCache:
    """One cache folder: its manifest of checksums, its lock, and the discarding of damaged functions."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.manifest_path = self.folder / MANIFEST
        self._depth = 0
        #: "write" (the folder is used as a cache), "read" (it cannot be written: read, never written, no
        #: lock) or "none" (nothing can be written or read there: the kernels run uncached); ``why`` says why.
        self.mode, self.why = "write", ""
        check_root(self.folder.parent)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            if exc.errno not in UNWRITABLE:
                raise _setup_error(self.folder, exc) from None
            self.mode, self.why = "none", _reason(exc)
            return
        try:
            os.close(os.open(self.folder / LOCK, os.O_RDWR | os.O_CREAT, 0o666))
        except OSError as exc:
            if exc.errno not in UNWRITABLE:
                raise _setup_error(self.folder, exc) from None
            full = exc.errno in FULL or not self.manifest_path.is_file()
            self.mode, self.why = ("none" if full else "read"), _reason(exc)

    def hold_in_use(self) -> int | None:
        """A shared ``flock`` on ``<folder>/.in-use``, held as long as the returned descriptor is open (this
        process's life): no pruner removes a folder a running process holds (see Pruning)."""
        try:
            import fcntl
            fd = os.open(self.folder / IN_USE, os.O_RDONLY | os.O_CREAT, 0o666)
        except (ImportError, OSError):
            return None
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return None
        return fd

    @contextlib.contextmanager
    def locked(self):
        """An exclusive lock on the folder (``flock`` on ``.lock``; none where ``fcntl`` does not exist).

        Re-entrant within a process (a second ``flock`` on a new descriptor would wait for the first);
        callers serialise their threads (:data:`._runtime._lock`).
        """
        if self._depth or self.mode != "write":      # a cache nobody writes needs no lock
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1
            return
        try:
            import fcntl
        except ImportError:                          # pragma: no cover - not POSIX
            yield
            return
        try:
            fd = os.open(self.folder / LOCK, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:
            raise _setup_error(self.folder, exc) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            self._depth = 1
            yield
        finally:
            self._depth = 0
            os.close(fd)                             # closing releases the lock

    def files(self) -> list[str]:
        """Cache files, relative to the folder (``/``-separated), without the manifest, the lock and temporaries."""
        return sorted(self._stats())

    def _stats(self) -> dict[str, os.stat_result]:
        """:meth:`files` -> its ``stat`` (links to files followed; links to folders neither listed nor entered).

        One walk of plain strings and one ``stat`` per entry: a kernel's first use snapshots the folder twice
        (:meth:`snapshot`, :meth:`record`), so this is on the way to every first use."""
        out = {}
        top = os.fspath(self.folder)
        for here, _dirs, names in os.walk(top):
            prefix = os.path.relpath(here, top).replace(os.sep, "/")
            prefix = "" if prefix == "." else prefix + "/"
            for name in names:
                rel = prefix + name
                if rel in (MANIFEST, LOCK, LAST_USED, IN_USE) or ".tmp." in name or name.endswith(".tmp"):
                    continue
                try:
                    st = os.stat(os.path.join(here, name))
                except OSError:
                    continue
                if stat.S_ISREG(st.st_mode):
                    out[rel] = st
        return out

    def touch(self) -> None:
        """Set ``last-used``'s modification time to now (creating it): this folder is in use (see Pruning)."""
        with contextlib.suppress(OSError):
            path = self.folder / LAST_USED
            with open(path, "a"):
                pass
            os.utime(path)

    def read_manifest(self) -> dict[str, str]:
        try:
            data = json.loads(self.manifest_path.read_text())
            files = data["files"]
            if isinstance(files, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in files.items()):
                return files
        except (OSError, ValueError, KeyError, TypeError):
            pass
        return {}

    def _write_manifest(self, files: dict[str, str]) -> None:
        atomic_write_text(self.manifest_path, json.dumps({"format": 1, "files": files}, indent=0, sort_keys=True))

    def verify(self) -> list[str]:
        """Discard every function with a file that differs from the manifest, is unreadable or unrecorded.

        Returns the discarded files (relative paths). Call under :meth:`locked`.
        """
        recorded = self.read_manifest()
        present = self.files()
        bad_groups = set()
        for rel in present:
            want = recorded.get(rel)
            try:
                ok = want is not None and _sha256(self.folder / rel) == want
            except OSError:
                ok = False
            if not ok:
                bad_groups.add(function_of(rel))
        for rel in recorded:
            if rel not in present:                   # an index without its object code, or the reverse
                bad_groups.add(function_of(rel))
        if not bad_groups:
            return []
        if self.mode != "write":                     # cannot be discarded: the caller runs uncached
            return sorted(rel for rel in present if function_of(rel) in bad_groups)
        return self._discard(bad_groups, recorded, present)

    def discard_functions(self, groups) -> list[str]:
        """Delete every file of these functions (see :func:`function_of`) and their manifest entries."""
        return self._discard(set(groups), self.read_manifest(), self.files())

    def discard_all(self) -> list[str]:
        """Delete every cache file and the manifest (the next process compiles everything again)."""
        present = self.files()
        return self._discard({function_of(rel) for rel in present}, self.read_manifest(), present)

    def _discard(self, groups: set, recorded: dict, present: list) -> list[str]:
        if self.mode != "write":
            return []
        gone = [rel for rel in present if function_of(rel) in groups]
        for rel in gone:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.folder / rel)
        kept = {rel: h for rel, h in recorded.items() if function_of(rel) not in groups}
        if kept != recorded:
            self._write_manifest(kept)
        return gone

    def has_kernel(self, name: str) -> bool:
        """Whether the manifest records kernel ``name``'s index and object code (checked, so it loads without a
        compile, unless a file was damaged since: :meth:`verify` then discards it). Reads no numba file."""
        pattern = re.compile(rf"^(?:.*/)?(?:kernels|derivative_kernels|frame_kernels)\.{re.escape(name)}-\d+\.py\d+\.")
        seen = {rel.rsplit(".", 1)[-1] for rel in self.read_manifest() if pattern.match(rel)}
        return "nbi" in seen and "nbc" in seen

    def adopt(self, source: Path) -> list[str]:
        """Copy into this folder every function of the kernel folder ``source`` that this one lacks (a compile
        worker's private folder, :mod:`._compile`), each file atomically, and record their checksums; returns
        the files copied. A function present here is left as it is (its index and object code belong together;
        a kernel's own files hold the code of every pass it calls). Call under :meth:`locked`."""
        source = Path(source)
        here = {function_of(rel) for rel in self.files()}
        theirs = KernelCache(source)
        copied = []
        before = self.snapshot()
        recorded = theirs.read_manifest()
        for rel in theirs.files():
            if function_of(rel) in here or rel not in recorded:     # ours already, or not checked there
                continue
            target = self.folder / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp = target.with_name(f"{target.name}.tmp.{os.getpid()}")
            shutil.copyfile(source / rel, tmp)
            os.replace(tmp, target)
            copied.append(rel)
        self.record(before)
        return copied

    def snapshot(self) -> dict[str, tuple[int, int]]:
        """``{file: (mtime_ns, size)}`` now: :meth:`record` re-checksums what changed after it."""
        return {rel: (st.st_mtime_ns, st.st_size) for rel, st in sorted(self._stats().items())}

    def record(self, before: dict[str, tuple[int, int]] | None = None) -> None:
        """Checksum every file not in the manifest, or changed since the snapshot ``before`` (this process wrote
        it, under the lock), into the manifest (written atomically). Call under :meth:`locked`. Nothing is
        recorded unless the folder is written (``mode`` "write")."""
        if self.mode != "write":
            return
        recorded = self.read_manifest()
        files = dict(recorded)
        now = self.snapshot()
        for rel, stamp in now.items():
            if rel not in files or (before is not None and before.get(rel) != stamp):
                try:
                    files[rel] = _sha256(self.folder / rel)
                except OSError:
                    files.pop(rel, None)
        for rel in list(files):
            if rel not in now:
                del files[rel]
        if files != recorded:
            self._write_manifest(files)


def _newest_change(folder: Path) -> float:
    """The newest modification time of anything inside ``folder`` (files and folders, links not followed),
    ``last-used`` included: when it was last used or written."""
    newest = os.lstat(folder).st_mtime
    for top, dirs, files in os.walk(folder):
        for name in dirs + files:
            with contextlib.suppress(OSError):
                newest = max(newest, os.lstat(os.path.join(top, name)).st_mtime)
    return newest


def _unused_for(folder: Path, seconds: float, now: float) -> bool:
    """Whether nothing in ``folder`` changed for ``seconds`` (:func:`_newest_change`); a ``last-used`` touched
    since answers without the walk (it is one of the times the walk takes the newest of)."""
    with contextlib.suppress(OSError):
        if now - os.lstat(folder / LAST_USED).st_mtime < seconds:
            return False
    return now - _newest_change(folder) >= seconds


def is_kernel_folder(path: Path) -> bool:
    """A folder phasescrew's compiled backend made: its name is :func:`cache_folder`'s pattern and it holds
    phasescrew's ``manifest.json`` (``{"format": 1, "files": {...}}``); never a link."""
    if not _FOLDER_NAME.match(path.name) or path.is_symlink() or not path.is_dir():
        return False
    try:
        data = json.loads((path / MANIFEST).read_text())
        return data.get("format") == 1 and isinstance(data.get("files"), dict)
    except (OSError, ValueError, AttributeError):
        return False


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def prune_unused(root, keep, days: float = PRUNE_AFTER_DAYS, now: float | None = None) -> list[Path]:
    """Remove the kernel folders of ``root`` (:func:`is_kernel_folder`) other than ``keep`` not used for
    ``days`` days, by the newest modification time inside (see the module doc, Pruning); returns the folders
    removed. Never raises ``OSError``: what it cannot remove stays. Anything else in ``root`` is never touched."""
    root, keep = Path(root), Path(keep)
    now = time.time() if now is None else float(now)
    seconds = float(days) * 86400.0
    removed: list[Path] = []
    try:
        entries = sorted(root.iterdir())
    except OSError:
        return removed
    for path in entries:
        if path.name.startswith(BUILD_PREFIX):          # a compile worker's folder left by a killed process
            with contextlib.suppress(OSError):
                if (not path.is_symlink() and path.is_dir()
                        and now - os.stat(path).st_mtime >= _BUILD_DAYS * 86400.0):
                    shutil.rmtree(path, ignore_errors=True)
            continue
        if path.name == keep.name:
            continue
        try:
            m = _DELETING_NAME.match(path.name)
            if m:                                        # a pruner that died halfway: finish its work
                if (_FOLDER_NAME.match(m.group("base")) and not path.is_symlink() and path.is_dir()
                        and not _pid_alive(int(m.group("pid")))):
                    if (path / MANIFEST).is_file():      # removed last: a folder of ours until then
                        _remove(path)
                    else:
                        os.rmdir(path)                   # only if empty (its last step)
                continue
            if not is_kernel_folder(path) or not _unused_for(path, seconds, now):
                continue
            doomed = _claim(path, seconds, now)
            if doomed is not None:
                _remove(doomed)
                removed.append(path)
        except OSError:
            continue
    return removed


def _remove(folder: Path) -> None:
    """Delete ``folder``: everything but its manifest first, the manifest last, then the folder (a pruner that
    dies halfway leaves a folder still recognisable as phasescrew's). Errors are ignored."""
    for top, dirs, files in os.walk(folder, topdown=False):
        for name in files:
            if top == str(folder) and name == MANIFEST:
                continue
            with contextlib.suppress(OSError):
                os.unlink(os.path.join(top, name))
        for name in dirs:
            path = os.path.join(top, name)
            with contextlib.suppress(OSError):
                os.unlink(path) if os.path.islink(path) else os.rmdir(path)
    with contextlib.suppress(OSError):
        os.unlink(folder / MANIFEST)
    with contextlib.suppress(OSError):
        os.rmdir(folder)


def _claim(folder: Path, seconds: float, now: float) -> Path | None:
    """Under ``folder``'s lock and its in-use lock, both taken without waiting, and if still unused: rename it
    out of the way."""
    fds = []
    try:
        for name in (LOCK, IN_USE):
            try:
                fd = os.open(folder / name, os.O_RDONLY)     # no O_CREAT: a folder without the file has no holder
            except FileNotFoundError:
                continue
            fds.append(fd)
            if not _try_lock(fd):                        # a process verifying, compiling or running: in use
                return None
        if not _unused_for(folder, seconds, now):        # touched while we looked
            return None
        doomed = folder.with_name(f"{folder.name}{_DELETING}{os.getpid()}")
        os.rename(folder, doomed)
        return doomed
    finally:
        for fd in fds:
            os.close(fd)


def _try_lock(fd: int) -> bool:
    """An exclusive ``flock`` on ``fd`` without waiting (True where ``fcntl`` does not exist)."""
    try:
        import fcntl
    except ImportError:                                  # pragma: no cover - not POSIX
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True
