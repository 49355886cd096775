"""Running a sweep: plan, compute the cases the store lacks on an executor, store each as it finishes.

:func:`run_sweep` is the coordinator: the only process that writes to the store (see
:mod:`acvf_design.sweep.store`), so a killed run loses at most the cases in flight and a rerun
computes exactly the missing cases. The cases are flown in batches (:mod:`acvf_design.sweep.batches`)
and each finished case is stored in its own transaction. Ctrl-C stops the workers and raises
:class:`SweepInterrupted`, which says how many cases are stored.
"""

from __future__ import annotations

import os
import sys
import time
import uuid
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from acvf_design.errors import ParameterError
from acvf_design.sweep.batches import make_batches
from acvf_design.sweep.compute import kernel_only
from acvf_design.sweep.executors import dask_results, local_results
from acvf_design.sweep.plan import Case, plan
from acvf_design.sweep.schema import SweepConfig
from acvf_design.sweep.store import SweepStore

#: Local worker processes of a sweep whose computes do not all run on the kernels (``workers=None``).
DEFAULT_WORKERS = 2


class SweepInterrupted(Exception):
    """A run stopped by Ctrl-C: ``stored`` of ``total`` cases are in the store (a rerun computes the rest)."""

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
        Cases that crashed in this run (not stored; a rerun retries them), described in ``failures``.
    cases_errors
        Stored cases that ended in a user error (deterministic, not retried).
    seconds
        Wall time of the computing part of the run (s).
    store, scheduler, config_hash, run_id
        The store's path, where the cases ran, the configuration's digest, this run's id.
    export
        The export file, when the caller wrote one.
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

    def __repr__(self) -> str:
        return (
            f"SweepSummary({self.cases_done}/{self.cases_total} cases in {self.store}, {self.cases_computed} computed in "
            f"{self.seconds:.1f} s, {self.cases_failed} crashed, {self.cases_errors} user errors; {self.scheduler})"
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


def run_sweep(
    cfg: SweepConfig,
    store: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = False,
    on_case: Callable[[Case, Mapping[str, Any]], None] | None = None,
    connect_timeout: float = 30.0,
) -> SweepSummary:
    """Compute every case of ``cfg`` that is not yet in ``store``, writing each as it finishes.

    Parameters
    ----------
    cfg
        The configuration (:func:`~acvf_design.sweep.config.load_config`).
    store
        Path of the SQLite store (created if missing).
    scheduler
        ``"tcp://host:port"`` of a Dask scheduler; ``None`` runs locally.
    workers
        Local worker processes (0: in this process). ``None`` (the default): in this process when every
        compute of the plan runs on the compiled kernels (:func:`~acvf_design.sweep.compute.kernel_only`:
        they thread over every core themselves, and starting processes would cost more than the run),
        else :data:`DEFAULT_WORKERS` processes.
    progress
        Show a tqdm bar with ETA on stderr (when it is a terminal).
    on_case
        Called after each case is stored (for tests and callers that stream results).
    connect_timeout
        Seconds to wait for the Dask scheduler.
    """
    if scheduler is None and workers is not None and (int(workers) != workers or workers < 0):
        raise ParameterError(f"workers must be 0 or more, got {workers!r}")
    cases = plan(cfg)
    if workers is None:
        workers = 0 if all(kernel_only(c.spec) for c in cases) else DEFAULT_WORKERS
    run_id = uuid.uuid4().hex[:12]
    mode = scheduler or (f"local processes x{workers}" if workers else "in-process")
    with SweepStore(store) as db:
        done = db.done_keys(c.key for c in cases)
        missing = [c for c in cases if c.key not in done]
        db.start_run(run_id, cfg, mode, len(cases))
        computed, failures = 0, []
        started = time.perf_counter()
        bar = _progress(len(missing), progress)
        stream = None
        try:
            if missing:
                batches = make_batches(missing, 1 if scheduler else int(workers))
                stream = dask_results(batches, scheduler, connect_timeout) if scheduler else local_results(batches, int(workers))
                for case, outcome in stream:
                    if outcome["status"] == "crash":
                        failures.append(f"{case.key}: {outcome['error']}")
                    elif db.write(case, outcome, run_id):
                        computed += 1
                        if on_case is not None:
                            on_case(case, outcome)
                    bar.update(1)
        except KeyboardInterrupt:
            if stream is not None:
                stream.close()  # stops the workers
            bar.close()
            stored = len(db.done_keys(c.key for c in cases))
            raise SweepInterrupted(stored, len(cases), computed) from None
        finally:
            bar.close()
        seconds = time.perf_counter() - started
        db.finish_run(run_id, computed)
        rows = db.rows(c.key for c in cases)
    return SweepSummary(
        cases_total=len(cases),
        cases_done=len(rows),
        cases_computed=computed,
        cases_failed=len(failures),
        cases_errors=sum(1 for r in rows if r["status"] == "error"),
        seconds=seconds,
        store=str(store),
        scheduler=mode,
        config_hash=cfg.digest(),
        run_id=run_id,
        failures=failures,
    )


__all__ = ["DEFAULT_WORKERS", "SweepInterrupted", "SweepSummary", "run_sweep"]
