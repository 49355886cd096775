"""Worker processes for the multi-start: each builds the NLP once from a picklable description and keeps it.

CasADi and IPOPT objects cannot be pickled, so a worker gets a :class:`NlpDescription` (path, model,
horizon, grid, forward flag, iteration limit), builds the :class:`Transcription` on first use and keeps
the last few it built, keyed by a digest of the description: a Pareto front's many calls build it once
per worker. The pool is started on first use and kept for the life of the process (started with
``spawn``, so nothing of the parent's state is shared); a worker that dies is reported as an
unsuccessful start and replaced. Tasks are sent one at a time to an idle worker, never queued, so a
start that is no longer needed is never begun; one that is already running is stopped (``SIGUSR1``,
which CasADi notices between IPOPT iterations) and its result dropped.
"""

from __future__ import annotations

import dataclasses
import hashlib
import multiprocessing
import os
import pickle
import signal
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import TYPE_CHECKING, Any

import numpy as np

from acvf_design.analysis.ocp.transcription import SolveOutcome, Transcription
from acvf_design.sim.model import Model
from acvf_design.workload import cap_jobs

if TYPE_CHECKING:
    from acvf_design.paths import PathSpec

#: Transcriptions a worker keeps (least recently used dropped first).
CACHE_SIZE = 4
#: Most worker processes ``jobs=0`` (automatic) starts.
MAX_AUTO_JOBS = 8


@dataclass(frozen=True)
class NlpDescription:
    """Everything a worker needs to build the same :class:`Transcription` as the caller's.

    Parameters
    ----------
    spec
        The path, without what it cached on use (:func:`bare_spec`).
    model
        Airspeed, wind and limits.
    horizon
        ``T`` in s.
    intervals
        ``N``.
    forward
        Whether the forward-flight rows are built.
    max_iter
        IPOPT's iteration limit per start.

    Examples
    --------
    >>> from acvf_design.analysis.ocp.problem import OcpProblem
    >>> key, data = NlpDescription.of(OcpProblem("10*sin(0.05*x)", settle_by=4.24), max_iter=200).packed()
    >>> len(key)
    64
    """

    spec: PathSpec
    model: Model
    horizon: float
    intervals: int
    forward: bool
    max_iter: int

    @classmethod
    def of(cls, tr: Any, max_iter: int) -> NlpDescription:
        """The description of a transcription, or of a problem's (``spec``, ``model``, ``horizon``, ``intervals``, ``forward``).

        Parameters
        ----------
        tr
            A :class:`Transcription` or an :class:`~.problem.OcpProblem`.
        max_iter
            IPOPT's iteration limit per start.

        Returns
        -------
        NlpDescription
            The description.
        """
        return cls(bare_spec(tr.spec), tr.model, float(tr.horizon), int(tr.intervals), bool(tr.forward), int(max_iter))

    def build(self) -> Transcription:
        """The transcription this describes."""
        return Transcription(self.spec, self.model, self.horizon, self.intervals, self.forward, self.max_iter)

    def packed(self) -> tuple[str, bytes]:
        """``(digest, pickled description)``: the worker's cache key and what it builds from."""
        data = pickle.dumps(self, protocol=pickle.HIGHEST_PROTOCOL)
        return hashlib.sha256(data).hexdigest(), data


def bare_spec(spec: PathSpec) -> PathSpec:
    """A copy of ``spec`` with its fields only, none of what it cached on use (generated code cannot be pickled).

    Parameters
    ----------
    spec
        The parsed path.

    Returns
    -------
    PathSpec
        The copy (``spec`` itself when it is not a dataclass).

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> spec = parse_path("10*sin(0.05*x)")
    >>> bare_spec(spec).text == spec.text
    True
    """
    if not dataclasses.is_dataclass(spec):
        return spec
    bare = object.__new__(type(spec))
    bare.__dict__.update({f.name: getattr(spec, f.name) for f in dataclasses.fields(spec)})
    return bare


def resolve_jobs(jobs: int, items: int | None = None) -> int:
    """Worker processes for ``jobs``, capped at the work and the machine (:func:`acvf_design.workload.cap_jobs`).

    ``min(jobs, items, usable cores x 2)``; 0 takes the usable cores, at most :data:`MAX_AUTO_JOBS`.
    Inside a daemonic process (a worker of another pool), which may not start processes, it is 1.

    Parameters
    ----------
    jobs
        The processes asked for (0: one per core).
    items
        The tasks there are to share out (laws to fly, starts to solve); ``None`` when not known.

    Returns
    -------
    int
        The number of worker processes to use, at least 1.

    Raises
    ------
    ParameterError
        For a negative or non-integer ``jobs``.

    Examples
    --------
    >>> resolve_jobs(1000, items=2)
    2
    >>> resolve_jobs(1, items=10)
    1
    """
    from acvf_design.errors import ParameterError

    if isinstance(jobs, bool) or not isinstance(jobs, int | np.integer) or jobs < 0:
        raise ParameterError(f"jobs must be an integer >= 0 (0: one per core), got {jobs!r}")
    return cap_jobs(int(jobs), items, option="jobs", auto=MAX_AUTO_JOBS)


# --- the worker side -----------------------------------------------------------------------------------


def _cached(cache: OrderedDict[str, Transcription], key: str, data: bytes) -> Transcription:
    """The transcription described by ``data``, built on first use and kept under ``key``."""
    tr = cache.get(key)
    if tr is None:
        tr = pickle.loads(data).build()
        cache[key] = tr
        while len(cache) > CACHE_SIZE:
            cache.popitem(last=False)
    cache.move_to_end(key)
    return tr


def _solve_task(cache: OrderedDict[str, Transcription], payload: tuple[Any, ...]) -> SolveOutcome:
    key, data, w0, bounds, label = payload
    return _cached(cache, key, data).solve(w0, bounds, label)


class _Abandoned(Exception):
    """Raised inside a worker's running task when the caller no longer needs it (IPOPT stops at its next check)."""


class _Running:
    """The task a worker is running (``None`` between tasks) and the one the caller abandoned."""

    def __init__(self, abandon: Any) -> None:
        self.task: int | None = None
        self.abandon = abandon

    def interrupt(self, signum: int, frame: Any) -> None:
        """Signal handler: stop the running task if it is the abandoned one (a no-op between tasks)."""
        if _abandon_requested(self):
            raise _Abandoned


def _abandon_requested(running: _Running) -> bool:
    """Whether the caller has abandoned the task now running."""
    return running.task is not None and running.task == running.abandon.value


def _run_task(cache: OrderedDict[str, Transcription], running: _Running, task_id: int, kind: str, payload: Any) -> tuple[bool, Any]:
    try:
        try:
            running.task = task_id
            if _abandon_requested(running):  # abandoned before it began (the signal came too early to stop it)
                raise _Abandoned
            if kind == "solve":
                return True, _solve_task(cache, payload)
            fn, args = payload
            return True, fn(*args)
        finally:
            running.task = None
    except _Abandoned:
        return False, "abandoned"
    except Exception as exc:  # reported to the caller, who decides what it means
        return False, f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"


def _quiet_stderr() -> None:
    """Send this process's file descriptor 2 to the null device."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)
    except OSError:
        pass


def _worker_main(conn: Connection, abandon: Any) -> None:
    """Say it is ready, then serve tasks until the pipe closes or the parent is gone; never raises.

    A task is ``(task_id, "solve", payload)`` or ``(task_id, "call", (fn, args))``; the reply
    ``(task_id, ok, value)``, with the exception as text when ``ok`` is false. ``SIGUSR1`` stops the
    running task when its id is ``abandon.value`` (CasADi checks for signals between IPOPT iterations);
    ``SIGINT`` is the parent's to handle (it stops the workers).
    """
    parent = os.getppid()
    cache: OrderedDict[str, Transcription] = OrderedDict()
    running = _Running(abandon)
    _quiet_stderr()  # IPOPT's and CasADi's messages (a stopped solve's warning): the replies carry what matters
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "SIGUSR1"):
        signal.signal(signal.SIGUSR1, running.interrupt)
    try:
        conn.send((None, True, "ready"))
    except (EOFError, OSError):
        return
    while True:
        try:
            if not conn.poll(1.0):
                if os.getppid() != parent:  # the parent died without closing the pipe
                    return
                continue
            task_id, kind, payload = conn.recv()
        except (EOFError, OSError):
            return
        if kind == "prepare":  # build ahead of the first solve; no reply
            try:
                _cached(cache, *payload)
            except Exception:  # the solve that follows reports it
                pass
            continue
        reply = _run_task(cache, running, task_id, kind, payload)
        try:
            conn.send((task_id, *reply))
        except (EOFError, OSError):
            return


# --- the caller's side ---------------------------------------------------------------------------------


class _Worker:
    def __init__(self, context: Any) -> None:
        self.conn, child = context.Pipe(duplex=True)
        self.abandon = context.Value("q", -1, lock=False)  # the id of a task to stop, read by the worker's signal handler
        self.process = context.Process(target=_worker_main, args=(child, self.abandon), daemon=True, name="acvf-ocp-worker")
        self.process.start()
        child.close()
        self.task: int | None = None  # the task it is running
        self.ready = False  # it has started and said so

    def alive(self) -> bool:
        return self.process.is_alive()

    def close(self) -> None:
        try:
            self.conn.close()
        finally:
            if self.process.is_alive():
                self.process.terminate()
            self.process.join(timeout=5)


class WorkerPool:
    """``processes`` worker processes, each running one task at a time.

    :meth:`submit` sends a task to an idle worker, :meth:`results` waits for finished ones; a task whose
    worker died comes back as ``(task_id, False, "worker process died ...")``. :meth:`forget` drops
    the results of running tasks nobody waits for any more. The workers are ``spawn``-ed processes,
    started by :meth:`start` (or the first :meth:`submit`), not by the constructor; the process-wide pool
    is :func:`worker_pool`'s.

    Parameters
    ----------
    processes
        Worker processes to keep.

    Examples
    --------
    >>> pool = WorkerPool(2)
    >>> pool.processes, pool.idle()  # no worker is started before start() or the first submit()
    (2, 0)
    >>> pool.close()
    """

    def __init__(self, processes: int) -> None:
        self.processes = int(processes)
        self._context = multiprocessing.get_context("spawn")
        self._workers: list[_Worker] = []
        self._next_id = 0
        self._forgotten: set[int] = set()

    def start(self) -> None:
        """Start the missing workers (each imports the toolkit once: about a second, overlapping the caller's work)."""
        for w in [w for w in self._workers if w.task is None and not w.alive()]:  # died while idle
            w.close()
            self._workers.remove(w)
        while len(self._workers) < self.processes:
            self._workers.append(_Worker(self._context))

    def resize(self, processes: int) -> None:
        """Keep ``processes`` workers: start the missing ones, or stop the extra ones (idle ones first).

        Parameters
        ----------
        processes
            Workers to keep.
        """
        self.processes = int(processes)
        extra = len(self._workers) - self.processes
        for w in sorted(self._workers, key=lambda w: w.task is not None)[: max(0, extra)]:
            if w.task is not None:
                self._forgotten.add(w.task)  # a task stopped with its worker: nobody gets its result
            w.close()
            self._workers.remove(w)
        self.start()

    def wait_ready(self) -> None:
        """Block until every idle worker has started (imported the toolkit and said so)."""
        for w in self._workers:
            if w.task is None and not w.ready:
                w.ready = w.conn.recv()[0] is None  # its first message is always the start-up one

    def idle(self) -> int:
        """Workers with no task."""
        return sum(1 for w in self._workers if w.task is None)

    def submit(self, kind: str, payload: Any) -> int:
        """Send a task to an idle worker; returns its id. Call only when :meth:`idle` is positive.

        Parameters
        ----------
        kind
            ``"solve"`` or ``"call"``.
        payload
            What the worker runs (see :func:`_worker_main`).

        Returns
        -------
        int
            The task's id.
        """
        self.start()
        worker = next(w for w in self._workers if w.task is None)
        task_id = self._next_id
        self._next_id += 1
        try:
            worker.conn.send((task_id, kind, payload))
        except (EOFError, OSError):  # it died while idle: replace it and send again
            self._replace(worker)
            return self.submit(kind, payload)
        worker.task = task_id
        return task_id

    def prepare(self, description: tuple[str, bytes]) -> None:
        """Have every idle worker build the described NLP now, ahead of its first solve (no reply, stays idle).

        Parameters
        ----------
        description
            The NLP's packed description (:meth:`NlpDescription.packed`).
        """
        for w in self._workers:
            if w.task is None:
                try:
                    w.conn.send((None, "prepare", description))
                except (EOFError, OSError):  # found dead when it gets a task
                    pass

    def solve(self, description: tuple[str, bytes], w0: np.ndarray, bounds: Mapping[str, np.ndarray], label: str) -> int:
        """Submit one warm start of the described NLP.

        Parameters
        ----------
        description
            The NLP's packed description (:meth:`NlpDescription.packed`).
        w0
            The warm start's decision vector.
        bounds
            ``lbx, ubx, lbg, ubg``.
        label
            The start's name.

        Returns
        -------
        int
            The task's id.
        """
        key, data = description
        return self.submit("solve", (key, data, np.asarray(w0, dtype=float), dict(bounds), label))

    def call(self, fn: Callable[..., Any], *args: Any) -> int:
        """Submit ``fn(*args)`` (a module-level function and picklable arguments).

        Parameters
        ----------
        fn
            A module-level function.
        *args
            Its picklable arguments.

        Returns
        -------
        int
            The task's id.
        """
        return self.submit("call", (fn, args))

    def results(self) -> list[tuple[int, bool, Any]]:
        """Block until at least one task of interest finishes; ``[(task_id, ok, value), ...]``."""
        out: list[tuple[int, bool, Any]] = []
        while not out:
            busy = [w for w in self._workers if w.task is not None]
            if not busy:
                return out
            ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy]))
            for w in busy:
                if w.conn in ready:
                    try:
                        task_id, ok, value = w.conn.recv()
                    except (EOFError, OSError):
                        task_id, ok, value = w.task, False, self._death(w)
                    else:
                        if task_id is None:  # the start-up message
                            w.ready = True
                            continue
                        w.task = None
                elif w.process.sentinel in ready:
                    task_id, ok, value = w.task, False, self._death(w)
                else:
                    continue
                if task_id in self._forgotten:
                    self._forgotten.discard(task_id)
                else:
                    out.append((task_id, ok, value))
        return out

    def forget(self) -> None:
        """Stop the running tasks and drop their results (each worker answers ``"abandoned"`` within an IPOPT iteration)."""
        for w in self._workers:
            if w.task is None:
                continue
            self._forgotten.add(w.task)
            w.abandon.value = w.task
            if not w.ready and w.conn.poll(0):  # its first message is always the start-up one
                w.ready = w.conn.recv()[0] is None
            # a worker still starting has no handler yet (SIGUSR1 would kill it): its task runs to the end
            if w.ready and hasattr(signal, "SIGUSR1") and w.process.pid is not None and w.alive():
                try:
                    os.kill(w.process.pid, signal.SIGUSR1)
                except ProcessLookupError:  # it has just exited: its sentinel will say so
                    pass

    def close(self) -> None:
        """Stop every worker (a running task is terminated)."""
        for w in self._workers:
            w.close()
        self._workers = []

    def _death(self, w: _Worker) -> str:
        """Why ``w`` is gone (it is replaced); :class:`WorkerStartError` when it never started."""
        w.process.join(timeout=1)
        code = w.process.exitcode
        if not w.ready:
            self.close()
            raise WorkerStartError(
                f"an OCP worker process failed to start (exit code {code}); a script that solves with jobs > 1 "
                'must guard its entry point with `if __name__ == "__main__":` (worker processes are spawned)'
            )
        self._replace(w)
        return f"worker process died (exit code {code})"

    def _replace(self, w: _Worker) -> None:
        w.close()
        self._workers.remove(w)
        self._workers.append(_Worker(self._context))


class WorkerStartError(RuntimeError):
    """A worker process exited before it was ready (typically a script re-run by ``spawn`` without a main guard).

    Raised by :meth:`WorkerPool.results` (so by a multi-start with ``jobs > 1``), after the pool is closed.

    Examples
    --------
    >>> try:
    ...     raise WorkerStartError("an OCP worker process failed to start (exit code 1)")
    ... except RuntimeError as error:
    ...     print(type(error).__name__)
    WorkerStartError
    """


_POOL: WorkerPool | None = None


def worker_pool(processes: int, at_least: bool = False) -> WorkerPool:
    """The process-wide pool of ``processes`` workers (started on first use, resized in place after).

    Parameters
    ----------
    processes
        Worker processes wanted.
    at_least
        Keep a pool that already has more workers as it is (the caller hands out no more than
        ``processes`` tasks at once), so that a short task list does not stop workers the next one needs.

    Returns
    -------
    WorkerPool
        The pool, its missing workers started.

    Examples
    --------
    >>> pool = worker_pool(0)  # a pool with no workers (a multi-start asks for resolve_jobs(jobs) of them)
    >>> worker_pool(0) is pool, pool.idle()
    (True, 0)
    >>> close_pool()
    """
    global _POOL
    if _POOL is None:
        _POOL = WorkerPool(processes)
    elif _POOL.processes != processes and not (at_least and _POOL.processes > processes):
        _POOL.resize(processes)
    _POOL.start()
    return _POOL


def close_pool() -> None:
    """Stop the process-wide pool (it is started again on next use).

    Examples
    --------
    >>> close_pool()  # no pool running: nothing to stop
    """
    global _POOL
    if _POOL is not None:
        _POOL.close()
        _POOL = None


__all__ = [
    "MAX_AUTO_JOBS",
    "NlpDescription",
    "WorkerPool",
    "WorkerStartError",
    "bare_spec",
    "close_pool",
    "resolve_jobs",
    "worker_pool",
]
