"""Running the report's sections: in order in this process, or as independent tasks in a process pool; and the folder housekeeping.

:func:`run_sections` is what :func:`acvf_design.report.build.build_report` calls. With ``jobs > 1`` each
section is a task of a spawn-based process pool (a chain of sections is one task, run in order with a
shared context; the ``last`` sections run afterwards here, with every other section's results). Workers
die with this process and leave Ctrl-C to it (:func:`acvf_design.sweep.executors.worker_init`), and the
compiled kernels in each run on ``cores // jobs`` threads. A section's figures are written by its worker
straight into the folder being built; its blocks and data come back pickled.

:func:`acvf_design.fileio.remove_stale_builds` removes what a killed build left beside the target (the swap
itself is :func:`acvf_design.fileio.replace_folder`).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from acvf_design.report.config import Context, ReportOptions
from acvf_design.report.section import Section
from acvf_design.workload import cap_jobs

#: One section: ``(key, title, builder)``.
Entry = tuple[str, str, Callable[[Context, Section], None]]


def default_jobs() -> int:
    """The CPUs this process may use (the default of ``acvf report --jobs``).

    Returns
    -------
    int
        At least 1.

    Examples
    --------
    >>> default_jobs() >= 1
    True
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def section_workers(jobs: int | None, tasks: int) -> int:
    """Worker processes for ``acvf report --jobs``: at most one per task and two per usable core (``None``: one per core).

    Parameters
    ----------
    jobs
        The processes asked for; ``None`` takes :func:`default_jobs`.
    tasks
        The independent tasks (sections and chains of sections) there are.

    Returns
    -------
    int
        The processes to start (1: build the sections here, one after another).

    Raises
    ------
    ParameterError
        For a negative or non-integer ``jobs``.

    Examples
    --------
    >>> section_workers(1000, 2)
    2
    >>> section_workers(1, 12)
    1
    """
    return cap_jobs(0 if jobs is None else jobs, tasks, option="--jobs")


def _run_one(ctx: Context, entry: Entry) -> Section:
    """Build one section in its guard (a failure of the whole section is recorded, not raised) and record its results."""
    key, title, builder = entry
    section = Section(key, title, ctx.figures)
    try:
        builder(ctx, section)
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:
        section.fail_all(exc)
    ctx.results[key] = section.finish()
    return section


def _task(options: ReportOptions, folder: Path, entries: Sequence[Entry]) -> list[tuple[Section, dict[str, Any]]]:
    """A worker's task: the sections of ``entries`` in order, sharing one context; each with its ``results.json`` entry."""
    import matplotlib

    matplotlib.use("Agg")  # the report only writes figures to files
    ctx = Context(options=options, folder=folder)
    out = []
    for entry in entries:
        section = _run_one(ctx, entry)
        out.append((section, ctx.results[section.key]))
    return out


def _tasks(sections: Sequence[Entry], chains: Sequence[Sequence[str]], last: Sequence[str]) -> list[list[Entry]]:
    by_key = {entry[0]: entry for entry in sections}
    chained = {key for chain in chains for key in chain}
    tasks = [[by_key[k] for k in chain if k in by_key] for chain in chains]
    tasks = [t for t in tasks if t]
    tasks += [[entry] for entry in sections if entry[0] not in chained and entry[0] not in last]
    return tasks


def previous_times(target: Path) -> dict[str, float]:
    """Each section's run time (s) in the report already at ``target`` (empty when there is none): the pool's cost hints.

    Parameters
    ----------
    target
        The report folder.

    Returns
    -------
    dict
        ``{section key: seconds}``.

    Examples
    --------
    >>> previous_times(Path("/nonexistent"))
    {}
    """
    import json

    try:
        results = json.loads((target / "results.json").read_text(encoding="utf-8"))
        return {key: float(results[key]["elapsed_s"]) for key in results["report"]["sections"]}
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def run_sections(
    ctx: Context,
    sections: Sequence[Entry],
    chains: Sequence[Sequence[str]],
    last: Sequence[str],
    jobs: int | None,
    bar: Any,
    hints: dict[str, float] | None = None,
) -> list[Section]:
    """Every section, its entry in ``ctx.results`` in page order.

    ``hints`` (section key → expected seconds, e.g. :func:`previous_times`) orders the pool's tasks longest
    first, so that the longest one does not start last; without them chains go first, then page order.

    Parameters
    ----------
    ctx
        The build's context (its ``results`` receive each section's entry).
    sections
        ``(key, title, builder)`` in page order.
    chains
        Keys of sections that run in order in one worker, sharing its context.
    last
        Keys of sections that run after every other one, here.
    jobs
        Worker processes asked for (see :func:`section_workers`).
    bar
        A tqdm bar (its description and count follow the sections).
    hints
        Expected seconds per section key.

    Returns
    -------
    list of Section
        The sections in page order.

    Examples
    --------
    >>> from tqdm import tqdm
    >>> from acvf_design.report.config import ReportOptions
    >>> def hello(ctx, sec):
    ...     sec.put(["greeting"], "hello")
    >>> ctx = Context(ReportOptions(Path("r")), Path("r"))
    >>> [s.key for s in run_sections(ctx, [("hello", "Hello", hello)], [], [], 1, tqdm(disable=True))], ctx.results["hello"]["greeting"]
    (['hello'], 'hello')
    """
    tasks = _tasks(sections, chains, last)
    jobs = section_workers(jobs, len(tasks))
    if hints:
        tasks.sort(key=lambda task: -sum(hints.get(entry[0], 0.0) for entry in task))
    done: dict[str, Section] = {}
    if jobs <= 1 or len(tasks) <= 1:
        for entry in sections:
            if entry[0] not in last:
                bar.set_description(entry[1])
                done[entry[0]] = _run_one(ctx, entry)
                bar.update(1)
    else:
        for section, result in _pool(ctx, tasks, jobs, bar):
            done[section.key] = section
            ctx.results[section.key] = result
    for entry in sections:
        if entry[0] in last:
            bar.set_description(entry[1])
            done[entry[0]] = _run_one(ctx, entry)
            bar.update(1)
    ordered = {entry[0]: ctx.results[entry[0]] for entry in sections if entry[0] in ctx.results}
    ctx.results.clear()
    ctx.results.update(ordered)  # page order in results.json, whatever order the sections ran or finished in
    return [done[entry[0]] for entry in sections]


def _pool(ctx: Context, tasks: list[list[Entry]], jobs: int, bar: Any) -> list[tuple[Section, dict[str, Any]]]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    from acvf_design.sweep.executors import worker_init

    workers = jobs  # already capped at the tasks and the cores by run_sections
    threads = max(1, default_jobs() // workers)
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn"), initializer=worker_init, initargs=(os.getpid(), threads)
    )
    out: list[tuple[Section, dict[str, Any]]] = []
    finished = False
    try:
        options = ctx.options
        if options.user is not None:  # the parsed path holds generated code, which does not pickle: workers parse the text again
            options = dataclasses.replace(options, user=dataclasses.replace(options.user, parsed=None))
        futures = {pool.submit(_task, options, ctx.folder, task): task for task in tasks}
        bar.set_description(f"report ({workers} jobs)")
        for future in as_completed(futures):
            try:
                sections = future.result()
            except BrokenProcessPool as exc:  # a worker died (killed, out of memory): its sections failed
                sections = []
                for key, title, _ in futures[future]:
                    section = Section(key, title, ctx.figures)
                    section.fail_all(RuntimeError(f"the worker building it died: {exc}"))
                    sections.append((section, section.finish()))
            except Exception:  # the task could not travel to a worker (or back): build it here instead
                sections = [(section, ctx.results[section.key]) for section in (_run_one(ctx, entry) for entry in futures[future])]
            for pair in sections:
                out.append(pair)
                bar.update(1)
        finished = True
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:
            processes = list(getattr(pool, "_processes", {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                if process.is_alive():
                    process.kill()
    return out


__all__ = ["default_jobs", "previous_times", "run_sections", "section_workers"]
