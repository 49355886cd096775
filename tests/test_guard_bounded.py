"""Bounded work: the OCP's size, worker counts, a Dask connection that ends, output targets checked first (issue 21).

- ``acvf ocp --intervals`` far above :data:`~acvf_design.analysis.ocp.problem.MAX_INTERVALS` is refused at once
  with its memory estimate; the estimate per interval is the measured one, and the default limit stays
  under about 4 GB.
- Every worker count (``acvf ocp --jobs``, ``acvf report --jobs``, ``acvf compare --workers``, a sweep's
  local workers) is at most the work items and twice the usable cores. The usable cores are set to 1
  here, so that the cap (2) is below the work items on any machine.
- ``--connect-timeout`` is at most 600 s and refused before any connection is tried; an unreachable
  scheduler, a listener that is not a Dask scheduler and one that never answers are each one line on
  stderr and exit status 2, with nothing printed at interpreter exit (so these run in a subprocess).
- ``--plot`` to a target that cannot be written is refused before anything is flown.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
from concurrent.futures import Future
from types import SimpleNamespace

import pytest
from cli_checks import one_line_error as _one_line_error
from cli_checks import run_cli as _cli

from acvf_design.commands.cli import main

UNREACHABLE = "tcp://127.0.0.1:9"  # the discard port: nothing listens on it
SMALL_OCP = ["ocp", "--laws", "proposed", "--settle-by", "4.25", "--intervals", "60", "--no-refine", "--dt", "0.005"]






def _must_not_run(*args, **kwargs):
    raise AssertionError("work started before the request was checked")


@pytest.fixture
def one_core(monkeypatch):
    """One usable core: every worker count is capped at 2 (:data:`acvf_design.workload.MAX_JOBS_PER_CORE`)."""
    import acvf_design.workload as workload

    monkeypatch.setattr(workload, "usable_cores", lambda: 1)
    return workload.MAX_JOBS_PER_CORE


class _InlineExecutor:
    """A stand-in for ``ProcessPoolExecutor`` that records ``max_workers`` and runs each task here."""

    started: list[int] = []

    def __init__(self, max_workers=None, **kwargs):
        type(self).started.append(max_workers)

    def submit(self, fn, *args, **kwargs):
        future: Future = Future()
        future.set_result(fn(*args, **kwargs))
        return future

    def map(self, fn, *iterables):
        return map(fn, *iterables)

    def shutdown(self, wait=True, cancel_futures=False):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.shutdown()


@pytest.fixture
def inline_pool(monkeypatch):
    import concurrent.futures

    _InlineExecutor.started = []
    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", _InlineExecutor)
    return _InlineExecutor.started


# ---- item 3: the OCP's size ---------------------------------------------------------------------------


def test_ocp_intervals_far_above_the_limit_is_refused_at_once_with_the_estimate(capsys, monkeypatch):
    import acvf_design.analysis.ocp as ocp_api
    from acvf_design.analysis.ocp.problem import BYTES_PER_INTERVAL, MAX_INTERVALS_ENV
    from acvf_design.workload import human_bytes

    monkeypatch.delenv(MAX_INTERVALS_ENV, raising=False)
    monkeypatch.setattr(ocp_api, "law_runs", _must_not_run)
    monkeypatch.setattr(ocp_api, "solve_ocp", _must_not_run)
    t0 = time.perf_counter()
    rc, _, err = _cli(capsys, "ocp", "--intervals", "100000000")
    elapsed = time.perf_counter() - t0
    line = _one_line_error(rc, err)
    assert "--intervals 100000000" in line and f"{MAX_INTERVALS_ENV}=N" in line
    assert human_bytes(1e8 * BYTES_PER_INTERVAL) in line
    assert elapsed < 2.0


def test_default_interval_limit_is_estimated_under_4_gb(monkeypatch):
    from acvf_design.analysis.ocp.problem import BYTES_PER_INTERVAL, MAX_INTERVALS, MAX_INTERVALS_ENV, check_intervals
    from acvf_design.errors import ParameterError

    assert MAX_INTERVALS * BYTES_PER_INTERVAL <= 4e9
    monkeypatch.delenv(MAX_INTERVALS_ENV, raising=False)
    check_intervals(MAX_INTERVALS)
    with pytest.raises(ParameterError, match=r"\[ocp\] intervals"):
        check_intervals(MAX_INTERVALS + 1, option="[ocp] intervals")
    monkeypatch.setenv(MAX_INTERVALS_ENV, str(MAX_INTERVALS + 1))
    check_intervals(MAX_INTERVALS + 1, option="[ocp] intervals")


# ---- item 4: worker counts ----------------------------------------------------------------------------


def test_ocp_resolve_jobs_is_capped_at_the_work_and_the_cores(one_core):
    from acvf_design.analysis.ocp.pool import resolve_jobs

    assert resolve_jobs(1000) == one_core
    assert resolve_jobs(1000, items=1) == 1
    assert resolve_jobs(0, items=1000) == 1  # one per usable core
    assert resolve_jobs(1, items=1000) == 1


def test_cli_ocp_jobs_1000_starts_at_most_the_capped_workers(capsys, monkeypatch, one_core):
    from acvf_design.analysis.ocp import pool

    started = []
    real = pool._Worker

    def counted(context):
        started.append(1)
        if len(started) > one_core:  # today's code asks for 1000: stop before they are spawned
            raise RuntimeError(f"worker {len(started)} started")
        return real(context)

    monkeypatch.setattr(pool, "_Worker", counted)
    pool.close_pool()
    try:
        rc, out, err = _cli(capsys, *SMALL_OCP, "--jobs", "1000", "--json")
    finally:
        pool.close_pool()
    assert rc == 0, err
    payload = json.loads(out)
    # 3 planned starts (the law's run, its held-course copy, a perturbed copy), 2 workers for one core
    assert 1 <= len(started) <= min(payload["starts_planned"], one_core)
    assert payload["jobs"] == len(started)


def test_ocp_pool_grows_and_shrinks_in_place():
    """A pool asked for more workers keeps the ones it has; ``at_least`` keeps a larger pool as it is."""
    from acvf_design.analysis.ocp import pool

    class Fake:
        def __init__(self, context):
            self.task = None

        def alive(self):
            return True

        def close(self):
            self.closed = True

    real = pool._Worker
    pool.close_pool()
    pool._Worker = Fake
    try:
        first = pool.worker_pool(2)
        kept = list(first._workers)
        assert pool.worker_pool(3) is first and len(first._workers) == 3 and first._workers[:2] == kept
        assert pool.worker_pool(1, at_least=True) is first and len(first._workers) == 3
        before = list(first._workers)
        assert pool.worker_pool(1) is first and len(first._workers) == 1
        assert sum(bool(getattr(w, "closed", False)) for w in before) == 2
    finally:
        pool._POOL = None
        pool._Worker = real


def test_report_jobs_are_capped_at_the_sections_and_the_cores(monkeypatch, one_core):
    from acvf_design.report import parallel

    assert parallel.section_workers(1000, 3) == one_core
    assert parallel.section_workers(1000, 1) == 1
    assert parallel.section_workers(None, 50) == 1  # one per usable core
    seen = []

    def fake_pool(ctx, tasks, jobs, bar):
        seen.append(jobs)
        return [(SimpleNamespace(key=key), {}) for task in tasks for key, _, _ in task]

    monkeypatch.setattr(parallel, "_pool", fake_pool)
    sections = [(f"s{i}", f"section {i}", None) for i in range(10)]
    bar = SimpleNamespace(set_description=lambda *a: None, update=lambda *a: None)
    parallel.run_sections(SimpleNamespace(results={}), sections, [], [], 1000, bar)
    assert seen == [one_core]


def test_compare_workers_are_capped_at_the_laws_and_the_cores(capsys, inline_pool, one_core):
    from acvf_design.analysis.compare import compare_workers

    assert compare_workers(1000, 3) == one_core and compare_workers(1000, 1) == 1 and compare_workers(1, 5) == 1
    rc, out, err = _cli(capsys, "compare", "--laws", "proposed,nelson,lqr", "--duration", "1", "--workers", "1000", "--json")
    assert rc == 0, err
    assert inline_pool == [one_core]
    assert [row["law"] for row in json.loads(out)["rows"]] == ["proposed", "nelson", "lqr"]


def test_sweep_local_workers_are_capped_at_the_batches_and_the_cores(monkeypatch, inline_pool, one_core):
    from acvf_design.sweep import executors

    assert executors.local_workers(1000, 5) == one_core and executors.local_workers(0, 5) == 0
    assert executors.local_workers(1000, 1) == 1
    monkeypatch.setattr(executors, "compute_batch", lambda specs: [{"status": "ok"} for _ in specs])
    batches = [[SimpleNamespace(spec=i)] for i in range(5)]
    pairs = list(executors.local_results(batches, 1000))
    assert inline_pool == [one_core] and len(pairs) == 5


# ---- item 6: the Dask connection ----------------------------------------------------------------------


@pytest.fixture
def no_client(monkeypatch):
    """``distributed.Client`` that fails the test if anything tries to connect."""
    import distributed

    monkeypatch.setattr(distributed, "Client", _must_not_run)


def test_connect_timeout_above_the_cap_is_refused_before_connecting(capsys, no_client, tmp_path):
    rc, _, err = _cli(capsys, "tune", "--scheduler", UNREACHABLE, "--connect-timeout", "1e9", "--maxiter", "1", "--popsize", "2")
    line = _one_line_error(rc, err)
    assert "--connect-timeout" in line and "600" in line
    config = tmp_path / "sweep.toml"
    assert main(["sweep", "--example"]) == 0
    config.write_text(capsys.readouterr().out, encoding="utf-8")
    rc, _, err = _cli(
        capsys, "sweep", str(config), "--store", str(tmp_path / "s.db"), "--scheduler", UNREACHABLE, "--connect-timeout", "1e9"
    )
    line = _one_line_error(rc, err)
    assert "--connect-timeout" in line and "600" in line
    assert not (tmp_path / "s.db").exists()  # refused before the store is opened: no run row left behind


def test_sweep_run_caps_its_workers_before_batching(tmp_path, capsys, monkeypatch, one_core):
    from acvf_design.sweep import parse_config, run
    from acvf_design.sweep.run import make_batches

    seen = []
    monkeypatch.setattr(run, "make_batches", lambda cases, workers: seen.append(workers) or make_batches(cases, workers))
    monkeypatch.setattr(run, "local_results", lambda batches, workers: iter(()))
    assert main(["sweep", "--example"]) == 0
    summary = run.run_sweep(parse_config(capsys.readouterr().out), tmp_path / "s.db", workers=1000, wait=False)
    assert seen == [one_core] and summary.scheduler == f"local processes x{one_core}"


def test_check_connect_timeout_range():
    from acvf_design.analysis.tune.distributed import MAX_CONNECT_TIMEOUT_S, check_connect_timeout
    from acvf_design.errors import ConfigError

    assert check_connect_timeout(MAX_CONNECT_TIMEOUT_S) == MAX_CONNECT_TIMEOUT_S
    for bad in (0.0, -1.0, float("nan"), float("inf"), MAX_CONNECT_TIMEOUT_S * 1.01):
        with pytest.raises(ConfigError, match="--connect-timeout"):
            check_connect_timeout(bad)


_CALLS = """
import json, sys
from acvf_design.commands.cli import main
for argv in json.loads(sys.argv[1]):
    print(main(argv), flush=True)
    print("acvf-test: next", file=sys.stderr, flush=True)
"""


class _Listener:
    """A TCP listener on 127.0.0.1 that is not a Dask scheduler: it sends ``reply`` to each connection (or nothing)."""

    def __init__(self, reply: bytes) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.reply = reply
        self.conns: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)
            if self.reply:
                try:
                    conn.sendall(self.reply)
                except OSError:
                    pass

    def close(self) -> None:
        self.sock.close()
        for conn in self.conns:
            conn.close()


def test_each_unusable_scheduler_is_one_line_and_nothing_at_exit(tmp_path, capsys):
    """Unreachable, another protocol, silent: rc 2 and one line each, and nothing more when the interpreter exits.

    The three runs share one subprocess (one start-up); each run's stderr ends with a marker line, so every
    line of stderr is accounted for, garbage collection's and ``atexit``'s included.
    """
    assert main(["sweep", "--example"]) == 0
    config = tmp_path / "sweep.toml"
    config.write_text(capsys.readouterr().out, encoding="utf-8")
    sweep = ["sweep", str(config), "--store", str(tmp_path / "s.db"), "--scheduler"]
    http = _Listener(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 4)
    silent = _Listener(b"")
    runs = [
        ([*sweep, UNREACHABLE, "--connect-timeout", "0.5"], "cannot reach the Dask scheduler at " + UNREACHABLE),
        ([*sweep, http.address, "--connect-timeout", "0.5"], f"{http.address} is not a Dask scheduler"),
        (
            ["tune", "--scheduler", silent.address, "--connect-timeout", "0.5", "--maxiter", "1", "--popsize", "2"],
            f"{silent.address} accepted the connection but did not answer as a Dask scheduler within 0.5 s",
        ),
    ]
    try:
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", _CALLS, json.dumps([argv for argv, _ in runs])], capture_output=True, text=True, timeout=60, cwd=tmp_path
        )
        elapsed = time.perf_counter() - t0
    finally:
        http.close()
        silent.close()
    assert done.returncode == 0 and done.stdout.split() == ["2", "2", "2"], (done.stdout, done.stderr)
    lines = done.stderr.splitlines()
    assert lines[1::2] == ["acvf-test: next"] * 3 and len(lines) == 6, done.stderr
    for line, (_, expected) in zip(lines[0::2], runs, strict=True):
        assert line.startswith("acvf: error: ") and expected in line, done.stderr
    assert elapsed < 30


# ---- output targets -----------------------------------------------------------------------------------


def test_ocp_plot_to_an_unwritable_target_is_refused_before_any_work(capsys, monkeypatch):
    import acvf_design.analysis.ocp as ocp_api

    monkeypatch.setattr(ocp_api, "law_runs", _must_not_run)
    rc, _, err = _cli(capsys, *SMALL_OCP, "--plot", "/proc/x.png")
    assert "--plot /proc/x.png" in _one_line_error(rc, err)


def test_compare_plot_to_an_unwritable_target_is_refused_before_any_work(capsys, monkeypatch):
    import acvf_design.analysis.compare as compare_api

    monkeypatch.setattr(compare_api, "compare", _must_not_run)
    rc, _, err = _cli(capsys, "compare", "--plot", "/proc/x.png")
    assert "--plot /proc/x.png" in _one_line_error(rc, err)
