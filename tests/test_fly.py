"""The 6-DoF layer: frames, trim in wind, the inner loop on the bundled airframes, generated code vs NumPy, Sec. VI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acvf_design.errors import ParameterError
from acvf_design.sixdof import jsbsim_frame
from acvf_design.sixdof.aircraft import BUNDLED, open_fdm
from acvf_design.sixdof.guided_flight import FlightSetup, fly, scenario
from acvf_design.sixdof.outcome import settling_time
from acvf_design.sixdof.scaling import auto_scale, scale_params
from acvf_design.sixdof.trim import trim

angles = st.floats(-math.pi, math.pi, allow_nan=False)
metres = st.floats(-5000, 5000, allow_nan=False)


@given(angles)
def test_course_round_trip(chi):
    back = jsbsim_frame.course_from_ned(jsbsim_frame.course_to_ned(chi))
    assert abs(jsbsim_frame.wrap(back - chi)) < 1e-12


def test_course_directions():
    # +x is east (NED 90 deg), +y is north (NED 0 deg); CCW in the toolkit is clockwise in NED
    assert jsbsim_frame.course_to_ned(0.0) == pytest.approx(math.pi / 2)
    assert jsbsim_frame.course_to_ned(math.pi / 2) == pytest.approx(0.0)
    assert jsbsim_frame.course_to_ned(-math.pi / 2) == pytest.approx(math.pi)
    assert jsbsim_frame.xy_to_ne(3.0, 4.0) == (4.0, 3.0)
    assert jsbsim_frame.bank_from_roll(jsbsim_frame.roll_from_bank(0.3)) == 0.3


@settings(max_examples=60)
@given(metres, metres, st.floats(-1.0, 1.0), st.floats(-3.0, 3.0), st.floats(0.0, 3000.0))
def test_latlon_round_trip(x, y, lat0, lon0, h):
    radius = 6378137.0 + h
    lat, lon = jsbsim_frame.local_to_latlon(x, y, lat0, lon0, radius)
    bx, by = jsbsim_frame.latlon_to_local(lat, lon, lat0, lon0, radius)
    assert bx == pytest.approx(x, abs=1e-6)
    assert by == pytest.approx(y, abs=1e-6)


def test_latlon_needs_the_altitude():
    # 6 km north at 914 m: leaving the altitude out of the radius costs about 0.9 m
    lat, lon = jsbsim_frame.local_to_latlon(0.0, 6000.0, 0.0, 0.0, 6378137.0 + 914.0)
    _, y_wrong = jsbsim_frame.latlon_to_local(lat, lon, 0.0, 0.0, 6378137.0)
    assert 0.7 < 6000.0 - y_wrong < 1.0


@pytest.mark.parametrize("chi_deg,wind", [(90.0, (4.33, 2.5)), (-140.0, (0.0, -6.0))])
def test_trim_in_wind_holds_airspeed_and_sideslip(chi_deg, wind):
    fdm = open_fdm("J3Cub", 0.01)
    state = trim(fdm, 25.0, wind, math.radians(chi_deg), 300.0)
    assert state.wind == pytest.approx(wind, abs=0.01)
    speeds, betas, courses = [], [], []
    for _ in range(1000):  # 10 s with the trimmed controls held
        fdm.run()
        speeds.append(jsbsim_frame.ft_to_m(fdm["velocities/vtrue-fps"]))
        betas.append(fdm["aero/beta-deg"])
        vx, vy = jsbsim_frame.ne_to_xy(fdm["velocities/v-north-fps"], fdm["velocities/v-east-fps"])
        courses.append(math.atan2(vy, vx))
    assert max(abs(v - 25.0) for v in speeds) < 0.2
    assert max(abs(b) for b in betas) < 0.5
    assert abs(jsbsim_frame.wrap(courses[-1] - math.radians(chi_deg))) < math.radians(0.5)


def test_unknown_aircraft_is_a_user_error(tmp_path):
    with pytest.raises(ParameterError):
        open_fdm("no-such-plane")
    (tmp_path / "myplane").mkdir()
    with pytest.raises(ParameterError, match="myplane.xml"):
        open_fdm(str(tmp_path / "myplane"))


def test_settling_time_bands():
    t = np.linspace(0, 10, 101)
    e = 10.0 * np.exp(-t)
    assert settling_time(t, e, 2.0) == pytest.approx(math.log(5.0), abs=0.05)
    assert settling_time(t, np.full_like(t, 3.0), 2.0) is None


def test_scaling_for_dynamic_similarity():
    s = auto_scale(25.0)
    assert s == pytest.approx(6.25)
    sc = scenario("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), 25.0, scale="auto")
    assert sc.start[:2] == pytest.approx((-625.0, -125.0))
    assert sc.params["k"] == pytest.approx(0.12 / 6.25)
    assert sc.params["eta"] == pytest.approx(0.4)
    assert sc.params["eps"] == pytest.approx(1.0)
    # the scaled path is y = s f(x/s): same shape, scaled
    spec = sc.derivation.spec
    x = np.array([-300.0, 10.0, 400.0])
    assert spec.evaluate(x)["f"] == pytest.approx(6.25 * 10 * np.sin(0.05 * x / 6.25))
    scaled, _ = scale_params({"period": 10.0, "delta": 25.0}, {}, 4.0)
    assert scaled == {"period": 20.0, "delta": 100.0}


def test_generated_code_and_numpy_agree():
    runs = [
        fly("0*x", "proposed", (0.0, -40.0, 0.3), FlightSetup(duration=6.0, backend=b), {"k": 0.02, "eta": 0.4}, kinematic=False)
        for b in ("compiled", "numpy")
    ]
    a, b = (r.sixdof_history for r in runs)
    assert np.max(np.abs(a["e"] - b["e"])) < 1e-6
    assert np.max(np.abs(a["bank_cmd"] - b["bank_cmd"])) < 1e-8


@pytest.mark.slow
@pytest.mark.parametrize("aircraft", list(BUNDLED))
def test_straight_line_converges_on_each_airframe(aircraft):
    v = BUNDLED[aircraft].default_airspeed
    s = auto_scale(v)
    setup = FlightSetup(aircraft=aircraft, airspeed=v, duration=60.0)
    r = fly(
        "0*x", "proposed", (0.0, -20.0 * s, math.radians(60.0)), setup, {"k": 0.12 / s, "eta": 10 / v, "alpha": 10 / v}, kinematic=False
    )
    m = r.sixdof
    assert m.settling_time_2m_s is not None and m.settling_time_2m_s < 50.0
    assert m.rms_after_settling_m < 1.0
    assert m.altitude_excursion_m < 15.0


@pytest.mark.slow
def test_j3cub_tracks_the_scaled_table1_path():
    setup = FlightSetup(aircraft="J3Cub", airspeed=25.0, duration=60.0)
    r = fly("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.pi / 2), setup, scale="auto")
    six, kin = r.sixdof, r.kinematic
    assert kin.settling_time_2m_s is not None and six.settling_time_2m_s is not None
    assert six.settling_time_2m_s <= kin.settling_time_2m_s + 5.0
    assert six.rms_after_settling_m < 1.0
    payload = json.dumps(r.to_dict(), allow_nan=False)
    assert '"sixdof"' in payload and '"kinematic"' in payload


def test_sec6_multirotor_follows_the_reference():
    from acvf_design.sixdof.multirotor import Multirotor, simulate_multirotor

    fast = simulate_multirotor(duration=12.0, vehicle=Multirotor(bandwidth=4.0))
    slow = simulate_multirotor(duration=12.0, vehicle=Multirotor(bandwidth=1.0))
    assert fast.tracking_rms_m < slow.tracking_rms_m  # a lower bandwidth lags the reference more
    assert fast.tracking_max_m < 0.1


def test_carry_over_is_computed_from_the_rows():
    from acvf_design.studies.sixdof import carry_over

    def row(law, k2, s2, k_rms=0.1, s_rms=0.5):
        return {
            "law": law,
            "kinematic_settling_time_2m_s": k2,
            "sixdof_settling_time_2m_s": s2,
            "kinematic_rms_final_third_m": k_rms,
            "sixdof_rms_final_third_m": s_rms,
        }

    rows = [row("a", 10.0, 12.0), row("b", 20.0, 19.0), row("c", 30.0, 40.0), row("d", 15.0, None)]
    out = carry_over(rows)
    assert out["settled_both"] == ["a", "b", "c"]
    assert out["settled_kinematic_only"] == ["d"]
    assert out["spearman_settling"] == pytest.approx(1.0)
    assert out["fastest_kinematic"] == out["fastest_sixdof"] == "a"
    assert out["settling_delay_s"] == {"min": pytest.approx(-1.0), "max": pytest.approx(10.0)}
    assert "3 of 4 laws" in out["statement"] and "d settle kinematically but not on the airframe" in out["statement"]


def test_cli_refuses_bad_input_in_one_line(tmp_path, capsys):
    from acvf_design.commands.cli import main
    from acvf_design.commands.fly import read_gains

    assert main(["fly", "--wind", "30,0", "--airspeed", "25"]) == 2  # the start's 90 deg course: a cross wind above the airspeed
    assert main(["fly", "--turbulence", "stormy"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("acvf: error:") for line in err)
    flat = tmp_path / "g.json"
    flat.write_text(json.dumps({"gains": {"k": 0.05, "eta": 0.5}}))
    assert read_gains(flat, "proposed") == {"k": 0.05, "eta": 0.5}
    per_law = tmp_path / "h.json"
    per_law.write_text(json.dumps({"gains": {"nelson": {"k": 0.02}, "proposed": {"eps": 0.3}}}))
    assert read_gains(per_law, "proposed") == {"eps": 0.3}
    (tmp_path / "bad.json").write_text("[1, 2]")
    with pytest.raises(ParameterError):
        read_gains(tmp_path / "bad.json", "proposed")


def test_a_wind_above_the_airspeed_is_flown_on_the_airframe_and_by_both_models(capsys):
    """At 1.2 v_a the kinematic and identified models fly the heading form, the airframe flies the wind itself."""
    from acvf_design.commands.cli import main

    assert main(["fly", "--wind", "30,0", "--airspeed", "25", "--start=-100,-20,0", "--scale", "auto", "--duration", "30", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    six, pred, kin = out["sixdof"], out["predicted"], out["kinematic"]
    assert all(m["peak_bank_deg"] <= 30.0 + 3.0 for m in (six, pred, kin))
    # blown downwind by more than the airspeed, the three stay within a few metres of each other's error
    assert abs(pred["max_final_third_m"] - six["max_final_third_m"]) < 0.25 * six["max_final_third_m"]
