"""Metrics on constructed histories whose answers are known in closed form."""

import math

import numpy as np
import pytest

from acvf_design.sim.metrics import SETTLING_BAND, MetricTracker, metrics_from_history


def test_settling_time_of_an_exponential_is_the_band_crossing():
    t = np.linspace(0.0, 10.0, 10001)
    e = 10.0 * np.exp(-t)
    m = metrics_from_history(t, e, np.zeros_like(t), 0.0)
    assert m.settled
    # |e| = 0.2 at t = ln(50); linear interpolation between 1 ms samples is exact to ~1e-7 s.
    assert m.settling_time_s == pytest.approx(math.log(50.0), abs=1e-6)
    assert m.final_error_m == pytest.approx(10.0 * math.exp(-10.0))
    assert m.duration_s == pytest.approx(10.0)


def test_settling_time_is_the_last_entry_not_the_first():
    t = np.linspace(0.0, 10.0, 1001)
    e = np.where(t < 2.0, 1.0 - 0.5 * t, 0.0)  # enters the band at t = 1.6 ...
    e = np.where((t > 4.0) & (t < 5.0), 0.5, e)  # ... leaves it again between 4 and 5 s ...
    m = metrics_from_history(t, e, np.zeros_like(t), 0.0)
    assert m.settled
    # ... and is back in the band from t = 5.0 (the last outside sample is at 4.99).
    assert 4.99 <= m.settling_time_s <= 5.0


def test_a_run_ending_outside_the_band_did_not_settle():
    t = np.linspace(0.0, 5.0, 501)
    e = 0.1 + 0.05 * t  # inside first, outside from t = 2 s to the end
    m = metrics_from_history(t, e, np.zeros_like(t), 0.0)
    assert m.settled is False
    assert m.settling_time_s is None
    assert m.rms_error_after_settling_m is None
    assert m.to_dict()["settling_time_s"] is None


def test_a_run_that_never_leaves_the_band_settles_at_the_start():
    t = np.linspace(0.0, 1.0, 101)
    m = metrics_from_history(t, 0.1 * np.cos(t), np.zeros_like(t), 0.0)
    assert m.settled and m.settling_time_s == 0.0


def test_overshoot_is_the_excursion_past_the_path():
    t = np.linspace(0.0, 20.0, 20001)
    e = 5.0 * np.exp(-0.5 * t) * np.cos(t)  # starts at +5, first undershoot at t = pi - atan(0.5)... negative lobe
    m = metrics_from_history(t, e, np.zeros_like(t), 0.0)
    t_min = math.pi - math.atan(0.5)  # d/dt (e^{-t/2} cos t) = 0 -> tan t = -1/2 in (pi/2, pi)
    expected = -5.0 * math.exp(-0.5 * t_min) * math.cos(t_min)
    assert m.overshoot_m == pytest.approx(expected, rel=1e-6)
    monotone = metrics_from_history(t, 5.0 * np.exp(-t), np.zeros_like(t), 0.0)
    assert monotone.overshoot_m == 0.0


def test_peak_and_rms_after_settling():
    t = np.linspace(0.0, 4.0, 4001)
    e = np.where(t < 1.0, 1.0, 0.1)  # leaves the band for the last time at t = 0.999, then 0.1 m
    a_u = np.sin(3.0 * t) * 7.0
    m = metrics_from_history(t, e, a_u, 12.5)
    assert m.peak_accel == pytest.approx(7.0, abs=1e-5)
    assert m.rms_error_after_settling_m == pytest.approx(0.1)
    assert m.control_effort == 12.5


@pytest.mark.parametrize("block", [1, 7, 250, 4001])
def test_block_updates_equal_one_pass(block):
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 4.0, 4001)
    cases = np.stack([3.0 * np.exp(-t) * np.cos(2 * t), -2.0 * np.exp(-0.7 * t), 0.3 + 0.0 * t, 0.1 * np.sin(t)], axis=1)
    a_u = rng.normal(size=cases.shape)
    tracker = MetricTracker(cases.shape[1], SETTLING_BAND)
    for start in range(0, t.size, block):
        tracker.update_block(t[start : start + block], cases[start : start + block], a_u[start : start + block])
    batched = tracker.results(np.arange(cases.shape[1], dtype=float))
    for j in range(cases.shape[1]):
        single = metrics_from_history(t, cases[:, j], a_u[:, j], float(j)).to_dict()
        got = batched[j].to_dict()
        assert got["settled"] == single["settled"]
        for key, value in single.items():
            assert got[key] == (pytest.approx(value, rel=1e-12, abs=1e-15) if isinstance(value, float) else value), key


def test_bank_metrics_from_history_in_degrees_and_fractions():
    t = np.linspace(0.0, 1.0, 11)
    phi = np.radians(np.r_[np.linspace(0.0, 40.0, 6), np.full(5, -45.0)])
    saturated = (np.abs(phi) >= np.radians(45.0) - 1e-12).astype(float)
    m = metrics_from_history(t, np.zeros_like(t), np.zeros_like(t), 0.0, phi=phi, saturated=saturated)
    assert m.peak_bank_deg == pytest.approx(45.0)
    assert m.bank_saturation_fraction == pytest.approx(5 / 11)
    assert m.to_dict()["peak_bank_deg"] == pytest.approx(45.0)
    assert metrics_from_history(t, np.zeros_like(t), np.zeros_like(t), 0.0).peak_bank_deg is None
