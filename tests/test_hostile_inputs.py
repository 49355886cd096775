"""Hostile and degenerate inputs: each ends quickly with a one-line error and a non-zero exit, or a correct result.

Classes: symbolic solving that used to hang, false refusals from badly scaled tolerances, poles and
undefined regions of explicit paths, unbounded work, internal errors on bad output paths, and file
modes and folder replacement. Command-line cases run in this process through ``cli.main`` (no
subprocess start-up), except the one hang case, which runs in a subprocess with a timeout so that a
regression fails instead of hanging the suite.
"""

from __future__ import annotations

import math
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp
from cli_checks import one_line_error as _one_line_error
from cli_checks import run_cli as _cli

from acvf_design import symbols as sym
from acvf_design.errors import ParameterError, PathDomainError, PathSyntaxError
from acvf_design.fileio import aside_prefix, atomic_write_bytes, atomic_write_text, recover_folder, replace_folder
from acvf_design.paths import parse_path
from acvf_design.paths.critical_points import MAX_DEGREE, polynomial_critical_set, value_and_size
from acvf_design.paths.domain import MAX_SECOND_DERIVATIVE, MAX_SLOPE, UndefinedRegions, check_defined, undefined_regions
from acvf_design.paths.language import parse_expression
from acvf_design.sim.limits import DEFAULT_MAX_STEPS, MAX_STEPS_ENV
from acvf_design.sim.reference import simulate_reference
from acvf_design.sim.simulate import simulate

HANG = "implicit: x**6*y**5 + 3*x**4*y**3 - x**2*y**7 + y**6 - 5*x**3 + 2*y - 7"
FALSE_REFUSAL = "implicit: x**7*y**5 + x**6 + y**9 - 3*x*y - 1"






def _is_critical(phi: sp.Expr, x: float, y: float) -> bool:
    """An independent check at 40 digits: both partial derivatives vanish at (x, y) to within their term sizes."""
    with mpmath.workdps(40):
        for g in (sp.diff(phi, sym.x), sp.diff(phi, sym.y)):
            value = abs(complex(sp.N(g.subs({sym.x: sp.Float(x, 40), sym.y: sp.Float(y, 40)}), 40)))
            size = float(sum(abs(complex(sp.N(t.subs({sym.x: sp.Float(x, 40), sym.y: sp.Float(y, 40)}), 40))) for t in sp.Add.make_args(sp.expand(g))))
            if value > 1e-8 * max(size, 1e-300):
                return False
    return True


# ---------------------------------------------------------------------------------------------------------
# hangs in symbolic solving


def test_the_derive_that_hung_in_sympy_solve_finishes_with_exact_critical_points(tmp_path):
    """A subprocess with a timeout: a regression fails here instead of hanging the suite."""
    code = f"from acvf_design.commands.cli import main; raise SystemExit(main(['derive', '--path', {HANG!r}, '--out', {str(tmp_path / 'g')!r}, '--json']))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "g" / "guidance.py").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g"]  # nothing written outside --out


@pytest.mark.parametrize(
    "body",
    [
        HANG.removeprefix("implicit: "),
        "x**3 + 3*x**2*y - 2*x*y**2 + y**3 - 7*x**2 + 3*x*y - 2*y**2 + x - y - 1",  # sympy.solve: ~18 s
        "x**5 + y**5 - 3*x*y - 1",
        "x**9*y**2 - 4*x**3*y**6 + y**11 - 2*x + 3*y - 1",
    ],
)
def test_polynomial_critical_points_are_exact_and_fast(body):
    phi = parse_expression(body, ("x", "y"))
    started = time.perf_counter()
    found, why = polynomial_critical_set(phi)
    assert time.perf_counter() - started < 5.0
    assert found is not None, why
    assert found.points, "each of these has real critical points"
    for x, y in found.points:
        assert _is_critical(phi, x, y), (x, y)


def test_a_polynomial_over_the_budget_falls_back_to_the_numeric_search_and_says_so():
    text = "implicit: (x**2 + y**2)**13 - 1e30"  # degree 26
    started = time.perf_counter()
    report = parse_path(text).critical
    assert time.perf_counter() - started < 10.0
    assert report.method == "numeric"
    assert any(f"budget of {MAX_DEGREE}" in note for note in report.notes)
    (p,) = report.points
    assert math.hypot(p.x, p.y) < 1e-6


def test_a_phi_whose_derivatives_explode_is_refused_in_bounded_time():
    """A product of 19 factors: its second derivatives have ~130k nodes (minutes of differentiation and code generation)."""
    phi = "*".join(f"(1 + 0.0{i % 9 + 1}*sin({i}*x/100 + y/{i + 3}))" for i in range(1, 20)) + " - 1.01"
    started = time.perf_counter()
    with pytest.raises(PathSyntaxError, match="too large to analyse"):
        parse_path(f"implicit: {phi}")
    assert time.perf_counter() - started < 10.0


def test_the_numeric_search_keeps_only_true_critical_points():
    phi_text = "sin(x/10)*cos(y/10) - 0.3"
    report = parse_path(f"implicit: {phi_text}").critical
    assert report.method == "numeric" and len(report.points) > 4
    # |grad phi| is up to 0.1 here: a critical point is where it is zero to rounding (at 40 digits)
    for p in report.points:
        gx = mpmath.cos(mpmath.mpf(p.x) / 10) * mpmath.cos(mpmath.mpf(p.y) / 10) / 10
        gy = -mpmath.sin(mpmath.mpf(p.x) / 10) * mpmath.sin(mpmath.mpf(p.y) / 10) / 10
        assert abs(gx) < 1e-12 and abs(gy) < 1e-12, p
    # extrema where |sin(x/10) cos(y/10)| = 1 (phi = 0.7 or -1.3), saddles where both factors vanish (phi = -0.3)
    expected = {"maximum": 0.7, "minimum": -1.3, "saddle": -0.3}
    for p in report.points:
        assert p.phi == pytest.approx(expected[p.kind], abs=1e-9), p


# ---------------------------------------------------------------------------------------------------------
# false refusals: tolerances relative to the terms at the point


def test_a_critical_point_off_the_curve_is_not_refused_however_steep_the_curve():
    report = parse_path(FALSE_REFUSAL).critical
    origin = [p for p in report.points if p.x == 0.0 and p.y == 0.0]
    assert len(origin) == 1
    assert origin[0].phi == -1.0 and origin[0].kind == "saddle"
    assert report.grad_median > 1e6  # the old tolerance scaled with this


@pytest.mark.parametrize("scale", [1e-8, 1.0, 1e8])
def test_singular_points_are_refused_at_any_scale_and_regular_ones_accepted(scale):
    lemniscate = f"implicit: {scale!r}*((x**2 + y**2)**2 - 2*50**2*(x**2 - y**2))"
    with pytest.raises(PathDomainError, match="self-intersection or cusp"):
        parse_path(lemniscate)
    circle = parse_path(f"implicit: {scale!r}*(x**2 + y**2 - 2500)").critical
    (p,) = circle.points
    assert p.kind == "minimum" and p.phi == pytest.approx(-2500 * scale)


def test_a_shifted_cusp_is_refused_at_its_own_position():
    with pytest.raises(PathDomainError, match=r"at \(10, 20\)"):
        parse_path("implicit: (x - 10)**3 - (y - 20)**2")


def test_value_and_size_measures_cancellation_not_the_result():
    expr = parse_expression("x**2 - 2*x*y + y**2", ("x", "y"))
    value, size = value_and_size(expr, 1e8, 1e8)
    assert value == 0.0 and size == pytest.approx(4e16)
    value, size = value_and_size(parse_expression("sin(x) - 1", ("x",)), math.pi / 2, 0.0)
    assert abs(value) < 1e-15 and size == pytest.approx(2.0)


# ---------------------------------------------------------------------------------------------------------
# poles and undefined regions of explicit paths


@pytest.mark.parametrize(
    "path, lo, hi, where",
    [
        ("1/(x-3)", -310.0, 290.0, "x = 3 "),
        ("1/(x+50)", -150.0, 150.0, "x = -50 "),
        ("1/(x**2 - 2)", -10.0, 10.0, "x = -1.41421 "),
        ("tan(x/10)", -20.0, 20.0, "x = -15.708 "),
        ("log(x)", -5.0, 5.0, "x = 0 "),
        ("1/(x - pi)", 0.0, 10.0, "x = 3.14159 "),
        ("1/(exp(x) - 2)", -5.0, 5.0, "x = 0.693147 "),
        ("exp(1/(x - 3.3))", 0.0, 10.0, "x = 3.3 "),
        ("sin(1e99*x)", -250.0, 50.0, "x = -250"),
        ("sqrt(x - 1)", 0.0, 50.0, "x = "),
    ],
)
def test_poles_and_undefined_regions_are_refused_naming_x(path, lo, hi, where):
    with pytest.raises(PathDomainError) as info:
        check_defined(parse_path(path), lo, hi)
    message = str(info.value)
    assert where in message + " " and "\n" not in message


@pytest.mark.parametrize("path, lo, hi", [("10*sin(0.05*x)", -250, 50), ("0.008*x**2", -250, 50), ("1/(sin(x) + 2)", -100, 100), ("sqrt(x + 120)", -100, 0), ("sin(100*x)", -10, 10)])
def test_paths_defined_over_the_range_pass(path, lo, hi):
    check_defined(parse_path(path), lo, hi)
    assert not undefined_regions(parse_path(path), lo, hi)


def test_an_implicit_curve_is_not_traced_across_a_pole():
    """phi = 1/(x - 3.5) - y changes sign across x = 3.5 without a zero: the trace must not join the branches there."""
    trace = parse_path("implicit: 1/(x - 3.5) - y").trace
    assert len(trace.components) == 2 and not any(trace.closed)
    sides = sorted(bool(np.all(c[:, 0] > 3.5)) for c in trace.components if np.all(np.isfinite(c)))
    assert sides == [False, True]  # one branch each side of the pole
    for c in trace.components:
        assert np.all(np.sign(c[:, 0] - 3.5) == np.sign(c[:, 1]))  # on the hyperbola's branches, never across


def test_curves_are_left_to_their_trace():
    check_defined(parse_path("implicit: x**2 + y**2 - 2500"), -1e3, 1e3)


def test_a_step_across_a_narrow_region_is_caught():
    regions = UndefinedRegions(-10.0, 10.0, ((2.99, 3.01, "pole at x = 3"),))
    assert regions.crossed(2.0, 4.0) == "pole at x = 3"  # neither end inside
    assert regions.crossed(4.0, 2.0) == "pole at x = 3"
    assert regions.crossed(3.02, 9.0) is None and regions.crossed(-10.0, 2.98) is None


def test_a_run_into_a_pole_stops_naming_x_and_one_that_stays_away_runs():
    with pytest.raises(PathDomainError, match=r"run stopped at x = 2\.9\d+ .*x = 3 "):
        simulate("1/(x-3)", "proposed", (-10.0, 0.0, 0.0), duration=30.0)
    with pytest.raises(PathDomainError, match=r"run stopped .*x = 3 "):
        simulate_reference("1/(x-3)", "proposed", (-10.0, 0.0, 0.0), duration=30.0, rtol=1e-6, atol=1e-6, sample_dt=0.01)
    # flying toward +x from x = 0, the pole at x = -50 is never reached: a correct, finite result
    m = simulate("1/(x+50)", "proposed", (0.0, 0.0, 0.0), duration=5.0).metrics
    assert math.isfinite(m.control_effort) and m.peak_accel < 20.0


def test_simulate_refuses_poles_and_unflyable_paths_on_the_command_line(capsys):
    rc, out, err = _cli(capsys, "simulate", "--path", "1/(x-3)", "--start=-10,0,0", "--duration", "30")
    assert "x = 3 " in _one_line_error(rc, err) and out == ""
    rc, _, err = _cli(capsys, "simulate", "--path", "sin(1e99*x)")
    assert f"> {MAX_SLOPE:g}" in _one_line_error(rc, err) or f"> {MAX_SECOND_DERIVATIVE:g}" in err


# ---------------------------------------------------------------------------------------------------------
# unbounded work


def test_a_run_too_long_to_record_is_refused_before_it_starts(monkeypatch):
    started = time.perf_counter()
    with pytest.raises(ParameterError, match=r"1e\+09 steps .* above the limit of 1000000 steps"):
        simulate("0.008*x**2", duration=1e6)
    assert time.perf_counter() - started < 5.0
    with pytest.raises(ParameterError, match="above the limit of 10 steps"):
        simulate("0.008*x**2", duration=0.1, max_steps=10)
    assert simulate("0.008*x**2", duration=0.1, max_steps=100).history["t"].size == 101
    monkeypatch.setenv(MAX_STEPS_ENV, "50")
    with pytest.raises(ParameterError, match="above the limit of 50 steps"):
        simulate("0.008*x**2", duration=0.1)
    monkeypatch.setenv(MAX_STEPS_ENV, "lots")
    with pytest.raises(ParameterError, match=MAX_STEPS_ENV):
        simulate("0.008*x**2", duration=0.1)
    assert DEFAULT_MAX_STEPS == 1_000_000


def test_the_step_limit_on_the_command_line(capsys):
    rc, _, err = _cli(capsys, "simulate", "--duration", "1e6")
    assert "--max-steps" in _one_line_error(rc, err)
    rc, _, err = _cli(capsys, "simulate", "--duration", "1", "--max-steps", "10")
    assert "limit of 10 steps" in _one_line_error(rc, err)


# ---------------------------------------------------------------------------------------------------------
# internal errors on bad output paths


@pytest.mark.parametrize("command", [["simulate", "--duration", "0.1"], ["compare", "--laws", "proposed", "--duration", "0.1"]])
def test_a_bad_plot_target_is_a_one_line_error_and_writes_nothing(capsys, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("x")
    for target, words in [("folder", "is a folder"), ("x.exe", "unknown figure format"), ("file/run.png", "is not a folder")]:
        rc, out, err = _cli(capsys, *command, "--plot", target)
        assert words in _one_line_error(rc, err) and out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "folder"] and not any((tmp_path / "folder").iterdir())


# ---------------------------------------------------------------------------------------------------------
# files: modes and folder replacement


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_new_files_get_the_umask_and_replaced_files_keep_their_mode(tmp_path, mask):
    old = os.umask(mask)
    try:
        atomic_write_text(tmp_path / "new.txt", "a")
        assert stat.S_IMODE((tmp_path / "new.txt").stat().st_mode) == 0o666 & ~mask
        (tmp_path / "kept.txt").write_text("a")
        os.chmod(tmp_path / "kept.txt", 0o640)
        atomic_write_bytes(tmp_path / "kept.txt", b"b")
        assert stat.S_IMODE((tmp_path / "kept.txt").stat().st_mode) == 0o640
        assert (tmp_path / "kept.txt").read_bytes() == b"b"
    finally:
        os.umask(old)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.txt", "new.txt"]  # no temporary file left


def test_derive_and_plot_outputs_are_readable_like_any_other_tool_s(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    old = os.umask(0o022)
    try:
        rc, _, err = _cli(capsys, "derive", "--path", "0.008*x**2", "--out", "g")
        assert rc == 0, err
        rc, _, err = _cli(capsys, "simulate", "--duration", "0.2", "--plot", "run.png")
        assert rc == 0, err
    finally:
        os.umask(old)
    files = [p for p in (tmp_path / "g").rglob("*") if p.is_file()] + [tmp_path / "run.png"]
    assert files and all(stat.S_IMODE(p.stat().st_mode) == 0o644 for p in files), [(p.name, oct(p.stat().st_mode)) for p in files]


def _folder(path: Path, text: str) -> Path:
    path.mkdir()
    (path / "index.html").write_text(text)
    return path


@pytest.mark.parametrize("exchange", [True, False])
def test_replace_folder_leaves_the_old_or_the_new_folder(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr("acvf_design.fileio._exchange", lambda a, b: False)
    target = _folder(tmp_path / "R", "old")
    replace_folder(_folder(tmp_path / ".R.building-1", "new"), target)
    assert (target / "index.html").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["R"]
    replace_folder(_folder(tmp_path / ".S.building-1", "first"), tmp_path / "S")  # no old folder
    assert (tmp_path / "S" / "index.html").read_text() == "first"


def test_a_replacement_cut_off_between_its_renames_is_recovered(tmp_path, monkeypatch):
    # what a kill -9 between the two renames of the fallback leaves: no R, its aside copy
    _folder(tmp_path / f"{aside_prefix(tmp_path / 'R')}dead", "old")
    assert recover_folder(tmp_path / "R") == tmp_path / "R"
    assert (tmp_path / "R" / "index.html").read_text() == "old"
    assert recover_folder(tmp_path / "R") is None  # nothing to do now
    # and a later replacement repairs first, then replaces
    os.rename(tmp_path / "R", tmp_path / f"{aside_prefix(tmp_path / 'R')}dead2")
    monkeypatch.setattr("acvf_design.fileio._exchange", lambda a, b: False)
    replace_folder(_folder(tmp_path / ".R.building-2", "new"), tmp_path / "R")
    assert (tmp_path / "R" / "index.html").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["R"]


def test_the_exchange_is_atomic_where_the_system_has_it(tmp_path):
    from acvf_design.fileio import _exchange

    a, b = _folder(tmp_path / "a", "A"), _folder(tmp_path / "b", "B")
    if not _exchange(a, b):
        pytest.skip("no renameat2(RENAME_EXCHANGE) on this system or file system")
    assert (a / "index.html").read_text() == "B" and (b / "index.html").read_text() == "A"


def test_undefined_regions_are_numbers_not_nan():
    regions = undefined_regions(parse_path("1/(x-3)"), -10.0, 10.0)
    assert regions and all(np.isfinite([a, b]).all() and a <= 3.0 <= b for a, b, _ in regions.intervals[:1])
