"""Atomic file writing (a reader sees the old file or the new one, never half of either), folder replacement, strict-JSON values.

Files are written through a temporary file in the same folder and ``os.replace``, with the mode any
other tool would give them: an existing file keeps its mode, a new one gets ``0o666`` less the umask
(temporary files are created private, ``0o600``, so the mode is set before the rename).

A whole folder (a report) is replaced by :func:`replace_folder`: on Linux one ``renameat2``
exchange, so ``DIR`` is the old folder or the new one at every instant. Where the system has no
exchange it takes two renames (``DIR`` aside to ``.DIR.old-*``, then the new folder in); a process
killed between them leaves no ``DIR`` but the aside copy, which :func:`recover_folder` -- called by
every reader and writer of such a folder before it looks -- puts back.

The cache folder (:func:`cache_dir`) holds code this package loads, so it is used only where it is
private to the user: owned by them and writable by no one else, its subfolders too; otherwise a
process works in a private temporary folder of its own (:func:`private_cache_dir`).
"""

from __future__ import annotations

import atexit
import hashlib
import math
import os
import re
import shutil
import stat
import sys
import tempfile
import threading
import time
import uuid
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from acvf_design.errors import ConfigError

_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process umask, read without changing it where the system allows (``/proc/self/status`` on Linux).

    Returns
    -------
    int
        The umask bits.

    Examples
    --------
    >>> 0 <= current_umask() <= 0o777
    True
    """
    try:
        with open("/proc/self/status", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _UMASK_LOCK:  # elsewhere the only way to read it is to set it (briefly)
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _final_mode(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        return 0o666 & ~current_umask()


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``.

    The file gets the mode of the file it replaces, or ``0o666`` less the umask when it is new.

    Parameters
    ----------
    path
        The file to write (its folder must exist).
    data
        The bytes.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        If the file cannot be written; one that names no file (a full disk during the write) is raised
        again naming ``path``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> atomic_write_bytes(folder / "a.bin", b"\\x00\\x01").read_bytes()
    b'\\x00\\x01'
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fchmod(handle.fileno(), _final_mode(target))
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename is None:  # a full disk names no file: name the target
            raise OSError(exc.errno, exc.strerror, str(target)) from exc
        raise
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`).

    Parameters
    ----------
    path
        The file to write (its folder must exist).
    text
        The text.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> atomic_write_text(folder / "a.txt", "ä\\n").read_text(encoding="utf-8")
    'ä\\n'
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_text_if_changed(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically unless the file already holds exactly that text (a cached source).

    Parameters
    ----------
    path
        The file.
    text
        The text it should hold.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> write_text_if_changed(folder / "a.py", "x = 1\\n")
    >>> (folder / "a.py").read_text()
    'x = 1\\n'
    """
    target = Path(path)
    try:
        current = target.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        current = None
    if current != text:
        atomic_write_text(target, text)


def _exchange(a: Path, b: Path) -> bool:
    """Swap ``a`` and ``b`` in one atomic step (Linux ``renameat2(RENAME_EXCHANGE)``); False where unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    return False  # ENOSYS, EINVAL (file system without exchange), ...: the caller falls back


def aside_prefix(target: Path) -> str:
    """Name prefix of the aside copy of ``target`` that a two-rename :func:`replace_folder` makes.

    Parameters
    ----------
    target
        The folder being replaced.

    Returns
    -------
    str
        ``.NAME.old-``.

    Examples
    --------
    >>> from pathlib import Path
    >>> aside_prefix(Path("out/report"))
    '.report.old-'
    """
    return f".{target.name}.old-"


def replace_folder(new: str | os.PathLike[str], target: str | os.PathLike[str]) -> Path:
    """Put the folder ``new`` at ``target`` (same parent folder), replacing what is there; the old one is deleted.

    A missing ``target`` takes one rename. An existing one is exchanged with ``new`` in one atomic step
    where the system can (Linux); elsewhere ``target`` is renamed aside to ``.NAME.old-*`` first, and a
    crash between the two renames is repaired by :func:`recover_folder`.

    Parameters
    ----------
    new
        The finished folder.
    target
        Where it goes.

    Returns
    -------
    Path
        ``target``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> (folder / "new").mkdir(); (folder / "new" / "index.html").touch()
    >>> (folder / "report").mkdir()
    >>> sorted(p.name for p in replace_folder(folder / "new", folder / "report").iterdir())
    ['index.html']
    """
    new, target = Path(new), Path(target)
    recover_folder(target)
    if not target.exists():
        os.rename(new, target)
        return target
    if _exchange(new, target):
        shutil.rmtree(new, ignore_errors=True)  # ``new`` now holds the old folder
        return target
    old = target.parent / f"{aside_prefix(target)}{uuid.uuid4().hex[:12]}"
    os.rename(target, old)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(old, target)
        raise
    shutil.rmtree(old, ignore_errors=True)
    return target


def recover_folder(target: str | os.PathLike[str]) -> Path | None:
    """Put back the aside copy of ``target`` left by a :func:`replace_folder` cut off between its two renames.

    Only when ``target`` is missing; the newest aside copy is restored, older ones are left alone.

    Parameters
    ----------
    target
        The folder.

    Returns
    -------
    Path or None
        ``target`` when an aside copy was put back, else ``None``.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> (folder / ".report.old-1234").mkdir()
    >>> recover_folder(folder / "report") == folder / "report"
    True
    """
    target = Path(target)
    if target.exists() or not target.parent.is_dir():
        return None
    asides = sorted(
        (p for p in target.parent.iterdir() if p.name.startswith(aside_prefix(target)) and p.is_dir()),
        key=lambda p: p.stat().st_mtime,
    )
    if not asides:
        return None
    try:
        os.rename(asides[-1], target)
    except FileNotFoundError:  # another process restored it first
        return None
    return target


#: Subfolders of the cache that hold code or what code is made from; each must be as private as the cache itself.
CACHE_SUBFOLDERS = ("kernels", "kernels/__pycache__", "programs", "cse", "kernel_sources")

_PRIVATE_CACHE: Path | None = None
_PRIVATE_CACHE_LOCK = threading.Lock()
_CACHE_WARNED: set[str] = set()


def unsafe_folder_reason(path: str | os.PathLike[str]) -> str | None:
    """Why the existing folder ``path`` may not hold code this process loads, or ``None`` when it may.

    A folder is unsafe when it is not owned by the current user or when its group or others may write
    to it (a sticky world-writable folder such as ``/tmp`` included). Where the system has no
    ``os.getuid`` (Windows) nothing is checked.

    Parameters
    ----------
    path
        An existing folder.

    Returns
    -------
    str or None
        The reason in a few words, or ``None``.

    Raises
    ------
    OSError
        If ``path`` cannot be examined (it does not exist, for example).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     unsafe_folder_reason(folder) is None
    True
    """
    getuid = getattr(os, "getuid", None)
    if getuid is None:  # pragma: no cover - not POSIX
        return None
    info = os.stat(path)
    if not stat.S_ISDIR(info.st_mode):
        return "it is not a folder"
    uid = getuid()
    if info.st_uid != uid:
        return f"it is owned by user id {info.st_uid}, not by this user ({uid})"
    if info.st_mode & 0o022:
        mode = info.st_mode & 0o7777
        if mode & stat.S_ISVTX:
            return f"its group or others may write to it (mode {mode:04o}, a shared folder)"
        return f"its group or others may write to it (mode {mode:04o}; chmod go-w makes it usable)"
    return None


def _one_line(path: Path) -> str:
    return os.fspath(path).replace("\n", "\\n").replace("\r", "\\r")


class _UnsafeCache(Exception):
    """A cache folder that exists and can be written but is not private to this user."""


def _prepare_cache(base: Path) -> None:
    """Create ``base`` and its :data:`CACHE_SUBFOLDERS` (private, ``0o700``, where new) and check that each is safe and writable.

    Nothing is created in a folder before it has passed the check.
    """
    base.mkdir(mode=0o700, parents=True, exist_ok=True)
    for folder in (base, *(base / sub for sub in CACHE_SUBFOLDERS)):
        folder.mkdir(mode=0o700, exist_ok=True)
        reason = unsafe_folder_reason(folder)
        if reason is not None:
            raise _UnsafeCache(f"{_one_line(folder)} is not safe to load code from: {reason}")
    fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=base)  # a unique name: processes probing at once do not collide
    os.close(fd)
    os.unlink(probe)


def private_cache_dir() -> Path:
    """This process's private cache folder (``tempfile.mkdtemp``, mode ``0o700``), made on the first call and reused.

    It is removed when the process that made it exits.

    Returns
    -------
    Path
        The folder, with the :data:`CACHE_SUBFOLDERS` in it.

    Raises
    ------
    ConfigError
        If no folder can be made in the temporary folder either.
    """
    global _PRIVATE_CACHE
    with _PRIVATE_CACHE_LOCK:
        if _PRIVATE_CACHE is not None and _PRIVATE_CACHE.is_dir():
            return _PRIVATE_CACHE
        folder = None
        try:
            folder = Path(tempfile.mkdtemp(prefix="acvf_design-cache-"))
            _prepare_cache(folder)
        except (OSError, _UnsafeCache) as exc:
            if folder is not None:
                shutil.rmtree(folder, ignore_errors=True)
            detail = " ".join(str(exc).split())
            raise ConfigError(f"no private temporary cache folder can be made ({detail}); set ACVF_CACHE_DIR to a folder of your own") from None
        owner = os.getpid()
        atexit.register(lambda: os.getpid() == owner and shutil.rmtree(folder, ignore_errors=True))
        _PRIVATE_CACHE = folder
        return folder


def _warn_cache(message: str) -> None:
    if message in _CACHE_WARNED:
        return
    _CACHE_WARNED.add(message)
    # warn_explicit with no source line: the warning prints as exactly one line
    warnings.warn_explicit(message, RuntimeWarning, filename="acvf_design.fileio", lineno=0)


#: A leftover folder beside a target without a process id in its name is removed once it is this old (s).
STALE_AGE_S = 3600.0
#: What a build beside ``target`` leaves when it is killed: ``.NAME.building-PID-*`` or the aside ``.NAME.old-*``.
_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.(?P<kind>building|old)-(?:(?P<pid>\d+)-)?[^/]*$")


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host (a process of another user counts as alive).

    Parameters
    ----------
    pid
        A process id.

    Returns
    -------
    bool
        ``True`` when the process runs (or may not be signalled: it belongs to another user), ``False``
        when no process has that id.

    Examples
    --------
    >>> pid_alive(os.getpid())
    True
    """
    if pid == os.getpid():
        return True
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError):  # PermissionError: another user's process
        return True
    return True


def remove_stale_builds(target: str | os.PathLike[str]) -> list[Path]:
    """Remove ``.NAME.building-*`` / ``.NAME.old-*`` folders beside ``target`` whose build is gone.

    A folder is stale when the process id in its name no longer runs, or (no id in the name) when it is
    older than :data:`STALE_AGE_S`. An ``.old-*`` folder that is the only copy of the target (``target`` is
    missing: a crash between the two renames of a non-atomic swap) is renamed back to ``target`` instead.

    Parameters
    ----------
    target
        The folder whose leftovers are looked for.

    Returns
    -------
    list of Path
        The folders removed.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> (folder / "report").mkdir()
    >>> remove_stale_builds(folder / "report")
    []
    """
    target = Path(target)
    removed: list[Path] = []
    try:
        entries = list(target.parent.iterdir())
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        match = _LEFTOVER.match(entry.name)
        if not match or match.group("name") != target.name or not entry.is_dir():
            continue
        pid = match.group("pid")
        try:
            stale = not pid_alive(int(pid)) if pid else now - entry.stat().st_mtime > STALE_AGE_S
        except OSError:
            continue
        if not stale:
            continue
        if match.group("kind") == "old" and not target.exists():
            try:
                os.rename(entry, target)
                continue
            except OSError:
                pass
        shutil.rmtree(entry, ignore_errors=True)
        removed.append(entry)
    return removed


def cache_dir() -> Path:
    """The folder for generated and compiled artefacts (``$ACVF_CACHE_DIR`` or ``~/.cache/acvf_design``).

    The folder and its :data:`CACHE_SUBFOLDERS` are made private (``0o700``) where this call creates
    them. A folder that cannot be written, or that another user owns or that its group or others may
    write to (see :func:`unsafe_folder_reason`), is not used: this process then works in its
    :func:`private_cache_dir`, with a one-line warning that names both folders.

    Returns
    -------
    Path
        The folder to use.

    Raises
    ------
    ConfigError
        If neither the configured folder nor a private temporary one can be used.

    Examples
    --------
    >>> import os
    >>> import tempfile
    >>> from pathlib import Path
    >>> from unittest import mock
    >>> with tempfile.TemporaryDirectory() as folder, mock.patch.dict(os.environ, {"ACVF_CACHE_DIR": folder}):
    ...     print(cache_dir() == Path(folder), sorted(p.name for p in cache_dir().iterdir()))
    True ['cse', 'kernel_sources', 'kernels', 'programs']
    """
    root = os.environ.get("ACVF_CACHE_DIR")
    base = Path(root) if root else Path.home() / ".cache" / "acvf_design"
    try:
        _prepare_cache(base)
        return base
    except OSError as exc:
        problem = f"the cache folder {_one_line(base)} cannot be written ({exc.strerror or exc})"
    except _UnsafeCache as exc:
        problem = f"the cache folder {exc}"
    try:
        private = private_cache_dir()
    except ConfigError as exc:
        raise ConfigError(f"{problem}, and {exc}") from None
    _warn_cache(f"acvf: {problem}; using a private cache for this process instead: {_one_line(private)}")
    return private


def write_checksummed(path: str | os.PathLike[str], body: str) -> None:
    """Write ``body`` atomically under a first line holding its SHA-256, for a cache entry; a read-only cache is skipped.

    Parameters
    ----------
    path
        The entry's file (missing folders are made).
    body
        The text to keep.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> write_checksummed(folder / "cse" / "entry.json", '{"a": 1}')
    >>> read_checksummed(folder / "cse" / "entry.json")
    '{"a": 1}'
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(target, hashlib.sha256(body.encode("utf-8")).hexdigest() + "\n" + body)
    except OSError:
        pass  # a cache that cannot be written only costs the recomputation


def read_checksummed(path: str | os.PathLike[str]) -> str | None:
    """The body :func:`write_checksummed` wrote at ``path``.

    Parameters
    ----------
    path
        The entry's file.

    Returns
    -------
    str or None
        The body, or ``None`` when the file is missing, unreadable or corrupted (its checksum differs).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> folder = Path(tempfile.mkdtemp())
    >>> (folder / "entry.json").write_text("0000\\n{}")
    7
    >>> read_checksummed(folder / "entry.json") is None
    True
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    checksum, _, body = text.partition("\n")
    return body if hashlib.sha256(body.encode("utf-8")).hexdigest() == checksum else None


def jsonable(value: Any) -> Any:
    """``value`` ready for strict JSON: NumPy types as Python ones, non-finite floats as ``None``.

    Dicts keep their order (keys become strings), tuples become lists, arrays nested lists and paths
    strings; anything else is returned as it is.

    Parameters
    ----------
    value
        Any value.

    Returns
    -------
    object
        The value with only JSON types inside (where it was made of the types above).

    Examples
    --------
    >>> import numpy as np
    >>> jsonable({1: (np.float64(0.5), float("nan")), "a": np.array([True, False])})
    {'1': [0.5, None], 'a': [True, False]}
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "cache_dir",
    "current_umask",
    "jsonable",
    "pid_alive",
    "read_checksummed",
    "recover_folder",
    "remove_stale_builds",
    "replace_folder",
    "write_checksummed",
    "write_text_if_changed",
]
