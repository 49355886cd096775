"""Build a report folder: run the sections, write ``results.json``, render the page and the summary (jinja2), and move it into place.

**Failure design.** The report is built in a temporary folder beside the target (``.NAME.building-*``)
and moved into place only at the end, so a reader of ``DIR`` never sees half a report: ``DIR`` holds
the previous report until the new one is complete. Inside a build, each section (and each part of a
section) runs in its own guard: a part that fails is rendered honestly in the page ("X failed: <one
line>", or "X: not available: <reason>" for a check that does not apply to the input) and recorded in
``results.json`` (``failed_parts``); the other sections still run. Only a failure of the build itself
(rendering, writing) aborts it, and then the temporary folder is removed and ``DIR`` is untouched.

An existing ``DIR`` is replaced only when it is an earlier report (its ``results.json`` says so) or
empty; anything else is refused before any work starts, so ``--out`` never deletes a user's folder.
The new report replaces the old one in one atomic exchange of the two folders
(:func:`~acvf_design.fileio.replace_folder`: ``renameat2`` with ``RENAME_EXCHANGE`` on Linux; elsewhere two
renames, and a crash between them leaves the old report in ``.DIR.old-*`` beside it, put back by the next build). Temporary folders left by a killed build (``.DIR.building-PID-*``, ``.DIR.old-PID-*``)
are removed by the next build once their process is gone.

**Parallel sections.** ``jobs > 1`` runs the sections in a process pool (:mod:`acvf_design.report.parallel`):
each entry of :data:`SECTIONS` is a task, except the sections of one :data:`CHAINS` entry, which run in
order in one worker and share its :class:`~acvf_design.report.config.Context` (Optimality reuses the runs
Baselines flew), and the sections of :data:`LAST` (Provenance, which records the others' run times), which
run afterwards in this process. A new section registers by adding its ``(key, title, builder)`` line to
:data:`SECTIONS`; it runs in parallel with the others unless it is put in a chain. ``results.json`` is the
same whatever ``jobs`` is, apart from the run times.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acvf_design.errors import ParameterError
from acvf_design.fileio import atomic_write_text, jsonable, replace_folder
from acvf_design.report import (
    baselines,
    code,
    general_curves_section,
    glance,
    montecarlo_section,
    optimality,
    provenance,
    reproduction,
    sixdof_section,
    stability,
    tuned_section,
    wind_envelope_section,
)
from acvf_design.report.config import Context, ReportOptions
from acvf_design.report.section import FAILED, Section
from acvf_design.report.tables import Cell, fmt, resolve
from acvf_design.version import __version__
from acvf_design.workload import check_output_folder

#: Marker key of ``results.json`` that identifies a report folder.
MARKER = "acvf_report"

#: The sections in page order: (key, title, builder). Provenance comes last (it records the others' run times).
SECTIONS: tuple[tuple[str, str, Callable[[Context, Section], None]], ...] = (
    ("glance", "At a glance", glance.build),
    ("reproduction", "Reproduction", reproduction.build),
    ("baselines", "Baselines", baselines.build),
    ("optimality", "Optimality gap", optimality.build),
    ("tuned", "Tuned comparison", tuned_section.build),
    ("stability", "Stability", stability.build),
    ("montecarlo_laws", "Monte Carlo, every law", montecarlo_section.build),
    ("wind_envelope", "The whole wind envelope", wind_envelope_section.build),
    ("general_curves", "General curves", general_curves_section.build),
    ("sixdof", "On a 6-DoF airframe", sixdof_section.build),
    ("generated_code", "Generated code", code.build),
    ("provenance", "Provenance", provenance.build),
)
#: Sections that run in order in one worker, sharing its context (the later ones reuse what the first computed).
CHAINS: tuple[tuple[str, ...], ...] = (("baselines", "optimality"),)
#: Sections that run after every other one, in this process (they read the others' results): the verdict at the
#: top of the page, and Provenance (the others' run times).
LAST: tuple[str, ...] = ("glance", "provenance")


@dataclass
class ReportOutcome:
    """What a build wrote: the folder, the page, the results, which parts failed, and how long it took.

    Attributes
    ----------
    out
        The report folder.
    index
        Its ``index.html``.
    results
        What ``results.json`` holds.
    failed_parts
        The parts that failed (section, part, kind, reason).
    elapsed_s
        Wall time of the build (s).

    Examples
    --------
    >>> outcome = ReportOutcome(Path("r"), Path("r/index.html"), {"report": {"mode": "paper", "quick": True, "sections": []}}, [], 1.0)
    >>> outcome.to_dict()["summary"]
    'r/summary.md'
    """

    out: Path
    index: Path
    results: dict[str, Any]
    failed_parts: list[dict[str, str]]
    elapsed_s: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (what ``acvf report --json`` prints).

        Returns
        -------
        dict
            The files written, the mode, each section's status, the failed parts and the time.

        Examples
        --------
        >>> outcome = ReportOutcome(Path("r"), Path("r/index.html"), {"report": {"mode": "paper", "quick": True, "sections": []}}, [], 1.0)
        >>> outcome.to_dict()["sections"]
        {}
        """
        return {
            "out": str(self.out),
            "index": str(self.index),
            "results": str(self.out / "results.json"),
            "summary": str(self.out / "summary.md"),
            "mode": self.results["report"]["mode"],
            "quick": self.results["report"]["quick"],
            "sections": {key: self.results[key]["status"] for key in self.results["report"]["sections"]},
            "failed_parts": self.failed_parts,
            "elapsed_s": self.elapsed_s,
        }


def check_out(out: Path) -> Path:
    """The absolute target folder, after checking that it may be replaced and that its parent can hold the build beside it.

    Parameters
    ----------
    out
        The ``--out`` folder.

    Returns
    -------
    Path
        The absolute folder.

    Raises
    ------
    ParameterError
        When ``out`` is a file, a folder that holds something other than a report, or cannot be created.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     check_out(Path(folder) / "report").name
    'report'
    """
    target = Path(os.path.abspath(out))
    if target.exists() and not target.is_dir():
        raise ParameterError(f"--out {out} exists and is not a folder")
    if target.is_dir() and any(target.iterdir()) and not is_report(target):
        raise ParameterError(f"--out {out} is a folder that does not hold an acvf report; choose a new or empty folder")
    check_output_folder(target, "--out")  # the folder it is built in, beside the target, can be made
    parent = target.parent
    if not parent.is_dir():
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ParameterError(f"cannot create the parent folder of --out {out}: {exc.strerror or exc}") from None
    return target


def is_report(folder: Path) -> bool:
    """True when ``folder/results.json`` was written by :func:`build_report`.

    Parameters
    ----------
    folder
        The folder.

    Returns
    -------
    bool
        Whether it holds a report.

    Examples
    --------
    >>> is_report(Path("/nonexistent"))
    False
    """
    try:
        return MARKER in json.loads((folder / "results.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False


def build_report(options: ReportOptions, progress: bool = True) -> ReportOutcome:
    """Run every section and write the report into ``options.out`` (see the module docstring).

    Parameters
    ----------
    options
        The request (validated: see :mod:`acvf_design.commands.report`).
    progress
        A tqdm bar over the sections on stderr (only when stderr is a terminal).

    Returns
    -------
    ReportOutcome
        What was written and which parts failed.

    Examples
    --------
    A quick report into ``report/`` (it flies every study at reduced size, so it takes a while; the test
    suite builds one)::

        from pathlib import Path
        import acvf_design as acvf

        outcome = acvf.build_report(acvf.ReportOptions(Path("report"), quick=True))
        print(outcome)
    """
    import matplotlib
    from tqdm import tqdm

    matplotlib.use("Agg")  # the report only writes figures to files

    from acvf_design.fileio import remove_stale_builds
    from acvf_design.report.parallel import previous_times, run_sections

    started = time.perf_counter()
    target = check_out(options.out)
    remove_stale_builds(target)
    hints = previous_times(target)  # the last build's section times order the parallel tasks, longest first
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.building-{os.getpid()}-", dir=target.parent))
    try:
        bar = tqdm(total=len(SECTIONS), desc="report", unit="section", file=sys.stderr, disable=not (progress and sys.stderr.isatty()))
        ctx = Context(options=options, folder=tmp, step=lambda label: bar.set_postfix_str(label, refresh=True))
        try:
            sections = run_sections(ctx, SECTIONS, CHAINS, LAST, options.jobs, bar, hints)
        finally:
            bar.close()
        failed = [{"section": s.key, **f} for s in sections for f in s.failures if f["kind"] == "failed" or s.status == FAILED]
        results: dict[str, Any] = {
            MARKER: __version__,
            "report": {
                "mode": options.mode,
                "quick": options.quick,
                "user_path": options.user.path if options.user else None,
                "user_direction": options.user.direction if options.user else None,
                "sections": [s.key for s in sections],
                "failed_parts": failed,
                "files": ["index.html", "results.json", "summary.md", *[f for s in sections for f in s.files]],
                "elapsed_s": time.perf_counter() - started,
            },
            **ctx.results,
        }
        results = jsonable(results)
        html = render_html(results, sections)
        summary = render_summary(results)
        atomic_write_text(tmp / "results.json", json.dumps(results, indent=2, allow_nan=False) + "\n")
        atomic_write_text(tmp / "index.html", html)
        atomic_write_text(tmp / "summary.md", summary)
        _move_into_place(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return ReportOutcome(target, target / "index.html", results, failed, time.perf_counter() - started)


def _move_into_place(tmp: Path, target: Path) -> None:
    """Replace ``target`` by ``tmp`` (:func:`~acvf_design.fileio.replace_folder`: one atomic exchange where the system has it).

    The files are made readable by everyone (temporary files are created private), like any other output folder.
    """
    for folder, _dirs, files in os.walk(tmp):
        os.chmod(folder, 0o755)
        for name in files:
            os.chmod(os.path.join(folder, name), 0o644)
    replace_folder(tmp, target)


def _environment(autoescape: bool) -> Any:
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("acvf_design.report", "templates"),
        autoescape=autoescape,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters["fmt"] = fmt
    env.tests["cell"] = lambda value: isinstance(value, Cell)
    env.globals["at"] = lambda results, key: resolve(results, key)
    return env


def render_html(results: dict[str, Any], sections: Sequence[Section]) -> str:
    """The page: every section's blocks, with the report's header and table of contents.

    Parameters
    ----------
    results
        What ``results.json`` holds.
    sections
        The sections, in page order.

    Returns
    -------
    str
        ``index.html``.
    """
    return _environment(True).get_template("index.html.j2").render(results=results, sections=sections, report=results["report"])


def render_summary(results: dict[str, Any]) -> str:
    """The short Markdown summary: what reproduces, the Table I gap, the stability verdicts, failures, run time.

    Parameters
    ----------
    results
        What ``results.json`` holds.

    Returns
    -------
    str
        ``summary.md``.
    """
    return _environment(False).get_template("summary.md.j2").render(results=results, report=results["report"], r=results)


def time_quick_report(jobs: int | None = None) -> dict[str, Any]:
    """Wall time (s) of a quick paper report built into a temporary folder (``acvf bench``'s report figure).

    Parameters
    ----------
    jobs
        Sections built at once (None: one per usable core).

    Returns
    -------
    dict
        ``wall_s`` (the build's wall time, s), ``jobs``, ``sections_s`` (each section's time, s) and
        ``failed_parts`` (how many parts failed).

    Examples
    --------
    The build runs every study of the quick report, far too long for an example, so it is shown, not run:
    ``time_quick_report(jobs=2)`` returns ``{"what": "acvf report --quick", "wall_s": ..., "jobs": 2,
    "sections_s": {...}, "failed_parts": 0}`` (one entry of ``sections_s`` per key of :data:`SECTIONS`):

    >>> [key for key, _, _ in SECTIONS][-1]
    'provenance'
    """
    from acvf_design.report.parallel import default_jobs

    jobs = jobs or default_jobs()
    with tempfile.TemporaryDirectory(prefix="acvf-bench-report-") as folder:
        started = time.perf_counter()
        outcome = build_report(ReportOptions(out=Path(folder) / "report", quick=True, jobs=jobs), progress=False)
        wall = time.perf_counter() - started
        sections = {key: outcome.results[key]["elapsed_s"] for key in outcome.results["report"]["sections"]}
    return {"what": "acvf report --quick", "wall_s": wall, "jobs": jobs, "sections_s": sections, "failed_parts": len(outcome.failed_parts)}


__all__ = ["MARKER", "SECTIONS", "ReportOutcome", "build_report", "check_out", "is_report", "time_quick_report"]
