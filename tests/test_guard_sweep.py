"""Sweeps stay inside the request: bounded plans, honest outcomes of cases whose runs stop, claims on a shared store, output targets."""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_checks import one_line_error as _one_line_error

from acvf_design.commands.cli import main
from acvf_design.errors import ConfigError
from acvf_design.sweep import SweepInterrupted, SweepStore, parse_config, plan, run_sweep

REPO = Path(__file__).resolve().parents[1]

#: Three axes of 1,000 values: a grid of 1e9 cases.
BILLION = """\
[sweep]
compute = ["metrics"]
max_cases = 2000000000

[parameters]
k = {start = 0.05, stop = 0.5, num = 1000}
eta = {start = 0.5, stop = 2.0, num = 1000}
wind_direction_deg = {start = 0.0, stop = 359.0, num = 1000}
"""

#: ``sqrt(50 - x)`` is undefined beyond x = 50; a start at x = 0 flying +x gets there within the horizon and stops.
STOPPING = """\
[sweep]
compute = ["metrics"]

[parameters]
path = "sqrt(50 - x)"
initial_conditions = ["near", "mixed"]

[initial_conditions.near]
starts = [[0.0, 5.0, 0.0]]

[initial_conditions.mixed]
starts = [[0.0, 5.0, 0.0], [-300.0, 10.0, 0.0]]

[simulation]
duration = 8.0
dt = 0.002
"""

#: Four cases of 32 starts over 10 s at 1 ms: long enough for a second run to find them claimed.
SHARED = """\
[sweep]
compute = ["metrics"]

[parameters]
k = [0.1, 0.2]
eta = [0.5, 1.0]
initial_conditions = "spread"

[initial_conditions.spread]
random = 32

[simulation]
duration = 10.0
dt = 0.001
"""

SMALL = """\
[sweep]
compute = ["metrics"]

[parameters]
k = [0.12, 0.24]

[simulation]
duration = 3.0
dt = 0.002
"""




def _claims(store: Path) -> list[tuple]:
    if not store.exists():
        return []
    try:
        db = sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=5)
        try:
            return db.execute("SELECT key, run_id, pid, host FROM claims").fetchall()
        finally:
            db.close()
    except sqlite3.OperationalError:  # not created yet, or no claims table
        return []


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


# ------------------------------------------------------------------------------------------
# 5: a plan's size is bounded before any case is planned
# ------------------------------------------------------------------------------------------


def test_a_billion_case_grid_with_a_huge_max_cases_is_refused_at_once(tmp_path, capsys):
    # in a subprocess with a timeout, so that planning the billion cases fails the test instead of hanging it
    code = f"from acvf_design.sweep import parse_config\nparse_config({BILLION!r}, 'big.toml')\n"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30, check=False)
    assert done.returncode != 0 and "ConfigError" in done.stderr
    started = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        parse_config(BILLION, "big.toml")
    assert time.perf_counter() - started < 2.0
    message = str(info.value)
    assert message.startswith("big.toml: sweep.max_cases (line 3): max_cases = 2,000,000,000 is above the 2,000,000 cases")
    assert "TB of memory" in message and "to plan" in message and "ACVF_MAX_PLANNED_CASES=N" in message
    cfg = tmp_path / "big.toml"
    cfg.write_text(BILLION)
    started = time.perf_counter()
    rc = main(["sweep", str(cfg), "--store", str(tmp_path / "s.db")])
    assert time.perf_counter() - started < 2.0
    assert "max_cases" in _one_line_error(rc, capsys.readouterr().err)
    # --max-cases is held to the same ceiling
    rc = main(["sweep", str(cfg), "--store", str(tmp_path / "s.db"), "--max-cases", "3000000"])
    assert "--max-cases: max_cases = 3,000,000 is above" in _one_line_error(rc, capsys.readouterr().err)


def test_the_planning_ceiling_bounds_the_design_and_can_be_raised(monkeypatch):
    grid = "[parameters]\nk = {start = 0.1, stop = 1.0, num = 30}\neta = {start = 0.5, stop = 2.0, num = 30}\n"
    assert len(plan(parse_config(grid))) == 900
    monkeypatch.setenv("ACVF_MAX_PLANNED_CASES", "500")
    with pytest.raises(ConfigError) as info:
        parse_config(grid, "g.toml")
    message = str(info.value)
    assert "the design has 900 cases (~" in message and "above the limit of 500 cases" in message
    assert "ACVF_MAX_PLANNED_CASES=N" in message and "\n" not in message
    with pytest.raises(ConfigError, match="max_cases = 1,000 is above the 500 cases"):
        parse_config("[sweep]\nmax_cases = 1000\n" + grid)
    monkeypatch.setenv("ACVF_MAX_PLANNED_CASES", "1000")
    assert len(plan(parse_config(grid))) == 900
    monkeypatch.setenv("ACVF_MAX_PLANNED_CASES", "many")
    with pytest.raises(ConfigError, match="ACVF_MAX_PLANNED_CASES must be a positive whole number"):
        parse_config(grid)


# ------------------------------------------------------------------------------------------
# 3-sweep: [ocp] intervals is bounded at load time
# ------------------------------------------------------------------------------------------


def test_ocp_intervals_above_the_limit_are_refused_at_load_time(tmp_path, capsys):
    text = '[sweep]\ncompute = ["metrics", "ocp"]\n\n[ocp]\nsettle_by = 5.0\nintervals = 100000000\n'
    started = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        parse_config(text, "ocp.toml")
    assert time.perf_counter() - started < 2.0
    message = str(info.value)
    assert message.startswith("ocp.toml: ocp.intervals (line 6): [ocp] intervals 100000000 (~")
    assert "of memory) is above the limit of" in message and "ACVF_MAX_INTERVALS=N" in message and "\n" not in message
    cfg = tmp_path / "ocp.toml"
    cfg.write_text(text)
    rc = main(["sweep", str(cfg), "--store", str(tmp_path / "s.db"), "--dry-run"])
    assert "ocp.intervals (line 6)" in _one_line_error(rc, capsys.readouterr().err)


def test_a_fly_duration_above_the_step_limit_is_refused_at_load_time_naming_its_key():
    text = '[sweep]\ncompute = ["fly"]\n\n[fly]\naircraft = "J3Cub"\nduration = 1e9\n'
    with pytest.raises(ConfigError) as info:
        parse_config(text, "fly.toml")
    message = str(info.value)
    assert message.startswith("fly.toml: fly.duration (line 6): a flight of 1e+09 s:") and "\n" not in message
    assert "ACVF_MAX_STEPS=N" in message and "--max-steps" not in message  # acvf sweep has no --max-steps


# ------------------------------------------------------------------------------------------
# 7: a case whose every run stops is an error, not a result without metrics
# ------------------------------------------------------------------------------------------


def test_a_case_whose_every_run_stops_is_stored_as_an_error_and_the_sweep_exits_1(tmp_path, capsys):
    cfg = tmp_path / "stop.toml"
    cfg.write_text(STOPPING)
    store = tmp_path / "s.db"
    rc = main(["sweep", str(cfg), "--store", str(store), "--json"])
    out = capsys.readouterr()
    payload = json.loads(out.out)
    assert rc == 1 and "Traceback" not in out.err
    assert (payload["cases_total"], payload["cases_done"], payload["cases_failed"], payload["cases_errors"]) == (2, 2, 1, 1)
    assert "1 ended in an error (stored)" in out.err
    with SweepStore(store) as db:
        rows = {r["label"]["initial_conditions"]: r for r in db.rows()}
    near, mixed = rows["near"], rows["mixed"]
    assert near["status"] == "error" and near["result"] is None
    assert near["error"].startswith(
        "PathDomainError: every run of the case stopped (1 of 1 starts flown): undefined or not finite at x = 50"
    )
    # some runs stopped, others flew: a result, with the stopped runs counted and the first reason
    assert mixed["status"] == "ok"
    metrics = mixed["result"]["metrics"]
    assert (metrics["starts"], metrics["failed"], metrics["runs_stopped"]) == (2, 1, 1)
    assert metrics["stop_reason"].startswith("undefined or not finite at x = 50") and metrics["mean_effort"] is not None


def test_a_horizon_above_the_step_limit_is_the_cases_error_not_empty_metrics(tmp_path):
    text = SMALL.replace("duration = 3.0\ndt = 0.002", "duration = 5000.0\ndt = 0.001")
    summary = run_sweep(parse_config(text), tmp_path / "s.db", workers=0)
    assert (summary.cases_done, summary.cases_errors) == (2, 2)
    assert (summary.cases_failed, summary.cases_crashed) == (2, 0)
    with SweepStore(tmp_path / "s.db") as db:
        errors = [r["error"] for r in db.rows()]
    assert all(e.startswith("ParameterError: 5e+06 steps of 0.001 s") and "above the limit" in e for e in errors)


# ------------------------------------------------------------------------------------------
# 12: claims, so that two runs on one store compute each case once
# ------------------------------------------------------------------------------------------


def test_two_runs_on_one_store_compute_each_case_once(tmp_path, capsys):
    cfg = tmp_path / "shared.toml"
    cfg.write_text(SHARED)
    store = tmp_path / "shared.db"
    total = len(plan(parse_config(SHARED)))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    first = subprocess.Popen(
        [sys.executable, "-m", "acvf_design.commands.cli", "sweep", str(cfg), "--store", str(store), "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 60
        while not _claims(store) and time.monotonic() < deadline and first.poll() is None:
            time.sleep(0.02)
        held = _claims(store)
        assert held and first.poll() is None, "the first run never claimed its cases"
        assert {pid for _, _, pid, _ in held} == {first.pid}
        rc = main(["sweep", str(cfg), "--store", str(store), "--json"])  # the second run, in this process
        second = capsys.readouterr()
        out, err = first.communicate(timeout=60)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 0, err
    assert rc == 0, second.err
    assert f"{total} cases claimed by another run (pid {first.pid} on {socket.gethostname()}); waiting" in second.err
    one, two = json.loads(out), json.loads(second.out)
    assert (one["cases_done"], one["cases_computed"], one["cases_attempted"]) == (total, total, total)
    assert (two["cases_done"], two["cases_computed"], two["cases_attempted"], two["cases_by_other_runs"]) == (total, 0, 0, total)
    with SweepStore(store) as db:
        rows = db.rows()
        runs = dict(db.db.execute("SELECT run_id, cases_attempted FROM runs").fetchall())
        assert db.db.execute("SELECT count(*) FROM claims").fetchone()[0] == 0  # every claim released
    assert len(rows) == total and {r["run_id"] for r in rows} == {one["run_id"]}
    assert runs == {one["run_id"]: total, two["run_id"]: 0}  # every case computed once, by the run that claimed it


def test_stale_claims_are_taken_over_and_live_ones_waited_for_or_left(tmp_path):
    cfg = parse_config(SMALL)
    keys = [c.key for c in plan(cfg)]
    host, now = socket.gethostname(), time.time()

    def hold(store: Path, pid: int, host: str, expires: float) -> None:
        with SweepStore(store) as db:
            db.db.executemany(
                "INSERT OR REPLACE INTO claims (key, run_id, pid, host, claimed_at, expires_at) VALUES (?, 'other', ?, ?, ?, ?)",
                [(k, pid, host, now, expires) for k in keys],
            )

    # a dead process on this host: taken over at once, though its lease has not expired
    hold(tmp_path / "dead.db", _dead_pid(), host, now + 3600)
    messages: list[str] = []
    summary = run_sweep(cfg, tmp_path / "dead.db", workers=0, notify=messages.append)
    assert (summary.cases_computed, summary.cases_by_other_runs, messages) == (2, 0, [])
    # an expired lease on another host: taken over
    hold(tmp_path / "expired.db", os.getpid(), "elsewhere.example", now - 1)
    assert run_sweep(cfg, tmp_path / "expired.db", workers=0).cases_computed == 2
    # a live run's claim: left to it with wait=False, waited for (here until its lease expires) by default
    hold(tmp_path / "live.db", os.getppid(), host, time.time() + 3600)
    left = run_sweep(cfg, tmp_path / "live.db", workers=0, wait=False)
    assert (left.cases_computed, left.cases_left, left.cases_done, left.other_runs) == (0, 2, 0, [f"pid {os.getppid()} on {host}"])
    hold(tmp_path / "live.db", os.getppid(), host, time.time() + 0.6)
    started = time.perf_counter()
    waited = run_sweep(cfg, tmp_path / "live.db", workers=0, notify=messages.append)
    assert waited.cases_computed == 2 and time.perf_counter() - started >= 0.4
    assert messages == [f"2 cases claimed by another run (pid {os.getppid()} on {host}); waiting for them"]


def test_an_interrupted_run_releases_its_claims(tmp_path):
    def stop(case, outcome):
        raise KeyboardInterrupt

    store = tmp_path / "s.db"
    with pytest.raises(SweepInterrupted):
        run_sweep(
            parse_config(SMALL.replace("k = [0.12, 0.24]", 'k = [0.12, 0.24]\npath = ["10*sin(0.05*x)", "0.008*x**2"]')),
            store,
            workers=0,
            on_case=stop,
        )
    with SweepStore(store) as db:
        assert len(db.rows()) == 1
        assert db.db.execute("SELECT count(*) FROM claims").fetchone()[0] == 0
        assert db.claim([c.key for c in plan(parse_config(SMALL))], "next")[0]  # a later run may take the rest at once


# ------------------------------------------------------------------------------------------
# 9-sweep: unwritable --store and --export, refused before any work
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("option", "target", "needle"),
    [
        ("--store", "/proc/x.sqlite", "cannot write --store /proc/x.sqlite: /proc is not writable"),
        ("--export", "/proc/x.csv", "cannot write --export /proc/x.csv: /proc is not writable"),
    ],
)
def test_unwritable_store_or_export_is_refused_before_any_work(tmp_path, capsys, option, target, needle):
    cfg = tmp_path / "missing.toml"  # never read: the targets are checked first
    argv = ["sweep", str(cfg), "--store", str(tmp_path / "s.db")]
    argv = [*argv[:2], "--store", target] if option == "--store" else [*argv, "--export", target]
    started = time.perf_counter()
    line = _one_line_error(main(argv), capsys.readouterr().err)
    assert needle in line and time.perf_counter() - started < 2.0
    assert not (tmp_path / "s.db").exists()


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused_for_the_store(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        cfg = tmp_path / "c.toml"
        cfg.write_text(SMALL)
        line = _one_line_error(main(["sweep", str(cfg), "--store", str(folder / "s.db")]), capsys.readouterr().err)
        assert "cannot write --store" in line
    finally:
        folder.chmod(0o700)
