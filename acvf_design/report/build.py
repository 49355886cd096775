"""Build a report folder: run the sections, write ``results.json``, the page, the summary, and move it into place.

**Failure design.** The report is built in a temporary folder beside the target (``.NAME.building-*``)
and moved into place only at the end, so a reader of ``DIR`` never sees half a report: ``DIR`` holds
the previous report until the new one is complete. Inside a build, each section (and each part of a
section) runs in its own guard: a part that fails is rendered honestly in the page ("X failed: <one
line>", or "X: not available: <reason>" for a check that does not apply to the input) and recorded in
``results.json`` (``failed_parts``); the other sections still run. Only a failure of the build itself
(rendering, writing) aborts it, and then the temporary folder is removed and ``DIR`` is untouched.

An existing ``DIR`` is replaced only when it is an earlier report (its ``results.json`` says so) or
empty; anything else is refused before any work starts, so ``--out`` never deletes a user's folder.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acvf_design.errors import ParameterError
from acvf_design.fileio import atomic_write_text
from acvf_design.report import baselines, code, curves, optimality, provenance, reproduction, stability
from acvf_design.report.config import ReportOptions
from acvf_design.report.context import Context
from acvf_design.report.section import FAILED, Section, jsonable
from acvf_design.version import __version__

#: Marker key of ``results.json`` that identifies a report folder.
MARKER = "acvf_report"

#: The sections in page order: (key, title, builder). Provenance comes last (it records the others' run times).
SECTIONS: tuple[tuple[str, str, Callable[[Context, Section], None]], ...] = (
    ("reproduction", "Reproduction", reproduction.build),
    ("baselines", "Baselines", baselines.build),
    ("optimality", "Optimality gap", optimality.build),
    ("stability", "Stability", stability.build),
    ("general_curves", "General curves", curves.build),
    ("generated_code", "Generated code", code.build),
    ("provenance", "Provenance", provenance.build),
)


@dataclass
class ReportOutcome:
    """What a build wrote: the folder, the page, the results, which parts failed, and how long it took."""

    out: Path
    index: Path
    results: dict[str, Any]
    failed_parts: list[dict[str, str]]
    elapsed_s: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (``acvf report --json``)."""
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
    """The absolute target folder, or a :class:`ParameterError` when it cannot (or must not) be replaced."""
    target = Path(os.path.abspath(out))
    if target.exists() and not target.is_dir():
        raise ParameterError(f"--out {out} exists and is not a folder")
    if target.is_dir() and any(target.iterdir()) and not is_report(target):
        raise ParameterError(f"--out {out} is a folder that does not hold an acvf report; choose a new or empty folder")
    parent = target.parent
    if not parent.is_dir():
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ParameterError(f"cannot create the parent folder of --out {out}: {exc.strerror or exc}") from None
    if not os.access(parent, os.W_OK):
        raise ParameterError(f"cannot write beside --out {out}: {parent} is not writable")
    return target


def is_report(folder: Path) -> bool:
    """True when ``folder/results.json`` was written by :func:`build_report`."""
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
    """
    import matplotlib
    from tqdm import tqdm

    matplotlib.use("Agg")  # the report only writes figures to files

    from acvf_design.report.render import render_html, render_summary

    started = time.perf_counter()
    target = check_out(options.out)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.building-", dir=target.parent))
    try:
        bar = tqdm(total=len(SECTIONS), desc="report", unit="section", file=sys.stderr, disable=not (progress and sys.stderr.isatty()))
        ctx = Context(options=options, folder=tmp, step=lambda label: bar.set_postfix_str(label, refresh=True))
        sections: list[Section] = []
        try:
            for key, title, builder in SECTIONS:
                bar.set_description(title)
                section = Section(key, title, ctx.figures)
                try:
                    builder(ctx, section)
                except (KeyboardInterrupt, SystemExit):
                    raise
                except Exception as exc:
                    section.fail_all(exc)
                ctx.results[key] = section.finish()
                sections.append(section)
                bar.update(1)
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
    """Replace ``target`` by ``tmp``: two renames in the same folder (the old report is removed after).

    The files are made readable by everyone (temporary files are created private), like any other output folder.
    """
    for folder, _dirs, files in os.walk(tmp):
        os.chmod(folder, 0o755)
        for name in files:
            os.chmod(os.path.join(folder, name), 0o644)
    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
        os.rmdir(old)
        os.rename(target, old)
    try:
        os.rename(tmp, target)
    except BaseException:
        if old is not None:
            os.rename(old, target)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


__all__ = ["MARKER", "SECTIONS", "ReportOutcome", "build_report", "check_out", "is_report"]
