"""Honest outcomes (issue 21, items 8, 9 and 11): tune's settle-by and infeasible results, unwritable outputs
refused before any work, a full disk as one line, absurd start coordinates and airspeeds, and NumPy/SciPy
warnings that lead up to a clean error kept off stderr.

Every command runs in-process; each case is a one-line ``acvf: error:`` and a known exit status. The
targets that cannot be written are ``/proc/...`` and a path under a regular file, which no user (root
included) can write.
"""

from __future__ import annotations

import errno
import json
import math
import sys
import warnings

import numpy as np
import pytest
from cli_checks import json_error
from cli_checks import one_line_error as _one_line_error

from acvf_design.commands.cli import main
from acvf_design.errors import ParameterError

#: The smallest tune there is: 2 x 3 candidates, one generation.
QUICK_TUNE = ["tune", "--popsize", "2", "--maxiter", "1"]




def _to_stderr(message, category, filename, lineno, file=None, line=None):
    """Show a warning on (the captured) stderr, as the interpreter does outside pytest."""
    sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def _run_showing_warnings(argv: list[str]) -> int:
    """``main(argv)`` with warnings printed to stderr (pytest would otherwise record them out of sight)."""
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = _to_stderr
        return main(argv)


def _must_not_run(*args, **kwargs):
    raise AssertionError("the work started before the output target was checked")


# -- item 8: tune --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("settle_by", ["0.01", "0.005"])
def test_a_settle_by_at_or_below_the_settling_margin_is_one_line_naming_the_smallest_allowed(capsys, settle_by):
    # 0.01 was an internal ZeroDivisionError; 0.005 exited 0 with gains that never settle
    assert main([*QUICK_TUNE, "--settle-by", settle_by, "--bank-limit", "45", "--json"]) == 2
    out = capsys.readouterr()
    line = _one_line_error(2, out.err)
    assert "settling margin of 0.01 s" in line and "smallest settle-by allowed is just above 0.01 s" in line
    assert json_error(out.out, line) == "ParameterError"


def test_the_tune_problem_refuses_a_settle_by_at_its_margin():
    from acvf_design.analysis.tune import TuneProblem, scenario_set
    from acvf_design.laws import get_law
    from acvf_design.laws.derive import derive
    from acvf_design.paths import parse_path
    from acvf_design.sim.model import Model

    derivation = derive(parse_path("10*sin(0.05*x)"), get_law("proposed"))
    cases = scenario_set([(-100.0, -20.0, math.pi / 2)], [(5.0, math.radians(30.0))])
    with pytest.raises(ParameterError, match="at or below the settling margin"):
        TuneProblem(derivation, cases, Model(), 0.01, None, 15.0, 2e-3, settle_margin=0.01)
    with pytest.raises(ParameterError, match="settling margin must be non-negative"):
        TuneProblem(derivation, cases, Model(), 1.0, None, 15.0, 2e-3, settle_margin=-1.0)


def test_an_infeasible_tune_exits_2_with_the_best_infeasible_candidate_in_the_json(capsys):
    # 29.6 m from the path at <= 15 m/s: nothing settles by 0.5 s
    assert main([*QUICK_TUNE, "--settle-by", "0.5", "--json"]) == 2
    out = capsys.readouterr()
    line = _one_line_error(2, out.err)
    assert "no candidate met the constraints (settle by 0.5 s)" in line and "relative violation" in line
    payload = json.loads(out.out)
    assert payload["feasible"] is False and payload["feasible_at_tuning_step"] is False and payload["verified"] is False
    assert set(payload["gains"]) == {"k", "eta", "eps"} and all(v > 0 for v in payload["gains"].values())
    assert payload["violation"] > 0 and payload["violation"] == max(payload["violation_by_scenario"])
    assert len(payload["violation_by_scenario"]) == len(payload["scenarios"]) == 1


def test_an_infeasible_tune_in_text_prints_the_result_then_the_one_line_error(capsys):
    assert main([*QUICK_TUNE, "--settle-by", "0.5"]) == 2
    out = capsys.readouterr()
    assert "NOT every check run meets the constraints" in out.out
    assert "no candidate met the constraints" in _one_line_error(2, out.err)


# -- item 9: unwritable outputs, before any work ---------------------------------------------------------------


def _unwritable(tmp_path, name: str) -> list[str]:
    afile = tmp_path / "afile"
    afile.write_text("")
    return [f"/proc/{name}", str(afile / name)]


def test_unwritable_outputs_are_refused_before_any_work(tmp_path, capsys, monkeypatch):
    import acvf_design.analysis.tune
    import acvf_design.analysis.verify
    import acvf_design.report.build
    import acvf_design.sim.simulate

    monkeypatch.setattr(acvf_design.analysis.verify, "verify", _must_not_run)
    monkeypatch.setattr(acvf_design.analysis.tune, "tune", _must_not_run)
    monkeypatch.setattr(acvf_design.sim.simulate, "simulate", _must_not_run)
    monkeypatch.setattr(acvf_design.report, "build_report", _must_not_run)
    for argv, name in (
        (["verify", "--samples", "64", "--out"], "x.json"),
        ([*QUICK_TUNE, "--plot"], "x.png"),
        (["simulate", "--plot"], "x.png"),
        (["report", "--quick", "--out"], "report"),
    ):
        for target in _unwritable(tmp_path, name):
            assert main([*argv, target, "--json"]) == 2, (argv, target)
            out = capsys.readouterr()
            line = _one_line_error(2, out.err)
            assert target in line and ("not writable" in line or "is not a folder" in line), line
            assert json_error(out.out, line) == "ParameterError"


def test_a_full_disk_during_a_write_is_one_line_naming_the_file(tmp_path, capsys, monkeypatch):
    import acvf_design.fileio

    target = tmp_path / "v.json"

    def full(path, text):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / ".v.json.a1b2c3d4.tmp"))

    monkeypatch.setattr(acvf_design.fileio, "atomic_write_text", full)
    argv = ["verify", "--samples", "256", "--mc-cases", "0", "--no-refine", "--no-certify", "--out", str(target), "--json"]
    assert main(argv) == 2
    line = _one_line_error(2, capsys.readouterr().err)
    assert line == f"acvf: error: cannot write {target}: No space left on device"
    assert not target.exists()


def test_a_full_disk_in_the_real_atomic_write_is_one_line_and_leaves_no_file(tmp_path, capsys, monkeypatch):
    import os

    real_fsync = os.fsync

    def fsync(fd):
        # only the output folder is full: the caches a cold run fills (programs, kernels) still write
        if os.readlink(f"/proc/self/fd/{fd}").startswith(str(tmp_path)):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    target = tmp_path / "v.json"
    argv = ["verify", "--samples", "256", "--mc-cases", "0", "--no-refine", "--no-certify", "--out", str(target), "--json"]
    assert main(argv) == 2
    assert _one_line_error(2, capsys.readouterr().err) == f"acvf: error: cannot write {target}: No space left on device"
    assert list(tmp_path.iterdir()) == []


def test_an_os_error_line_names_what_failed():
    from acvf_design.commands.cli import os_error_line

    assert os_error_line(OSError(errno.EROFS, "Read-only file system", "/mnt/out.csv")) == "cannot write /mnt/out.csv: Read-only file system"
    assert os_error_line(OSError(errno.ENOENT, "No such file or directory", "/no/such.toml")) == "/no/such.toml: No such file or directory"
    assert os_error_line(OSError(errno.ENOSPC, "No space left on device")) == "cannot write: No space left on device"
    assert os_error_line(ConnectionRefusedError(errno.ECONNREFUSED, "Connection refused")) == "Connection refused (ConnectionRefusedError)"


# -- item 11: absurd numbers, and the warnings before a clean error ----------------------------------------------


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate", "--airspeed", "1e300"], "above 1000 m/s"),
        (["simulate", "--start=1e308,0,0"], "--start X = 1e+308 m is beyond ±1e+07 m"),
        (["simulate", "--start=0,-2e7,0"], "--start Y = -2e+07 m is beyond ±1e+07 m"),
        ([*QUICK_TUNE, "--start=1e308,0,0"], "--start X = 1e+308 m is beyond ±1e+07 m"),
    ],
    ids=["airspeed-1e300", "start-x-1e308", "start-y-2e7", "tune-start-x-1e308"],
)
def test_absurd_numbers_are_exactly_one_line_on_stderr(capsys, argv, needle):
    assert _run_showing_warnings([*argv, "--json"]) == 2
    out = capsys.readouterr()
    line = _one_line_error(2, out.err)
    assert needle in line and json_error(out.out, line) == "ParameterError"


def test_a_start_beyond_the_box_limit_is_refused_where_it_enters_a_simulation():
    from acvf_design.analysis import boxes
    from acvf_design.sim import limits
    from acvf_design.sim.simulate import simulate, simulate_batch

    assert boxes.MAX_BOX_M is limits.MAX_BOX_M == 1e7  # verify's box and a start share the one limit
    with pytest.raises(ParameterError, match=r"start x = 1e\+308 m is beyond"):
        simulate("10*sin(0.05*x)", "proposed", (1e308, 0.0, 0.0), duration=0.01)
    with pytest.raises(ParameterError, match=r"start y = -3e\+07 m is beyond"):
        simulate_batch("10*sin(0.05*x)", "proposed", [(-100.0, -20.0, 1.5), (0.0, -3e7, 0.0)], duration=0.01, backend="numpy")
    with pytest.raises(ParameterError, match="at most 1000 m/s"):
        simulate_batch("10*sin(0.05*x)", "proposed", [(-100.0, -20.0, 1.5)], duration=0.01, airspeed=np.array([1e300]), backend="numpy")


def test_the_model_refuses_an_airspeed_above_its_bound():
    from acvf_design.sim.model import MAX_AIRSPEED, Model

    assert Model(MAX_AIRSPEED, 5.0).airspeed == MAX_AIRSPEED
    with pytest.raises(ParameterError, match="above 1000 m/s"):
        Model(1e300, 5.0)


def _laws_command_that(monkeypatch, then):
    """Make ``acvf laws`` emit a NumPy overflow warning and a toolkit one-line warning, then call ``then()``."""
    import acvf_design.commands.laws as laws_command

    def emit(*args, **kwargs):
        np.float64(1e308) * np.float64(10.0)  # RuntimeWarning: overflow encountered in scalar multiply
        warnings.warn_explicit("acvf: a toolkit warning", RuntimeWarning, filename="acvf_design.test", lineno=0)
        then()

    monkeypatch.setattr(laws_command, "emit", emit)


def test_numpy_warnings_before_a_clean_error_are_dropped_and_the_toolkits_own_pass(capsys, monkeypatch):
    def fail():
        raise ParameterError("a clean error")

    _laws_command_that(monkeypatch, fail)
    assert _run_showing_warnings(["laws", "--json"]) == 2
    err = capsys.readouterr().err
    assert "overflow encountered" not in err
    assert "acvf: a toolkit warning" in err and err.strip().splitlines()[-1] == "acvf: error: a clean error"


def test_numpy_warnings_of_a_command_that_succeeds_are_shown_at_the_end(capsys, monkeypatch):
    _laws_command_that(monkeypatch, lambda: None)
    assert _run_showing_warnings(["laws", "--json"]) == 0
    err = capsys.readouterr().err
    assert "overflow encountered in scalar multiply" in err
    assert err.index("acvf: a toolkit warning") < err.index("overflow encountered")
