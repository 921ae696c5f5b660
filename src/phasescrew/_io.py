"""File output and JSON safety, shared by every layer that writes.

Atomic output: every file is written to a temporary file beside its target,
then renamed; a set of files (a robot's three reports, the index's three)
is renamed together and removed together on failure (:func:`write_set`).
An interrupted run (Ctrl-C, crash) never leaves a half-written report.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
from enum import Enum
from pathlib import Path

import numpy as np

__all__ = ["atomic_write_text", "atomic_write_bytes", "atomic_savefig", "palette_png", "write_set", "jsonable", "file_stem",
           "read_capped", "capped_lines", "folder_lock", "FolderBusy", "MAX_CAPTURED_BYTES", "MAX_CAPTURED_LINE"]

#: Captured output (what an implementation, urdfdom or a peer prints) kept per capture: the first this many bytes;
#: the rest is counted, not kept (:func:`read_capped`), so a 20 MB line never reaches a report.
MAX_CAPTURED_BYTES = 64 * 1024
#: Characters kept of one captured line (the rest counted in the line).
MAX_CAPTURED_LINE = 500

_UMASK = os.umask(0o022)      # read the process umask once (mkstemp files are 0600; reports are for reading)
os.umask(_UMASK)


def _temp_beside(path: Path) -> str:
    """A new temporary file in ``path``'s folder, with a short name (any legal target name stays legal)."""
    fd, tmp = tempfile.mkstemp(prefix=".ps-", suffix=".tmp", dir=path.parent)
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


def write_set(files) -> list[Path]:
    """Write ``{path: text or bytes}`` as one set: all of them or none, the previous files kept on failure.

    Every file is first written to a temporary file beside its target and
    synced; then each target that exists is hard-linked to a backup name
    beside it, and the temporaries are renamed over their targets, one after
    the other. Any failure (a full disk, an interrupt) removes the temporary
    files, removes the targets this call created and puts each backup back
    over its target: the previous set is left exactly as it was (a roll-back
    never deletes a file the previous run wrote). An ``OSError`` names the
    file that failed. Backups are removed once the set is in place.
    """
    items = [(Path(p), d.encode("utf-8") if isinstance(d, str) else bytes(d)) for p, d in dict(files).items()]
    temps: list[tuple[Path, str]] = []
    backups: dict[Path, str] = {}
    done: list[Path] = []
    current = None
    try:
        for path, data in items:
            current = path
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = _temp_beside(path)
            temps.append((path, tmp))
            _fill(tmp, data)
        for path, _ in temps:
            current = path
            if path.exists():
                backup = _temp_beside(path)
                os.unlink(backup)
                os.link(path, backup)
                backups[path] = backup
        for path, tmp in temps:
            current = path
            os.replace(tmp, path)
            done.append(path)
    except BaseException as exc:
        for _, tmp in temps:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        for path in done:
            if path in backups:
                with contextlib.suppress(OSError):
                    os.replace(backups.pop(path), path)
            else:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(path)
        for backup in backups.values():        # not renamed over yet: the target is still the previous file
            with contextlib.suppress(FileNotFoundError):
                os.unlink(backup)
        if isinstance(exc, OSError) and current is not None:
            raise _named(exc, current) from None
        raise
    for backup in backups.values():
        with contextlib.suppress(FileNotFoundError):
            os.unlink(backup)
    return done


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
    return atomic_write_bytes(path, text.encode("utf-8"))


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
