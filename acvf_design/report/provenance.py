"""The Provenance section: versions, git commit, date, machine, command and the run time of each section."""

from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

from acvf_design.report.config import Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.version import __version__

#: Distributions whose versions are recorded.
PACKAGES = ("numpy", "scipy", "sympy", "casadi", "control", "matplotlib", "jinja2", "numba")


def versions() -> dict[str, str]:
    """Python's and every :data:`PACKAGES` version ("not installed" where absent).

    Returns
    -------
    dict
        ``{name: version}``, acvf_design's first.

    Examples
    --------
    >>> list(versions())[:2]
    ['acvf_design', 'python']
    """
    out = {"acvf_design": __version__, "python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _git(root: Path) -> dict[str, object] | None:
    if not (root / ".git").exists():
        return None
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        status = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if commit.returncode != 0:
        return None
    return {
        "commit": commit.stdout.strip(),
        "dirty": bool(status.stdout.strip()) if status.returncode == 0 else None,
        "checkout": str(root),
    }


def git_commit(root: Path | None = None) -> dict[str, object]:
    """The git commit of the checkout the package runs from, and whether tracked files changed.

    For an installed copy (``pip install .``) the working directory is tried too when it is a checkout of this project;
    "unknown" otherwise.

    Parameters
    ----------
    root
        The checkout to ask (None: the package's, then the working directory).

    Returns
    -------
    dict
        ``commit``, ``dirty`` and ``checkout``.

    Examples
    --------
    >>> git_commit(Path("/nonexistent"))
    {'commit': 'unknown', 'dirty': None, 'checkout': None}
    """
    candidates = [root] if root is not None else [Path(__file__).resolve().parents[2]]
    if root is None:
        cwd = Path.cwd()
        try:
            if 'name = "acvf-design"' in (cwd / "pyproject.toml").read_text(encoding="utf-8"):
                candidates.append(cwd)
        except OSError:
            pass
    for candidate in candidates:
        found = _git(candidate)
        if found is not None:
            return found
    return {"commit": "unknown", "dirty": None, "checkout": None}


def machine() -> dict[str, object]:
    """Cores, platform and processor.

    Returns
    -------
    dict
        ``cpu_count``, ``usable_cores``, ``platform``, ``machine``, ``processor``, ``python_implementation``.

    Examples
    --------
    >>> machine()["cpu_count"] >= 1
    True
    """
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count()
    return {
        "cpu_count": os.cpu_count(),
        "usable_cores": usable,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "python_implementation": platform.python_implementation(),
    }


def build(ctx: Context, sec: Section) -> None:
    """Fill ``sec`` from the environment and the finished sections' run times.

    Parameters
    ----------
    ctx
        The report build (its options, study sizes and the runs other sections flew).
    sec
        The section to fill.

    Examples
    --------
    >>> from acvf_design.report.build import SECTIONS
    >>> [key for key, _title, builder in SECTIONS if builder is build]
    ['provenance']
    """
    ctx.step("provenance")
    sec.put(["versions"], versions())
    sec.put(["git"], git_commit())
    sec.put(["date_utc"], _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat())
    sec.put(["machine"], machine())
    sec.put(["command"], " ".join(ctx.options.command) or "acvf report")
    sec.put(["mode"], ctx.options.mode)
    sec.put(["settings"], ctx.settings.to_dict())
    sec.put(["cache_dir"], os.environ.get("ACVF_CACHE_DIR") or "default (~/.cache/acvf_design)")
    times = {key: entry["elapsed_s"] for key, entry in ctx.results.items()}
    sec.put(["run_times_s"], times)
    sec.put(["sections_total_s"], sum(times.values()))
    table = Table(["item", "value"])
    table.add(["acvf_design", sec.cell(["versions", "acvf_design"], "text")])
    for name in sec.value(["versions"]):
        if name != "acvf_design":
            table.add([name, sec.cell(["versions", name], "text")])
    git = sec.value(["git"])
    table.add(["git commit", sec.cell(["git", "commit"], "text")])
    if git["dirty"] is not None:
        table.add(["uncommitted changes to tracked files", sec.cell(["git", "dirty"], "yesno")])
    table.add(["date (UTC)", sec.cell(["date_utc"], "text")])
    for key in ("cpu_count", "usable_cores", "platform", "processor"):
        table.add([f"machine: {key.replace('_', ' ')}", sec.cell(["machine", key], "text")])
    table.add(["command", sec.cell(["command"], "text")])
    table.add(["mode", sec.cell(["mode"], "text")])
    table.add(["quick", sec.cell(["settings", "quick"], "yesno")])
    table.add(["ACVF_CACHE_DIR", sec.cell(["cache_dir"], "text")])
    sec.table(table)
    times_table = Table(["section", "run time (s)"], column_css=["", "num"])
    for key in times:
        times_table.add([ctx.results[key]["title"], sec.cell(["run_times_s", key], "f1")])
    times_table.add(["all sections before this one", sec.cell(["sections_total_s"], "f1")])
    times_table.caption = "Wall-clock time of each section of this build (the whole command also includes start-up and writing the files)."
    sec.table(times_table)


__all__ = ["PACKAGES", "build", "git_commit", "machine", "versions"]
