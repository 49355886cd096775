"""Running a sweep: plan, claim and compute the cases the store lacks on an executor, store each as it finishes.

:func:`run_sweep` is the coordinator: the only process of its run that writes to the store (see
:mod:`acvf_design.sweep.store`), so a killed run loses at most the cases in flight and a rerun
computes exactly the missing cases. Ctrl-C stops the workers and raises :class:`SweepInterrupted`,
which says how many cases are stored.

**Batches.** Cases with the same path, law, model options, simulation and computes share one compiled
closed-loop kernel and one sampling kernel, so a group is flown as one batch
(:func:`acvf_design.sweep.compute.compute_batch`); a group is split where it holds more work than
:data:`BATCH_STEPS` RK4 steps, or where there are fewer batches than workers (a 6-DoF flight of ``fly``
counts as RK4 steps of the same cost, so a long flight is a batch of its own). A batch is the unit a
worker gets and the unit a ``kill -9`` can lose; each of its cases is still stored in its own transaction.

**Shared stores.** Two runs may share a store: a run first claims the cases it lacks
(:meth:`~acvf_design.sweep.store.SweepStore.claim`) and computes only those; cases another live run holds
are left to it, and the run waits (polling the store every :data:`POLL_S` seconds) until they are stored,
computing any that the other run releases unstored or whose claim goes stale. With ``wait=False`` it
leaves them and says so.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from acvf_design.errors import ParameterError
from acvf_design.sweep.compute import flight_cost, kernel_only
from acvf_design.sweep.config import Case, SweepConfig, plan
from acvf_design.sweep.executors import dask_results, local_results
from acvf_design.sweep.store import LEASE_S, LeaseKeeper, SweepStore
from acvf_design.workload import cap_jobs

#: Local worker processes of a sweep whose computes do not all run on the kernels (``workers=None``).
DEFAULT_WORKERS = 2
#: Seconds between looks at the store while waiting for cases another run has claimed.
POLL_S = 0.5


#: RK4 steps (starts × steps, over the batch's cases) above which a group is split: large enough that a
#: batch's fixed cost (its kernel's set-up) stays small, small enough that a kill loses little.
BATCH_STEPS = 4_000_000
#: Batches per worker aimed at (so a slow batch does not hold the others back).
BATCHES_PER_WORKER = 2


def group_key(spec: Mapping[str, Any]) -> str:
    """What selects a batch's kernels: path, law, model options, simulation, computes and their options (never the gains or winds)."""
    shared = {
        "path": spec["path"],
        "law": spec["law"],
        "model": spec.get("model", {}),
        "simulation": spec["simulation"],
        "compute": spec["compute"],
        "params": sorted(spec["params"]),
    }
    return json.dumps(shared, sort_keys=True)


def case_steps(spec: Mapping[str, Any]) -> int:
    """RK4 steps of a case's metrics (starts × steps), 0 when it flies nothing on the kernel."""
    if "metrics" not in spec["compute"]:
        return 0
    ic = spec["initial_conditions"]
    starts = len(ic["starts"]) if "starts" in ic else int(ic["random"])
    sim = spec["simulation"]
    return starts * max(1, math.ceil(sim["duration"] / sim["dt"]))


def case_work(spec: Mapping[str, Any]) -> int:
    """What a case costs in RK4 steps: :func:`case_steps` plus its 6-DoF flight in RK4-step equivalents (at least 1)."""
    return max(1, case_steps(spec) + flight_cost(spec))


def make_batches(cases: Sequence[Case], workers: int = 1) -> list[list[Case]]:
    """The cases grouped by :func:`group_key` and split into batches, largest first, in plan order within each.

    Parameters
    ----------
    cases
        The cases to compute.
    workers
        The workers that will share the batches: with more than one, a group is split until there are
        about :data:`BATCHES_PER_WORKER` batches per worker.

    Returns
    -------
    list of list of Case
        The batches.

    Examples
    --------
    Cases of one path and law form one group; two paths, two batches:

    >>> from acvf_design.sweep.config import parse_config, plan
    >>> cases = plan(parse_config('[parameters]\\npath = ["0.008*x**2", "10*sin(0.05*x)"]\\nk = [0.08, 0.12]\\n'))
    >>> [len(batch) for batch in make_batches(cases)]
    [2, 2]
    """
    groups: dict[str, list[Case]] = {}
    for case in cases:
        groups.setdefault(group_key(case.spec), []).append(case)
    total = sum(case_work(c.spec) for c in cases)
    wanted = max(1, workers) * BATCHES_PER_WORKER if workers > 1 else 1
    limit = max(1, min(BATCH_STEPS, math.ceil(total / wanted)))
    batches: list[list[Case]] = []
    for members in groups.values():
        batch: list[Case] = []
        work = 0
        for case in members:
            steps = case_work(case.spec)
            if batch and work + steps > limit:
                batches.append(batch)
                batch, work = [], 0
            batch.append(case)
            work += steps
        if batch:
            batches.append(batch)
    batches.sort(key=lambda b: -sum(case_work(c.spec) for c in b))  # largest first
    return batches


class SweepInterrupted(Exception):
    """A run stopped by Ctrl-C: ``stored`` of ``total`` cases are in the store (a rerun computes the rest).

    Parameters
    ----------
    stored
        Cases of the plan in the store when the run stopped.
    total
        Cases of the plan.
    computed
        Cases this run computed and stored.

    Examples
    --------
    >>> exc = SweepInterrupted(stored=40, total=216, computed=12)
    >>> print(exc)
    interrupted: 40 of 216 cases stored (12 this run), rerun to resume
    >>> exc.stored, exc.total, exc.computed
    (40, 216, 12)
    """

    def __init__(self, stored: int, total: int, computed: int) -> None:
        super().__init__(f"interrupted: {stored} of {total} cases stored ({computed} this run), rerun to resume")
        self.stored, self.total, self.computed = stored, total, computed


@dataclass
class SweepSummary:
    """What a run did: the contract keys ``cases_total``, ``cases_done``, ``cases_computed``, and more.

    Attributes
    ----------
    cases_total
        Cases of the plan.
    cases_done
        Of those, the cases in the store after the run (results and user errors).
    cases_computed
        Cases this run computed and stored.
    cases_failed
        Cases this run computed that ended without a result: crashed (not stored; a rerun retries them, described
        in ``failures``) or stored as an error (every run of the case stopped, or another user error).
    cases_crashed
        Of those, the cases that crashed.
    cases_errors
        Cases of the plan stored as an error (deterministic, not retried), by any run.
    cases_attempted
        Cases this run computed (stored, errors and crashes).
    cases_by_other_runs
        Cases that another run sharing the store claimed and stored while this run waited for them.
    cases_left
        Cases still claimed by another run when this run ended (``wait=False``), not stored.
    other_runs
        The other runs holding claims on cases of this plan, as ``"pid P on HOST"``.
    seconds
        Wall time of the computing part of the run (s).
    store, scheduler, config_hash, run_id
        The store's path, where the cases ran, the configuration's digest, this run's id.
    failures
        One line per case of this run that crashed, ``"<case key>: <exception type>: <message>"``, in the
        order they came back (:meth:`to_dict` keeps the first 20).
    export
        The export file, when the caller wrote one.

    Examples
    --------
    :func:`run_sweep` returns one; built by hand here, for a run that stored three of four cases and lost
    one to a crash:

    >>> summary = SweepSummary(
    ...     cases_total=4, cases_done=3, cases_computed=3, cases_failed=1, cases_errors=0, seconds=1.5,
    ...     store="sweep.sqlite", scheduler="in-process", config_hash="0" * 64, run_id="0123456789ab",
    ...     failures=["1965278183b62719935337ce5cdb7ce6: RuntimeError: worker died"], cases_crashed=1, cases_attempted=4,
    ... )
    >>> summary
    SweepSummary(3/4 cases in sweep.sqlite, 3 computed in 1.5 s, 1 crashed, 0 user errors; in-process)
    >>> summary.cases_per_s, summary.to_dict()["failures"]
    (2.0, ['1965278183b62719935337ce5cdb7ce6: RuntimeError: worker died'])
    """

    cases_total: int
    cases_done: int
    cases_computed: int
    cases_failed: int
    cases_errors: int
    seconds: float
    store: str
    scheduler: str
    config_hash: str
    run_id: str
    failures: list[str] = field(default_factory=list)
    export: str | None = None
    cases_crashed: int = 0
    cases_attempted: int = 0
    cases_by_other_runs: int = 0
    cases_left: int = 0
    other_runs: list[str] = field(default_factory=list)

    def __repr__(self) -> str:
        return (
            f"SweepSummary({self.cases_done}/{self.cases_total} cases in {self.store}, {self.cases_computed} computed in "
            f"{self.seconds:.1f} s, {self.cases_crashed} crashed, {self.cases_errors} user errors; {self.scheduler})"
        )

    @property
    def cases_per_s(self) -> float | None:
        """Cases computed per second of the run (None when nothing was computed)."""
        return self.cases_computed / self.seconds if self.cases_computed and self.seconds > 0 else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "cases_total": self.cases_total,
            "cases_done": self.cases_done,
            "cases_computed": self.cases_computed,
            "cases_failed": self.cases_failed,
            "cases_errors": self.cases_errors,
            "cases_crashed": self.cases_crashed,
            "cases_attempted": self.cases_attempted,
            "cases_by_other_runs": self.cases_by_other_runs,
            "cases_left": self.cases_left,
            "other_runs": self.other_runs,
            "seconds": round(self.seconds, 4),
            "cases_per_s": self.cases_per_s,
            "store": self.store,
            "scheduler": self.scheduler,
            "config_hash": self.config_hash,
            "run_id": self.run_id,
            "failures": self.failures[:20],
            "export": self.export,
        }


def _progress(total: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, unit="case", desc="sweep", file=sys.stderr, disable=not (enabled and sys.stderr.isatty()), smoothing=0.1)


def _holders(others: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """The runs holding ``others``, as ``"pid P on HOST"`` (in order of first appearance)."""
    return list(dict.fromkeys(f"pid {c['pid']} on {c['host']}" for c in others.values()))


def run_sweep(
    cfg: SweepConfig,
    store: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = False,
    on_case: Callable[[Case, Mapping[str, Any]], None] | None = None,
    connect_timeout: float = 30.0,
    wait: bool = True,
    notify: Callable[[str], None] | None = None,
    lease_s: float = LEASE_S,
) -> SweepSummary:
    """Compute every case of ``cfg`` that is not yet in ``store``, writing each as it finishes.

    Parameters
    ----------
    cfg
        The checked configuration (:func:`~acvf_design.sweep.config.load_config`,
        :func:`~acvf_design.sweep.config.parse_config` or :func:`~acvf_design.sweep.config.config_from_dict`).
    store
        Path of the SQLite store (created if missing; ``":memory:"`` for one that lasts as long as the call).
    scheduler
        ``"tcp://host:port"`` of a Dask scheduler; ``None`` runs locally.
    workers
        Local worker processes (0: in this process). ``None`` (the default): in this process when every
        compute of the plan runs on the compiled kernels (:func:`~acvf_design.sweep.compute.kernel_only`:
        they thread over every core themselves, and starting processes would cost more than the run),
        else :data:`DEFAULT_WORKERS` processes. Capped at the batches of work and twice the usable cores.
    progress
        Show a tqdm bar with ETA on stderr (when it is a terminal).
    on_case
        Called with the case and its outcome after each case is stored (for callers that stream results).
    connect_timeout
        Seconds to wait for the Dask scheduler (at most 600).
    wait
        Wait for the cases another run sharing the store has claimed until they are stored (the default), or
        leave them to it (counted in ``cases_left``).
    notify
        Called with a one-line message when the run starts waiting for another run's cases.
    lease_s
        Seconds a claim of this run holds without renewal (renewed while it runs).

    Returns
    -------
    SweepSummary
        What the run did: ``cases_total``, ``cases_done``, ``cases_computed``, failures, crashes, timing,
        and the cases other runs sharing the store computed or still hold.

    Raises
    ------
    ParameterError
        For a negative number of workers.
    ConfigError
        For a connect timeout out of range, a store that cannot be opened, or a Dask scheduler that cannot
        be reached.
    SweepInterrupted
        On Ctrl-C (the workers are stopped, and this run's claims released).

    Examples
    --------
    Two cases (two values of k) of one-second runs, computed in this process into a store in memory:

    >>> from acvf_design.sweep.config import config_from_dict
    >>> cfg = config_from_dict({"parameters": {"k": [0.12, 0.24]}, "simulation": {"duration": 1.0, "dt": 0.01}})
    >>> summary = run_sweep(cfg, ":memory:", workers=0)
    >>> summary.cases_total, summary.cases_computed, summary.cases_failed
    (2, 2, 0)
    """
    if scheduler is None and workers is not None and (int(workers) != workers or workers < 0):
        raise ParameterError(f"workers must be 0 or more, got {workers!r}")
    if scheduler is not None:  # before the store is touched: a refused timeout leaves no run row
        from acvf_design.analysis.tune.distributed import check_connect_timeout

        connect_timeout = check_connect_timeout(connect_timeout)
    cases = plan(cfg)
    if workers is None:
        workers = 0 if all(kernel_only(c.spec) for c in cases) else DEFAULT_WORKERS
    run_id = uuid.uuid4().hex[:12]
    with SweepStore(store) as db:
        done = db.done_keys(c.key for c in cases)
        missing = [c for c in cases if c.key not in done]
        if not scheduler and workers:  # no more processes than batches of work or twice the cores
            workers = cap_jobs(int(workers), len(missing), option="--workers")
        mode = scheduler or (f"local processes x{workers}" if workers else "in-process")
        db.start_run(run_id, cfg, mode, len(cases))
        computed, crashed, failed, failures = 0, 0, 0, []
        attempted: set[str] = set()
        holders: list[str] = []
        others: dict[str, dict[str, Any]] = {}
        started = time.perf_counter()
        bar = _progress(len(missing), progress)
        stream = None
        keeper = LeaseKeeper(store, run_id, lease_s=lease_s, every_s=max(0.05, lease_s / 10))
        todo = missing
        try:
            while todo:
                mine, others = db.claim((c.key for c in todo), run_id, lease_s)
                claimed = [c for c in todo if c.key in mine]
                if claimed:
                    batches = make_batches(claimed, 1 if scheduler else int(workers))
                    stream = dask_results(batches, scheduler, connect_timeout) if scheduler else local_results(batches, int(workers))
                    for case, outcome in stream:
                        attempted.add(case.key)
                        if outcome["status"] == "crash":
                            crashed += 1
                            failures.append(f"{case.key}: {outcome['error']}")
                        elif db.write(case, outcome, run_id):
                            computed += 1
                            failed += outcome["status"] == "error"
                            if on_case is not None:
                                on_case(case, outcome)
                        bar.update(1)
                    stream = None
                stored = db.done_keys(c.key for c in todo)
                bar.update(sum(1 for c in todo if c.key in stored and c.key not in attempted))
                todo = [c for c in todo if c.key not in stored and c.key not in attempted]
                if not todo:
                    break
                waiting_on = _holders({k: v for k, v in others.items() if k in {c.key for c in todo}})
                if not wait:
                    holders = waiting_on
                    break
                if waiting_on and waiting_on != holders and notify is not None:
                    notify(f"{len(todo)} cases claimed by another run ({', '.join(waiting_on)}); waiting for them")
                holders = waiting_on or holders
                time.sleep(POLL_S)
        except KeyboardInterrupt:
            if stream is not None:
                stream.close()  # stops the workers
            bar.close()
            keeper.stop()
            db.release(run_id)  # before the count: the other runs may take them now
            stored = len(db.done_keys(c.key for c in cases))
            raise SweepInterrupted(stored, len(cases), computed) from None
        finally:
            bar.close()
            keeper.stop()
            db.release(run_id)
        seconds = time.perf_counter() - started
        db.finish_run(run_id, computed, len(attempted))
        rows = db.rows(c.key for c in cases)
    missing_keys = {c.key for c in missing}
    return SweepSummary(
        cases_total=len(cases),
        cases_done=len(rows),
        cases_computed=computed,
        cases_failed=crashed + failed,
        cases_errors=sum(1 for r in rows if r["status"] == "error"),
        seconds=seconds,
        store=str(store),
        scheduler=mode,
        config_hash=cfg.digest(),
        run_id=run_id,
        failures=failures,
        cases_crashed=crashed,
        cases_attempted=len(attempted),
        cases_by_other_runs=sum(1 for r in rows if r["key"] in missing_keys and r["run_id"] != run_id),
        cases_left=len(todo) if not wait else 0,
        other_runs=holders,
    )


__all__ = ["DEFAULT_WORKERS", "SweepInterrupted", "SweepSummary", "make_batches", "run_sweep"]
