"""The whole wind envelope: the study (drift, progress, holdability), its report section, its Monte Carlo and a sweep to 1.5 v_a.

The envelope is flown once per module (two laws, four wind speeds, three directions, a 20 s horizon); each check
compares it with something computed another way: the drift with a recorded :func:`simulate` run, the drift and the
progress in winds above the airspeed with the bounds the wind itself imposes on the ground velocity.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from cli_checks import one_line_error, run_cli

from acvf_design.errors import ParameterError
from acvf_design.paths import parse_path
from acvf_design.sim.model import Model, start_heading
from acvf_design.sim.simulate import simulate, simulate_batch
from acvf_design.studies.wind_envelope import (
    DRIFT_LIMIT_M,
    feasible_course,
    path_holdable,
    wind_envelope,
)

PATH = "10*sin(0.05*x)"
LAWS = ["proposed", "npfg"]
RATIOS = (0.0, 0.5, 1.0, 1.5)
DIRECTIONS = (0.0, 90.0, 180.0)
DURATION, DT = 20.0, 0.02
START = (-100.0, -20.0)


@pytest.fixture(scope="module")
def env():
    return wind_envelope(PATH, LAWS, 10.0, RATIOS, DIRECTIONS, 30.0, START, DURATION, DT)


@pytest.mark.parametrize("ratio", [1.0, 1.2, 1.5])
def test_the_start_course_is_one_the_wind_allows_and_unchanged_below_the_airspeed(ratio):
    rng = np.random.default_rng(3)
    for chi, direction in rng.uniform(-math.pi, math.pi, size=(40, 2)):
        course = feasible_course(chi, 10.0, 10.0 * ratio, direction)
        start_heading(course, 10.0, 10.0 * ratio * math.cos(direction), 10.0 * ratio * math.sin(direction))  # raises if not flyable
    assert feasible_course(2.0, 10.0, 9.9, 0.0) == 2.0


def test_holdability_follows_the_wind_triangle_and_the_bank_limit():
    spec, xs = parse_path(PATH), np.linspace(-300.0, 300.0, 1201)
    bank = math.radians(30.0)
    assert path_holdable(spec, xs, 10.0, 0.0, 0.0, bank) == ("forward", "")
    way, why = path_holdable(spec, xs, 10.0, 0.0, 15.0, bank)  # a cross wind of 1.5 v_a: no course along the path
    assert way is None and why.count("the cross wind exceeds the airspeed") == 2
    assert path_holdable(spec, xs, 10.0, -15.0, 0.0, bank)[0] == "backward"  # blown back along it, nose into the wind
    # a 9 m/s tailwind: 19 m/s over the crest (curvature 0.025 1/m) asks for atan(19² · 0.025 / g) ≈ 42.6° forward
    way, why = path_holdable(spec, xs, 10.0, 9.0, 0.0, bank)
    assert way == "backward"  # upwind at 1 m/s needs almost no bank
    assert path_holdable(spec, xs, 10.0, 9.0, 0.0, math.radians(45.0))[0] == "forward"
    straight = parse_path("0.0*x")
    assert path_holdable(straight, xs, 10.0, 12.0, 0.0, bank)[0] == "forward"  # no curvature: any ground speed above 0 holds it


def test_the_drift_is_the_recorded_runs_max_error_over_its_last_half(env):
    spec = parse_path(PATH)
    for ratio, direction in [(0.5, 90.0), (1.5, 180.0)]:
        run = env.run("proposed", ratio, direction)
        model = Model(10.0, 10.0 * ratio, math.radians(direction), bank_limit=math.radians(30.0))
        ref = simulate(PATH, "proposed", (*START, math.radians(run.start_course_deg)), model, duration=DURATION, dt=DT, record_dt=0.1)
        e = spec.evaluate(ref.history["x"])["f"] - ref.history["y"]
        half = e.size // 2
        assert run.drift_m == pytest.approx(float(np.max(np.abs(e[half:]))), rel=1e-9, abs=1e-9)
        x = ref.history["x"]
        assert run.progress_mps == pytest.approx((x[-1] - x[half]) / (ref.history["t"][-1] - ref.history["t"][half]), rel=1e-9)


def test_above_the_airspeed_the_wind_bounds_what_any_law_can_do(env):
    """With w > v_a the ground velocity is v_a (cos ψ, sin ψ) + w: the wind's component alone fixes a bound."""
    w = 15.0
    y0, amplitude = START[1], 10.0
    for law in LAWS:
        cross = env.run(law, 1.5, 90.0)  # ẏ ≥ w − v_a: e = f(x) − y falls at least that fast
        assert cross.drift_m >= (w - 10.0) * DURATION + y0 - amplitude
        assert not cross.bounded and env.holdable[(1.5, 90.0)][0] is None
        head = env.run(law, 1.5, 180.0)  # ẋ ≤ v_a − w: blown back along the path
        assert head.blown_back and head.progress_mps <= (10.0 - w) + 1e-9
        assert env.holdable[(1.5, 180.0)][0] == "backward"


def test_the_verdicts_are_computed_from_the_runs(env):
    data = env.to_dict()
    assert json.loads(json.dumps(data, allow_nan=False)) == data
    for law in LAWS:
        runs = [r for r in env.runs if r.law == law]
        assert len(runs) == len(RATIOS) * len(DIRECTIONS)
        assert all((r.drift_m is None) == (r.failure is not None) for r in runs)
        for ratio, worst in zip(RATIOS, data["worst"][law], strict=True):
            drifts = [r.drift_m for r in runs if r.ratio == ratio]
            assert worst["drift_m"] == max(drifts)
            assert worst["bounded"] == all(r.failure is None and r.drift_m <= DRIFT_LIMIT_M and not r.growing for r in runs if r.ratio == ratio)
        up_to = env.bounded_up_to(law)
        assert up_to is not None and up_to < 1.5  # calm air is bounded; a cross wind of 1.5 v_a is not
        assert all(env.worst(law, r)["bounded"] for r in RATIOS if r <= up_to)
        assert not env.worst(law, min(r for r in RATIOS if r > up_to))["bounded"]
        verdict = data["verdicts"][law]
        holdable = [r for r in runs if env.holdable[(r.ratio, r.direction_deg)][0] is not None]
        assert (verdict["holdable_winds"], verdict["bounded_in_holdable"]) == (len(holdable), sum(r.bounded for r in holdable))
    calm = [env.run("proposed", 0.0, d).to_dict() for d in DIRECTIONS]
    assert calm[0]["tail"] == "settled" and all({**c, "direction_deg": 0.0} == calm[0] for c in calm)  # no wind: one run


def test_a_curve_or_a_law_that_cannot_be_flown_is_a_one_line_refusal():
    with pytest.raises(ParameterError, match="explicit path") as err:
        wind_envelope("implicit: x**2 + y**2 - 2500", ["proposed"], duration=1.0)
    assert "\n" not in str(err.value)
    env = wind_envelope(PATH, ["proposed", "no-such-law"], ratios=(0.0,), directions_deg=(0.0,), duration=0.5, dt=0.05)
    assert env.laws == ["proposed"] and "no-such-law" in env.errors and "\n" not in env.errors["no-such-law"]


def test_a_run_that_leaves_the_path_stops_with_its_reason():
    env = wind_envelope("sqrt(x+150)", ["proposed"], ratios=(1.5,), directions_deg=(180.0,), start=(-100.0, 0.0), duration=12.0, dt=0.05)
    (run,) = env.runs
    assert run.tail == "failed" and run.drift_m is None and not run.bounded
    assert run.failure.startswith("law 'proposed': undefined or not finite at x = ") and "\n" not in run.failure


def test_the_study_writes_its_files_and_its_monte_carlo_counts_the_refused_starts(tmp_path, capsys):
    rc, out, err = run_cli(
        capsys,
        "study",
        "wind_envelope",
        "--out",
        str(tmp_path),
        "--duration",
        "2",
        "--dt",
        "0.05",
        "--set",
        'laws=["proposed"]',
        "--set",
        "ratios=[0.0, 1.5]",
        "--set",
        "directions_deg=[0.0, 90.0]",
        "--json",
    )
    assert rc == 0, err
    files = {Path(p).name for p in json.loads(out)["files"]}
    assert files == {"wind_envelope.json", "wind_envelope.csv", "wind_envelope.png"}
    data = json.loads((tmp_path / "wind_envelope.json").read_text())
    assert [r["ratio"] for r in data["runs"]] == [0.0, 0.0, 1.5, 1.5]
    mc = data["montecarlo"]
    from acvf_design.analysis.sobol import sobol_box
    from acvf_design.studies.montecarlo_laws import BOX

    chi = sobol_box(mc["starts"], [tuple(BOX["x"]), tuple(BOX["e"]), tuple(BOX["chi"])], mc["seed"])[:, 2]
    for row in mc["rows"]:
        speed, direction = row["ratio"] * 10.0, math.radians(row["direction_deg"])
        refusable = 0
        for c in chi:
            try:
                start_heading(float(c), 10.0, speed * math.cos(direction), speed * math.sin(direction))
            except ParameterError:
                refusable += 1
        assert row["refused"] == refusable and row["settled"] + row["refused"] + row["failed"] <= row["starts"]
    assert any(row["refused"] for row in mc["rows"] if row["ratio"] == 1.5)
    assert all(row["refused"] == 0 for row in mc["rows"] if row["ratio"] < 1.0)


SWEEP = """\
[sweep]
compute = ["metrics"]

[parameters]
airspeed = 10.0
wind_speed = [0.0, 7.5, 15.0]
wind_direction_deg = 0.0
bank_limit_deg = 30.0
initial_conditions = "both_ways"

[initial_conditions.both_ways]
starts = [[-100.0, -20.0, 0.0], [-100.0, -20.0, 180.0]]

[simulation]
duration = 4.0
dt = 0.01
"""


def test_a_sweep_flies_winds_up_to_one_and_a_half_airspeeds(tmp_path, capsys):
    from acvf_design.sweep import SweepStore, parse_config, plan

    config = tmp_path / "envelope.toml"
    config.write_text(SWEEP)
    store = tmp_path / "s.db"
    rc, out, err = run_cli(capsys, "sweep", str(config), "--store", str(store), "--workers", "0", "--json")
    assert rc == 0, err
    assert json.loads(out)["cases_computed"] == 3
    cases = plan(parse_config(SWEEP))
    with SweepStore(store) as db:
        rows = {row["spec"]["wind_speed"]: row for row in db.rows(c.key for c in cases)}
    model = Model(10.0, 15.0, 0.0, bank_limit=math.radians(30.0))
    alone = simulate_batch(PATH, "proposed", [(-100.0, -20.0, 0.0)], model, duration=4.0, dt=0.01)
    top = rows[15.0]["result"]["metrics"]
    assert top["failed"] == 1 and "cannot be flown in this wind" in top["stop_reason"]  # the upwind start: a course the wind does not allow
    assert top["first_effort"] == pytest.approx(alone.metrics[0].control_effort, rel=1e-12)
    assert rows[7.5]["result"]["metrics"]["failed"] == 0
    # without a bank limit a wind above the airspeed has no model to fly it: refused at load time, naming the key
    bare = tmp_path / "bare.toml"
    bare.write_text(SWEEP.replace("bank_limit_deg = 30.0\n", ""))
    rc, out, err = run_cli(capsys, "sweep", str(bare), "--store", str(tmp_path / "b.db"), "--workers", "0")
    line = one_line_error(rc, err)
    assert "parameters.wind_speed" in line and "needs a bank limit" in line


def test_the_section_renders_its_verdicts_from_the_runs(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    from acvf_design.report import wind_envelope_section as section
    from acvf_design.report.config import Context, ReportOptions, UserCase
    from acvf_design.report.section import Section
    from acvf_design.report.tables import Cell, fmt, resolve

    monkeypatch.setattr(section, "QUICK", section.Sizes(("proposed",), 6.0, 0.05, (0.0, 90.0)))
    (tmp_path / "figures").mkdir()
    ctx = Context(ReportOptions(tmp_path, quick=True), tmp_path)
    sec = Section("wind_envelope", "The whole wind envelope", tmp_path / "figures")
    section.build(ctx, sec)
    assert sec.failures == [] and (tmp_path / "figures" / "wind_envelope_drift.png").is_file()
    results = {"wind_envelope": sec.data}
    shown = [f for b in sec.blocks if b.kind in ("p", "finding", "note") for f in b.content if isinstance(f, Cell)]
    shown += [c for b in sec.blocks if b.kind == "table" for row in b.content.rows for c in row if c.key]
    assert len(shown) > 40
    for cell in shown:
        assert fmt(resolve(results, cell.key), cell.spec) == cell.text
    data = sec.data["envelope"]
    assert data["duration_s"] == 6.0 and data["directions_deg"] == [0.0, 90.0]
    groups = sec.data["findings"]["groups"]
    assert [g["ratio"] for g in groups] == [data["verdicts"]["proposed"]["bounded_up_to"]]
    # a user's curve: the section says why it does not apply, and nothing fails
    user = UserCase("implicit: x**2 + y**2 - 2500", (90.0, 40.0, math.pi), Model(), 6.0)
    curve = Section("wind_envelope", "x", tmp_path / "figures")
    section.build(Context(ReportOptions(tmp_path, quick=True, user=user), tmp_path), curve)
    assert [f["kind"] for f in curve.failures] == ["not available"] and curve.status == "ok"
