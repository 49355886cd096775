"""What a request may cost, checked before any work starts: worker counts, sizes a user gives, output targets.

Every size a user can give (steps, samples, intervals, cases, a timeout) is compared with a limit before
anything is computed, and refused in one line that gives the estimate and the option that raises the
limit. Worker counts are capped at what can be used; output files and folders are probed for writing
before a long run, so that a refusal comes first and not after the work.
"""

from __future__ import annotations

import multiprocessing
import os
import tempfile
from pathlib import Path

from acvf_design.errors import ParameterError

#: Worker processes per usable core at most, whatever ``--jobs`` asks for.
MAX_JOBS_PER_CORE = 2


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform has one).

    Returns
    -------
    int
        The number of cores (at least 1): the size of the affinity set, else ``os.cpu_count()``.

    Examples
    --------
    >>> usable_cores() >= 1
    True
    """
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def cap_jobs(requested: int, items: int | None = None, *, option: str = "--jobs", auto: int | None = None) -> int:
    """Worker processes for ``requested`` (0: one per usable core), capped at the work and the machine.

    The result is ``min(requested, items, usable cores × MAX_JOBS_PER_CORE)`` and at least 1; inside a
    daemonic process (a worker of another pool, which may not start processes) it is 1.

    Parameters
    ----------
    requested
        The number asked for; 0 means one per usable core (at most ``auto`` when given).
    items
        Work items there are to share out (starts, sections, cases); ``None`` when not known yet.
    option
        The option's name, for the error message.
    auto
        The most workers that 0 picks, when smaller than the usable cores.

    Returns
    -------
    int
        The number of workers to start.

    Raises
    ------
    ParameterError
        For a negative or non-integer count.

    Examples
    --------
    >>> cap_jobs(1000, items=3)
    3
    >>> cap_jobs(1, items=10)
    1
    """
    if isinstance(requested, bool) or not isinstance(requested, int) and not hasattr(requested, "__index__"):
        raise ParameterError(f"{option} must be a whole number >= 0 (0: one per core), got {requested!r}")
    requested = int(requested)
    if requested < 0:
        raise ParameterError(f"{option} must be a whole number >= 0 (0: one per core), got {requested}")
    cores = usable_cores()
    n = (min(cores, auto) if auto else cores) if requested == 0 else requested
    n = min(n, cores * MAX_JOBS_PER_CORE)
    if items is not None:
        n = min(n, max(1, int(items)))
    if multiprocessing.current_process().daemon:
        return 1
    return max(1, n)


def check_size(value: float, limit: float, *, what: str, raise_with: str, estimate: str = "") -> None:
    """Refuse ``value`` above ``limit`` in one line: what was asked, its estimated cost, and how to raise the limit.

    Parameters
    ----------
    value
        The size asked for.
    limit
        The largest size allowed.
    what
        The request in words, e.g. ``"--intervals 100000000"``.
    raise_with
        The option or variable that raises the limit, e.g. ``"--max-intervals N"``.
    estimate
        The request's estimated memory or time, e.g. ``"~24 GB"``.

    Raises
    ------
    ParameterError
        When ``value > limit``.

    Examples
    --------
    >>> check_size(10, 100, what="--intervals 10", raise_with="--max-intervals N")
    >>> check_size(1e8, 1e5, what="--intervals 1e8", raise_with="--max-intervals N", estimate="~24 GB")
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: --intervals 1e8 (~24 GB) is above the limit of 100000; raise it with --max-intervals N
    """
    if value <= limit:
        return
    cost = f" ({estimate})" if estimate else ""
    raise ParameterError(f"{what}{cost} is above the limit of {limit:.15g}; raise it with {raise_with}")


def human_bytes(n: float) -> str:
    """``n`` bytes in words (kB, MB, GB, TB, PB, EB).

    Parameters
    ----------
    n
        A size in bytes.

    Returns
    -------
    str
        The size to three significant digits in the largest decimal unit it reaches (kB below 1 MB).

    Examples
    --------
    >>> human_bytes(2.4e10)
    '24 GB'
    >>> human_bytes(512)
    '0.512 kB'
    """
    for unit, size in (("EB", 1e18), ("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def _probe_folder(folder: Path, option: str, target: Path) -> None:
    """Create and remove a file in ``folder``: the honest test that it can be written (``os.access`` is not, as root)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".acvf-probe-", dir=folder)
    except OSError as exc:
        raise ParameterError(f"cannot write {option} {target}: {folder} is not writable ({exc.strerror or exc})") from None
    os.close(fd)
    try:
        os.unlink(name)
    except OSError:
        pass


def _nearest_existing(path: Path) -> Path:
    for parent in [path, *path.parents]:
        if parent.exists():
            return parent
    return Path("/")


def check_output_file(path: str | os.PathLike[str] | None, option: str) -> Path | None:
    """``path`` checked as a file to write, before any work: not a folder, in a folder that can be written.

    Missing parent folders are allowed when the nearest existing one can be written (they are created
    when the file is written).

    Parameters
    ----------
    path
        The target, or ``None`` (nothing to check).
    option
        The option's name, for the error message.

    Returns
    -------
    pathlib.Path or None
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    ParameterError
        When the file could not be written.

    Examples
    --------
    >>> check_output_file("/proc/x.json", "--out")
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: cannot write --out /proc/x.json: /proc is not writable (No such file or directory)
    """
    if path is None:
        return None
    target = Path(path)
    if target.is_dir() or str(path).endswith(("/", "\\")):
        raise ParameterError(f"{option} {target} is a folder; give a file name")
    if target.exists() and not os.access(target, os.W_OK):
        raise ParameterError(f"cannot write {option} {target}: the file is read-only")
    folder = _nearest_existing(target.parent)
    if not folder.is_dir():
        raise ParameterError(f"cannot write {option} {target}: {folder} is not a folder")
    _probe_folder(folder, option, target)
    return target


def check_output_folder(path: str | os.PathLike[str] | None, option: str) -> Path | None:
    """``path`` checked as a folder to write (or to build beside and swap in), before any work.

    Parameters
    ----------
    path
        The target folder, or ``None``.
    option
        The option's name, for the error message.

    Returns
    -------
    pathlib.Path or None
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    ParameterError
        When ``path`` is a file, or its folder cannot be written.

    Examples
    --------
    >>> check_output_folder("/proc/acvf-out", "--out")
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: cannot write --out /proc/acvf-out: /proc is not writable (No such file or directory)
    """
    if path is None:
        return None
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise ParameterError(f"{option} {target} exists and is not a folder")
    folder = _nearest_existing(target.absolute().parent)
    if not folder.is_dir():
        raise ParameterError(f"cannot write {option} {target}: {folder} is not a folder")
    _probe_folder(folder, option, target)
    return target


__all__ = [
    "MAX_JOBS_PER_CORE",
    "cap_jobs",
    "check_output_file",
    "check_output_folder",
    "check_size",
    "human_bytes",
    "usable_cores",
]
