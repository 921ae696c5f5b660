"""File output and JSON safety, shared by every layer that writes.

Atomic output: every file is written to a temporary file beside its target,
then renamed; a set of files (a robot's three reports, the index's three)
is renamed together and removed together on failure (:func:`write_set`).
An interrupted run (Ctrl-C, crash) never leaves a half-written report.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import signal
import tempfile
import threading
from enum import Enum
from pathlib import Path

import numpy as np

__all__ = ["report_json", "encode_text", "TEXT_ERRORS", "atomic_write_text", "atomic_write_bytes", "atomic_savefig", "palette_png", "write_set",
           "recover", "signals_deferred", "jsonable", "file_stem",
           "read_capped", "capped_lines", "folder_lock", "FolderBusy", "MAX_CAPTURED_BYTES", "MAX_CAPTURED_LINE"]

#: Captured output (what an implementation, urdfdom or a peer prints) kept per capture: the first this many bytes;
#: the rest is counted, not kept (:func:`read_capped`), so a 20 MB line never reaches a report.
MAX_CAPTURED_BYTES = 64 * 1024
#: Characters kept of one captured line (the rest counted in the line).
MAX_CAPTURED_LINE = 500

_UMASK = os.umask(0o022)      # read the process umask once (mkstemp files are 0600; reports are for reading)
os.umask(_UMASK)


#: How text that UTF-8 cannot encode reaches a file: a lone surrogate (``os.fsdecode`` of a byte that is not
#: UTF-8, in an implementation's message) is written as its escape, ``\\udcff``, never an ``UnicodeEncodeError``
#: that loses the run.
TEXT_ERRORS = "backslashreplace"


def encode_text(text: str) -> bytes:
    """``text`` as UTF-8, with :data:`TEXT_ERRORS` for what UTF-8 cannot encode: every text phasescrew writes."""
    return text.encode("utf-8", TEXT_ERRORS)


#: Temporary files and journals are named with the writer's pid (``.ps-<pid>-*.tmp``, ``.ps-journal-<pid>-*``):
#: what a writer that died left behind is recognised by the pid of a process that no longer exists.
_TEMP = re.compile(r"^\.ps-(?:(?P<pid>\d+)-)?[^/]*\.tmp$")
_JOURNAL = re.compile(r"^\.ps-journal-(?P<pid>\d+)-[0-9a-f]+\.json$")
_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


def _temp_beside(path: Path) -> str:
    """A new temporary file in ``path``'s folder, with a short name (any legal target name stays legal)."""
    fd, tmp = tempfile.mkstemp(prefix=f".ps-{os.getpid()}-", suffix=".tmp", dir=path.parent)
    os.close(fd)
    return tmp


def _fill(tmp: str, data: bytes) -> None:
    with open(tmp, "wb") as fh:
        os.fchmod(fh.fileno(), 0o666 & ~_UMASK)
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def _named(exc: OSError, path: Path) -> OSError:
    """``exc`` with the target file in its message (a full disk names no file otherwise)."""
    reason = exc.strerror or str(exc)
    return type(exc)(exc.errno, f"cannot write {path}: {reason}") if exc.errno else OSError(f"cannot write {path}: {exc}")


@contextlib.contextmanager
def signals_deferred():
    """Within the block, SIGINT, SIGTERM and SIGHUP are held: each one that arrives is acted on as its handler
    says once the block is over (main thread only; elsewhere no signal raises, and nothing is changed).

    The bookkeeping of a commit (renames and the record of what was renamed) cannot be cut in the middle by an
    interrupt, whichever thread the kernel delivers the signal to: Python runs every handler in the main
    thread, and here the handler only notes the signal.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    saved = {}
    for s in _SIGNALS:
        with contextlib.suppress(OSError, ValueError, TypeError):
            saved[s] = signal.signal(s, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        for s, old in saved.items():
            with contextlib.suppress(OSError, ValueError, TypeError):
                signal.signal(s, old)
        for signum in held[:1]:                        # the first one; repeats while it was held are the same
            old = saved.get(signum)
            if callable(old):
                old(signum, None)
            elif old == signal.SIG_DFL:
                os.kill(os.getpid(), signum)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:                                    # another user's process: alive
        return True
    return True


def _roll_back(journal: Path) -> None:
    """Put back what the set recorded in ``journal`` replaced or removed, remove what it created, then the journal."""
    base = journal.parent
    try:
        record = json.loads(journal.read_text())
        entries, removed = list(record["entries"]), list(record.get("remove", []))
    except (OSError, ValueError, KeyError, TypeError):
        return                                         # not readable: left for a person to look at
    for e in entries + removed:
        target = base / e.get("target", e.get("path", ""))
        backup = base / e["backup"] if e.get("backup") else None
        with contextlib.suppress(OSError):
            if backup is not None and backup.exists():
                os.replace(backup, target)
            elif backup is None and "temp" in e:       # created by the set: not there before
                target.unlink(missing_ok=True)
        if e.get("temp"):
            with contextlib.suppress(OSError):
                (base / e["temp"]).unlink(missing_ok=True)
    with contextlib.suppress(OSError):
        journal.unlink()


def recover(folder, *, locked: bool = False) -> list[Path]:
    """Repair what writers that died (``SIGKILL``, a crash, a power cut) left in ``folder`` and its sub-folders.

    A set whose commit had begun (its journal, ``.ps-journal-<pid>-*.json``, names a process that no longer
    exists) is rolled back: every target it replaced gets its backup back, every target it created and every
    temporary file it wrote is removed, every file it removed comes back; then its temporaries
    (``.ps-<pid>-*.tmp``) of dead processes are removed. ``locked``: the caller holds the folder's lock
    (:func:`folder_lock`), so temporaries without a pid (an earlier phasescrew's) are leftovers too. Returns the
    files removed or put back. Never raises ``OSError``.
    """
    folder = Path(folder)
    try:
        folders = [folder] + [p for p in folder.iterdir() if p.is_dir() and not p.is_symlink()]
    except OSError:
        return []
    return [p for f in folders for p in _sweep(f, locked)]


def _sweep(f: Path, locked: bool = False) -> list[Path]:
    """:func:`recover` in the one folder ``f``."""
    done: list[Path] = []
    with contextlib.suppress(OSError):
        for p in sorted(f.iterdir()):
            m = _JOURNAL.match(p.name)
            if m and not _alive(int(m.group("pid"))):
                _roll_back(p)
                done.append(p)
    with contextlib.suppress(OSError):
        for p in sorted(f.iterdir()):
            m = _TEMP.match(p.name)
            if m and ((m.group("pid") and not _alive(int(m.group("pid")))) or (locked and not m.group("pid"))):
                with contextlib.suppress(OSError):
                    p.unlink()
                    done.append(p)
    return done


def _journal(base: Path, entries: list, removed: list) -> Path:
    """Write the record of a set about to be committed (atomically: a temporary file, then a rename)."""
    rel = lambda p: os.path.relpath(p, base) if p is not None else None  # noqa: E731
    doc = {"format": 1, "pid": os.getpid(),
           "entries": [{"target": rel(t), "temp": rel(tmp), "backup": rel(b)} for t, tmp, b in entries],
           "remove": [{"path": rel(t), "backup": rel(b)} for t, b in removed]}
    path = base / f".ps-journal-{os.getpid()}-{os.urandom(6).hex()}.json"
    tmp = _temp_beside(path)
    try:
        _fill(tmp, json.dumps(doc).encode())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def _backup(path: Path) -> str:
    backup = _temp_beside(path)
    os.unlink(backup)
    os.link(path, backup)
    return backup


def write_set(files, remove=()) -> list[Path]:
    """Write ``{path: text or bytes}`` as one set, and remove the files ``remove``: all of it or none of it.

    Every file is first written to a temporary file beside its target and
    synced; each target that exists, and each file to remove, is hard-linked
    to a backup name beside it; a journal records the plan. Then, with
    SIGINT, SIGTERM and SIGHUP held (:func:`signals_deferred`), the
    temporaries are renamed over their targets, the files to remove are
    removed and the journal is deleted: the commit. Any failure before or
    during it (a full disk, an interrupt before it) removes the temporary
    files, removes the targets this call created and puts each backup back:
    the previous set is left exactly as it was (a roll-back never deletes a
    file the previous run wrote). A process killed mid-commit (``SIGKILL``)
    leaves its journal, and the next writer into the folder rolls it back
    (:func:`recover`). An ``OSError`` names the file that failed. Backups
    are removed once the set is in place. Text is encoded by :func:`encode_text`.
    """
    items = [(Path(p), encode_text(d) if isinstance(d, str) else bytes(d)) for p, d in dict(files).items()]
    gone = [Path(p) for p in remove if Path(p) not in {t for t, _ in items} and os.path.lexists(p)]
    targets = [t for t, _ in items] + gone
    if not targets:
        return []
    base = Path(os.path.commonpath([os.path.abspath(t.parent) for t in targets]))
    for folder in {t.parent for t in targets}:
        if folder.is_dir():
            _sweep(folder)
    temps: list[tuple[Path, str]] = []
    backups: dict[Path, str] = {}
    done: list[Path] = []
    removed: list[Path] = []
    journal: Path | None = None
    current = None
    try:
        for path, data in items:
            current = path
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = _temp_beside(path)
            temps.append((path, tmp))
            _fill(tmp, data)
        for path in [p for p, _ in temps] + gone:
            current = path
            if os.path.lexists(path):
                backups[path] = _backup(path)
        current = None
        if len(targets) > 1:                            # one rename alone is atomic already
            journal = _journal(base, [(p, t, backups.get(p)) for p, t in temps], [(p, backups[p]) for p in gone])
        with signals_deferred():
            try:
                for path, tmp in temps:
                    current = path
                    os.replace(tmp, path)
                    done.append(path)
                for path in gone:
                    current = path
                    os.unlink(path)
                    removed.append(path)
                if journal is not None:
                    current = None
                    os.unlink(journal)
                    journal = None
            except BaseException:
                _undo(temps, backups, done, removed)
                raise
    except BaseException as exc:
        _undo(temps, backups, [], [])
        if journal is not None:
            with contextlib.suppress(OSError):
                os.unlink(journal)
        if isinstance(exc, OSError) and current is not None:
            raise _named(exc, current) from None
        raise
    for backup in backups.values():
        with contextlib.suppress(FileNotFoundError):
            os.unlink(backup)
    return done


def _undo(temps, backups: dict, done: list, removed: list) -> None:
    """Roll a set back: targets renamed over get their backups, created ones go, removed ones come back;
    temporaries and the remaining backups are removed (the backup of a target not renamed over is a copy)."""
    for _, tmp in temps:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
    for path in done + removed:
        if path in backups:
            with contextlib.suppress(OSError):
                os.replace(backups.pop(path), path)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(path)
    for backup in list(backups.values()):           # not renamed over yet: the target is still the previous file
        with contextlib.suppress(FileNotFoundError):
            os.unlink(backup)
    backups.clear()


class FolderBusy(OSError):
    """Another run holds the output folder's lock (:func:`folder_lock`)."""


@contextlib.contextmanager
def folder_lock(folder, what: str = "phasescrew run"):
    """An exclusive lock on an output folder for the block (``flock`` on the folder itself: no file is added to
    it); a second run on the same folder gets :class:`FolderBusy` (an ``OSError``: exit 2) at once (no wait)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:                                   # pragma: no cover - not POSIX
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FolderBusy(f"another {what} is writing into {folder} (it holds the folder's lock); wait "
                                    "for it to finish, or choose another --out") from None
        yield
    finally:
        os.close(fd)


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write one file atomically (a set of one, :func:`write_set`)."""
    path = Path(path)
    write_set({path: data})
    return path


def atomic_write_text(path, text: str) -> Path:
    return atomic_write_bytes(path, encode_text(text))


def read_capped(fh, limit: int = MAX_CAPTURED_BYTES) -> tuple[str, int]:
    """The first ``limit`` bytes of the binary file ``fh`` from its start, as text, and how many bytes follow."""
    fh.seek(0, os.SEEK_END)
    size = fh.tell()
    fh.seek(0)
    data = fh.read(limit)
    return data.decode("utf-8", errors="replace"), max(0, size - len(data))


def capped_lines(text: str, dropped: int = 0, width: int = MAX_CAPTURED_LINE) -> list[str]:
    """Non-blank lines of captured ``text``, each cut to ``width`` characters (the cut counted), and a last
    line saying how many bytes were not kept (``dropped``)."""
    lines = []
    for line in text.splitlines():
        line = line.rstrip()
        if not line.strip():
            continue
        if len(line) > width:
            line = f"{line[:width]}... ({len(line) - width} more characters)"
        lines.append(line)
    if dropped:
        lines.append(f"... ({dropped} more bytes of output not kept: phasescrew keeps the first "
                     f"{MAX_CAPTURED_BYTES // 1024} kB)")
    return lines


def atomic_savefig(fig, path, **kwargs) -> Path:
    """``fig.savefig`` through a temporary file (format from the target's suffix).

    A PNG is stored as a 256-colour palette image (:func:`palette_png`): the figures are line plots on white,
    whose colours and antialiasing shades fit a palette, at a third of the size of matplotlib's RGBA file.
    """
    import io
    path = Path(path)
    buf = io.BytesIO()
    fmt = path.suffix.lstrip(".").lower() or "png"
    fig.savefig(buf, format=fmt, **kwargs)
    data = buf.getvalue()
    return atomic_write_bytes(path, palette_png(data) if fmt == "png" else data)


def palette_png(data: bytes) -> bytes:
    """A PNG's pixels (composited on white) as a 256-colour palette PNG (Pillow's median cut, optimised)."""
    import io
    from PIL import Image
    with Image.open(io.BytesIO(data)) as im:
        rgba = im.convert("RGBA")
        flat = Image.new("RGB", rgba.size, (255, 255, 255))
        flat.paste(rgba, mask=rgba.getchannel("A"))
        out = io.BytesIO()
        flat.quantize(256).save(out, format="PNG", optimize=True)
    return out.getvalue()


def jsonable(x):
    """``x`` with numpy arrays/scalars as lists/floats and non-finite floats as ``"inf"``, ``"-inf"``, ``"nan"``."""
    if isinstance(x, Enum):
        return jsonable(x.value)
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        f = float(x)
        if math.isfinite(f):
            return f
        return "nan" if math.isnan(f) else ("inf" if f > 0 else "-inf")
    return x


def file_stem(name: str) -> str:
    """A file-safe stem for a robot name: ``/`` becomes ``__``, other unsafe characters ``_``."""
    name = name.replace("/", "__").replace("\\", "__")
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name).lstrip(".") or "robot"


def report_json(doc: dict, **kwargs) -> str:
    """A committed report's JSON text: one top-level key per line, a list's items one per line, each value compact.

    About a quarter smaller than ``indent=1`` on the paper's and the bench's reports (their ``.md`` beside them is
    the view for people), and a regenerated report still diffs item by item (an equation of a robot, a bench
    row). ``kwargs`` go to :func:`json.dumps` (``allow_nan=False``).
    """
    def one(value) -> str:
        return json.dumps(value, separators=(",", ":"), **kwargs)
    lines = []
    for key, value in doc.items():
        if isinstance(value, list) and value:
            body = "[\n" + ",\n".join("  " + one(x) for x in value) + "\n ]"
        else:
            body = one(value)
        lines.append(f" {one(key)}: {body}")
    return "{\n" + ",\n".join(lines) + "\n}\n"
