"""Strict, atomic JSON for every file the project writes (run.json, progress.jsonl, summary.json, report.json,
bench.json): a non-finite float (NaN, inf: "no episode ended yet", "no contact") is written as ``null``,
so any JSON parser reads the files. Every write is atomic (``atomic``) and held against SIGINT/SIGTERM; a
failed one raises ``WriteFailed``, which ``write_error_message`` turns into one line for the user."""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import math
import os
import signal
import threading
from pathlib import Path
from typing import Any, BinaryIO, Iterator

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class WriteFailed(OSError):
    """A write that did not happen (full disk, read-only or unwritable folder); ``filename`` is its destination
    and the previous file there, if any, is intact."""


def finite_or_none(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None (dicts, lists and tuples recursively)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_none(v) for v in obj]
    if hasattr(obj, "item") and getattr(obj, "ndim", None) == 0:  # numpy / torch scalars
        return finite_or_none(obj.item())
    return obj


def dumps(obj: Any, **kwargs) -> str:
    return json.dumps(finite_or_none(obj), allow_nan=False, **kwargs)


def write(path: Path, obj: Any, indent: int | None = 2) -> Path:
    """Atomic: a kill or a full disk leaves the previous file (or none), never a torn one."""
    return write_text(path, dumps(obj, indent=indent) + "\n")


def write_text(path: Path, text: str) -> Path:
    return write_bytes(path, text.encode())


def make_dir(path: Path) -> Path:
    """``path`` and its parents, created if missing; a failure raises ``WriteFailed``."""
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise WriteFailed(e.errno, e.strerror, str(path)) from e
    return Path(path)


def write_bytes(path: Path, data: bytes) -> Path:
    with atomic(path) as f:
        f.write(data)
    return path


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM arriving in the block are held and delivered, to the handlers in place before, when
    it ends: a write and its rename are never cut apart by them. No effect outside the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    before = {s: signal.signal(s, lambda signum, _frame: held.append(signum)) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, handler in before.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        for s in dict.fromkeys(held):
            signal.raise_signal(s)


@contextlib.contextmanager
def atomic(path: Path) -> Iterator[BinaryIO]:
    """A binary file whose content replaces ``path`` when the block ends: written to a temporary file in the same
    folder, flushed to disk, then renamed over ``path``, with SIGINT/SIGTERM held meanwhile. A kill, a full disk or
    an error leaves the previous file (or none), never a torn one, and no temporary file; an ``OSError`` is raised
    as ``WriteFailed`` naming ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.partial")
    with signals_deferred():
        try:
            with open(tmp, "wb") as f:
                yield f
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except WriteFailed:
            raise
        except OSError as e:
            raise WriteFailed(e.errno, e.strerror, str(path)) from e
        except RuntimeError as e:   # torch.save reports a failed write (a full disk) as a RuntimeError
            if "write" not in str(e).lower():
                raise
            free = _free_bytes(path.parent)
            code = errno.ENOSPC if free is not None and free < (1 << 20) else errno.EIO
            raise WriteFailed(code, f"the write failed ({str(e).splitlines()[0][:160]})", str(path)) from e
        finally:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_hashed(path: Path) -> Iterator[BinaryIO]:
    """``atomic``, then the file's sha256 recorded beside it (``write_hash``), SIGINT/SIGTERM held until both are
    written: a kill leaves at worst a file without its hash, which readers skip (``hash_problem``)."""
    with signals_deferred():
        with atomic(path) as f:
            yield f
        write_hash(path)


def write_hashed(path: Path, data: bytes) -> Path:
    """``data`` to ``path`` with its sha256 beside it (``atomic_hashed``)."""
    with atomic_hashed(path) as f:
        f.write(data)
    return Path(path)


NO_SPACE = (errno.ENOSPC, errno.EDQUOT)
NOT_WRITABLE = (errno.EACCES, errno.EPERM, errno.EROFS)


def write_error_message(e: OSError, elsewhere: str) -> str:
    """One line for a failed read or write: what failed, that earlier files are intact, and what to do
    (``elsewhere``: how this command writes to another folder)."""
    what = "cannot write" if isinstance(e, WriteFailed) else "cannot access"
    where = e.filename if e.filename is not None else "a file"
    if e.errno in NO_SPACE:
        advice = "free disk space, then run it again"
    elif e.errno in NOT_WRITABLE:
        advice = (f"make the folder writable or write elsewhere ({elsewhere}), then run it again"
                  if isinstance(e, WriteFailed) else "check its permissions, then run it again")
    else:
        advice = "check the path and the disk, then run it again"
    free = _free_bytes(Path(where).parent) if e.filename is not None else None
    space = "" if free is None else f" ({free / 2**20:,.0f} MiB free there)"
    return f"{what} {where}: {e.strerror or e}{space}. Files written before are intact; {advice}"


def _free_bytes(folder: Path) -> int | None:
    import shutil

    for f in (Path(folder), *Path(folder).parents):
        try:
            return shutil.disk_usage(f).free
        except OSError:
            continue
    return None


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


HASH_SUFFIX = ".sha256"


def write_hash(path: Path) -> Path:
    """Record ``path``'s sha256 beside it (``<path>.sha256``, atomic)."""
    path = Path(path)
    return write_text(path.with_name(path.name + HASH_SUFFIX), sha256_of(path) + "\n")


def hash_problem(path: Path, required: bool = True) -> str | None:
    """Why ``path`` does not match its recorded sha256 (a mismatch, or none recorded where ``required``), or None
    when it does."""
    path = Path(path)
    if not path.with_name(path.name + HASH_SUFFIX).is_file():
        return "no recorded sha256 (a write that did not finish, or a file from elsewhere)" if required else None
    return digest_problem(path, sha256_of(path))


def digest_problem(path: Path, digest: str) -> str | None:
    """Why ``digest`` (of ``path``'s bytes, already read) is not its recorded sha256; None when it is, or when none
    is recorded."""
    record = Path(path).with_name(Path(path).name + HASH_SUFFIX)
    if record.is_file() and record.read_text().strip() != digest:
        return "its sha256 does not match the recorded one (torn or altered)"
    return None


def append_line(path: Path, obj: Any) -> None:
    """Append one JSON line (held against SIGINT/SIGTERM, so a line is whole unless the process is killed)."""
    try:
        with signals_deferred(), open(path, "a") as f:
            f.write(dumps(obj) + "\n")
    except OSError as e:
        raise WriteFailed(e.errno, e.strerror, str(path)) from e


def read_lines(path: Path) -> list[Any]:
    """The objects of a JSON-lines file (``append_line``'s). A last line cut short by a kill (no newline after it)
    is left out; any other line that is not JSON raises ``ValueError`` naming the file and the line."""
    text = Path(path).read_text()
    lines = text.split("\n")
    torn = lines.pop() if lines else ""   # after the last newline: "" for a whole file, a torn line otherwise
    out = []
    for i, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}:{i}: not a JSON line ({e.msg})") from None
    if torn.strip():
        try:
            out.append(json.loads(torn))
        except json.JSONDecodeError:
            pass   # the writer was killed mid-line
    return out
