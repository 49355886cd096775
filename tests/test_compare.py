"""Scenarios as data, the comparison, and ``acvf compare`` / ``acvf simulate`` on good and bad input (a few in subprocesses)."""

import json
import math
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

from acvf_design.analysis.compare import ROW_METRICS, compare
from acvf_design.errors import ConfigError, ParameterError
from acvf_design.laws import law_names
from acvf_design.sim.scenarios import load_scenario, scenario_names

PAPER_SCENARIOS = {"table1", "parabola1", "parabola2", "polynomial1", "polynomial2"}

GOOD = """
name = "mine"
path = "0.1*x"
duration = 2.0
laws = ["proposed", "gvf"]
[start]
x = 0.0
y = -5.0
chi_deg = 0.0
[model]
airspeed = 10.0
wind_speed = 2.0
wind_direction_deg = 90.0
[params.proposed]
eta = 2.0
"""


def acvf(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "acvf_design.commands.cli", *args], capture_output=True, text=True, timeout=timeout)


def test_the_paper_scenarios_ship_with_the_package():
    assert PAPER_SCENARIOS <= set(scenario_names())
    table1 = load_scenario("table1")
    assert table1.path == "10*sin(0.05*x)" and table1.duration == 15.0
    assert table1.start == pytest.approx((-100.0, -20.0, math.pi / 2))
    assert table1.model.airspeed == 10.0 and table1.model.wind_speed == 5.0
    assert table1.model.wind_direction == pytest.approx(math.radians(30.0))
    assert table1.published["proposed"] == {"settling_time_s": 4.24, "control_effort": 342.5}
    assert table1.published["nelson"] == {"settling_time_s": 4.11, "control_effort": 1560.8}
    assert table1.published["arcsine"] == {"settling_time_s": 4.63, "control_effort": 1121.1}
    assert set(table1.laws) == set(law_names())
    starts = {name: load_scenario(name).start for name in ("parabola1", "parabola2", "polynomial1", "polynomial2")}
    assert starts["parabola1"] == pytest.approx((-100.0, -20.0, math.pi / 2))
    assert starts["parabola2"] == pytest.approx((-100.0, 125.0, 0.0))
    assert starts["polynomial1"] == pytest.approx((0.0, -50.0, math.pi / 2))
    assert starts["polynomial2"] == pytest.approx((0.0, 50.0, 0.0))
    assert load_scenario("parabola1").path == "0.008*x**2"
    assert load_scenario("polynomial2").path == "0.0005*x**3 - 0.05*x**2 + 0.5*x"


def test_a_user_scenario_file_loads(tmp_path):
    file = tmp_path / "mine.toml"
    file.write_text(GOOD)
    scen = load_scenario(file)
    assert scen.name == "mine" and scen.laws == ("proposed", "gvf")
    assert scen.law_params("proposed") == {"eta": 2.0} and scen.law_params("gvf") == {}
    assert scen.dt == 1e-3 and scen.model.a_max is None


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda t: t.replace('name = "mine"', 'name = "mine"\ncolour = "red"'), "unknown key.*colour"),
        (lambda t: t.replace('path = "0.1*x"\n', ""), "missing key 'path'"),
        (lambda t: t.replace('"0.1*x"', "\"__import__('os')\""), "bad 'path'"),
        (lambda t: t.replace("duration = 2.0", "duration = -2.0"), "'duration' must be positive"),
        (lambda t: t.replace("duration = 2.0", 'duration = "long"'), "'duration' must be a finite number"),
        (lambda t: t.replace("wind_speed = 2.0", "wind_speed = 10.0"), "at or above the airspeed"),
        (lambda t: t.replace('"gvf"]', '"nope"]'), "unknown law 'nope'"),
        (lambda t: t.replace("eta = 2.0", "kappa = 2.0"), "no parameter 'kappa'"),
        (lambda t: t.replace("chi_deg = 0.0\n", ""), r"missing key 'chi_deg'"),
        (lambda t: t.replace("[model]", "[modell]"), "unknown key.*modell"),
        (lambda t: t + "\n[[[", "invalid TOML"),
    ],
)
def test_a_bad_scenario_file_is_a_config_error_naming_the_key(tmp_path, edit, match):
    file = tmp_path / "bad.toml"
    file.write_text(edit(GOOD))
    with pytest.raises(ConfigError, match=match):
        load_scenario(file)


def test_unknown_scenario_and_missing_file():
    with pytest.raises(ConfigError, match="unknown scenario 'table9'.*table1"):
        load_scenario("table9")
    with pytest.raises(ConfigError, match="cannot read"):
        load_scenario("/nonexistent/dir/x.toml")


def test_comparison_has_one_row_per_law_and_no_nan():
    result = compare("table1", duration=2.0)
    assert [row.law for row in result.rows] == list(load_scenario("table1").laws)
    payload = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    for row in payload["rows"]:
        for key in ("settling_time_s", "control_effort", "final_error_m", "peak_accel", *ROW_METRICS):
            assert key in row
        assert row["error"] is None and row["control_effort"] > 0
    proposed = result.row("proposed")
    assert proposed.published == {"settling_time_s": 4.24, "control_effort": 342.5}
    # 2 s is before the proposed law settles: no settling time, so no difference for it, never a NaN.
    assert proposed.differences()["settling_time_s"] is None
    assert proposed.differences()["control_effort"] == pytest.approx(proposed.metrics.control_effort - 342.5)
    assert result.row("arcsine").reconstruction and "RECONSTRUCTION" in result.table()
    with pytest.raises(ParameterError, match="unknown law"):
        compare("table1", ["proposed", "nope"], duration=1.0)


def test_a_law_that_cannot_fly_a_scenario_gives_an_error_row(tmp_path):
    file = tmp_path / "circle.toml"
    file.write_text(
        GOOD.replace('"0.1*x"', '"implicit: x**2 + y**2 - 2500"').replace('laws = ["proposed", "gvf"]', 'laws = ["proposed", "l1"]')
    )
    result = compare(load_scenario(file), duration=1.0)
    assert result.row("proposed").error is None and result.row("proposed").metrics is not None
    l1 = result.row("l1")
    assert l1.metrics is None and "explicit path" in l1.error
    assert json.loads(json.dumps(result.to_dict(), allow_nan=False))["rows"][1]["settling_time_s"] is None


def test_acvf_compare_table1_json_gives_a_row_for_every_law():
    done = acvf("compare", "--scenario", "table1", "--json", "--workers", "2")
    assert done.returncode == 0, done.stderr
    payload = json.loads(done.stdout)
    rows = {row["law"]: row for row in payload["rows"]}
    assert set(rows) == set(law_names())
    for row in rows.values():
        for key in ("settling_time_s", "control_effort", "final_error_m", "peak_accel"):
            assert key in row
    assert abs(rows["proposed"]["settling_time_s"] - 4.24) <= 0.01
    assert abs(rows["proposed"]["control_effort"] - 342.5) <= 0.01 * 342.5
    assert rows["nelson"]["published"] == {"settling_time_s": 4.11, "control_effort": 1560.8}
    assert rows["arcsine"]["reconstruction"] is True


def test_acvf_compare_plot_draws_every_law(tmp_path, capsys):
    """``--plot`` keeps every law's run for the figure (the rows of those runs equal the kernel's: see below); a short horizon."""
    from acvf_design.commands.cli import main

    plot = tmp_path / "compare.png"
    assert main(["compare", "--scenario", "table1", "--duration", "2", "--json", "--plot", str(plot)]) == 0, capsys.readouterr().err
    rows = {row["law"]: row for row in json.loads(capsys.readouterr().out)["rows"]}
    assert set(rows) == set(law_names()) and all(row["error"] is None for row in rows.values())
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 10_000


#: Bad input run as its own ``acvf`` process, one case per command (what a shell sees: the exit status, stderr).
BAD_INPUT = [
    (("simulate", "--wind", "10,30", "--duration", "1"), "at or above the airspeed"),
    (("compare", "--scenario", "nope"), "unknown scenario 'nope'"),
]

#: More of the same, run in this process through ``acvf_design.commands.cli.main`` (same code path, no start-up cost).
MORE_BAD_INPUT = [
    (("simulate", "--path", "log(x)", "--start=-100,-20,90", "--duration", "1"), "undefined"),
    (("simulate", "--param", "k=0", "--duration", "1"), "k must be positive"),
    (("simulate", "--duration", "0"), "duration must be positive"),
    (("simulate", "--dt", "0", "--duration", "1"), "step must be positive"),
    (("simulate", "--law", "nope"), "'nope' is not one of 'proposed'"),
    (("simulate", "--wind", "12,0", "--duration", "1"), "at or above the airspeed"),
    (("simulate", "--param", "eta=-1", "--duration", "1"), "eta must be positive"),
    (("simulate", "--law", "npfg", "--param", "period=0", "--duration", "1"), "period must be positive"),
    (("simulate", "--duration", "-3"), "duration must be positive"),
    (("simulate", "--law", "GVF", "--param", "k=0.1"), "no parameter 'k'"),
    (("simulate", "--path", "sqrt(60 - x)", "--start=50,0,0", "--duration", "3"), "undefined"),
    (("compare", "--scenario", "table1", "--laws", "proposed,nope"), "unknown law 'nope'"),
    (("compare", "--scenario", "table1", "--duration", "0"), "duration must be positive"),
    (("compare", "--scenario", "table1", "--workers", "0"), "--workers must be at least 1"),
]


def _check_one_line(args, match, code, out, err):
    assert code == 2, (args, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("acvf: error: "), (args, err)
    assert match in lines[0], (args, lines[0])
    assert "Traceback" not in err
    assert json.loads(out)["error"] == lines[0].removeprefix("acvf: error: ")  # with --json the error is an object on stdout too


def test_bad_input_is_one_line_and_a_nonzero_exit():
    with ThreadPoolExecutor(max_workers=2) as pool:
        outcomes = list(pool.map(lambda case: (case, acvf(*case[0], "--json")), BAD_INPUT))
    for (args, match), done in outcomes:
        _check_one_line(args, match, done.returncode, done.stdout, done.stderr)


@pytest.mark.parametrize("args, match", MORE_BAD_INPUT)
def test_more_bad_input_in_process(args, match, capsys):
    from acvf_design.commands.cli import main

    code = main([*args, "--json"])
    captured = capsys.readouterr()
    _check_one_line(args, match, code, captured.out, captured.err)


def test_compare_under_a_bank_limit_reports_the_bank():
    import dataclasses
    import math

    from acvf_design.analysis.compare import compare
    from acvf_design.sim.scenarios import load_scenario

    scen = load_scenario("table1")
    limited = dataclasses.replace(scen, model=dataclasses.replace(scen.model, bank_limit=math.radians(40.0)), duration=6.0)
    result = compare(limited, ["proposed", "npfg"])
    for row in result.rows:
        assert row.metrics.peak_bank_deg <= 40.0 + 1e-9
        assert row.metrics.bank_saturation_fraction > 0.0  # both laws ask for more than 40 deg early on
    assert "bank limited to 40 deg" in result.table()
    rows = result.to_dict()["rows"]
    assert all(isinstance(r["peak_bank_deg"], float) for r in rows)


def test_kernel_rows_and_recorded_runs_match_the_scalar_simulator():
    """Metrics-only rows and runs recorded every step or every 10 ms (compiled kernel) give the scalar loop's numbers and samples."""
    import numpy as np

    from acvf_design.sim.simulate import simulate

    laws = ["proposed", "nelson"]
    scen = load_scenario("table1")
    scalar = {law: simulate(scen.path, law, scen.start, scen.model, duration=2.0, label=law, engine="scalar") for law in laws}
    every = compare("table1", laws, duration=2.0)
    tabulated = compare("table1", laws, duration=2.0, histories=False)
    recorded = compare("table1", laws, duration=2.0, histories=["nelson"], record_dt=0.01)
    for law in laws:
        ref = scalar[law].metrics.to_dict()
        for other in (every, tabulated, recorded):
            assert other.row(law).params == scalar[law].params
            for key, value in other.row(law).metrics.to_dict().items():
                assert value == ref[key] if ref[key] is None else value == pytest.approx(ref[key], rel=1e-9, abs=1e-9), (law, key)
    assert all(row.result is None for row in tabulated.rows)
    assert recorded.row("proposed").result is None
    for run, stride in ((every.row("nelson").result, 1), (recorded.row("nelson").result, 10)):
        full = scalar["nelson"]
        assert run.dt == full.dt and run.history["t"][-1] == pytest.approx(2.0)
        assert set(run.history) == set(full.history) and run.history["t"].size == 2000 // stride + 1
        for key, values in run.history.items():
            np.testing.assert_allclose(values, full.history[key][::stride], rtol=1e-9, atol=1e-9, err_msg=key)


def test_a_lagged_row_is_the_recorded_kernel_run():
    """A roll lag (the bank as a state) is flown by the kernel: a recorded run and a metrics-only row agree."""
    import dataclasses

    from acvf_design.sim.simulate import simulate

    scen = load_scenario("table1")
    model = dataclasses.replace(scen.model, bank_limit=math.radians(40.0), roll_tau=0.3)
    run = simulate(scen.path, "proposed", scen.start, model, duration=0.5, record_dt=0.1)
    assert run.history["t"].size == 6 and run.engine == "compiled"
    row = compare(dataclasses.replace(scen, model=model), ["proposed"], duration=0.5, histories=False).row("proposed")
    assert row.metrics.control_effort == run.metrics.control_effort
    with pytest.raises(ParameterError, match="record_dt"):
        compare("table1", ["proposed"], duration=1.0, record_dt=0.0)
