"""Per-law Monte Carlo: the same starts for every law and wind, the failure classes, strict JSON and the figure."""

import json
import math

import numpy as np
import pytest

from acvf_design.analysis.montecarlo import classify_samples, monte_carlo_laws
from acvf_design.errors import ParameterError
from acvf_design.sim.model import Model

PATH = "10*sin(0.05*x)"
BOX = {"x": (-100.0, 100.0), "e": (-40.0, 40.0), "chi": (-math.pi, math.pi)}


def test_classes_are_read_from_the_tail_of_the_error():
    t = np.linspace(0.0, 10.0, 12)
    assert classify_samples(2.0 * np.sin(2.1 * t), 0.2) == "limit cycle"
    assert classify_samples(np.full(12, 1.5), 0.2) == "steady offset"
    assert classify_samples(0.5 * np.exp(0.4 * t), 0.2) == "diverging"
    assert classify_samples(3.0 * np.exp(-0.5 * t) + 0.3, 0.2) == "converging"


def test_every_law_flies_the_same_starts_and_slow_starts_are_told_apart():
    winds = [(0.0, 0.0), (8.0, math.pi)]
    mc = monte_carlo_laws(PATH, ["proposed", "gvf"], Model(10.0, 0.0, 0.0), winds, BOX, n=6, duration=6.0, dt=5e-3, seed=7, extend=4.0)
    assert mc.starts.shape == (6, 3) and len(mc.runs) == 4
    assert all(r.settling_times.shape == (6,) for r in mc.runs)
    headwind = mc.run("proposed", 1)
    calm = mc.run("proposed", 0)
    # 8 m/s against the direction of travel leaves 2 m/s along the path: fewer starts settle in time
    assert np.sum(headwind.settled) <= np.sum(calm.settled)
    assert np.allclose(mc.along_speed[1], 2.0, atol=0.6) and np.allclose(mc.along_speed[0], 10.0)
    for r in mc.runs:
        for j, cls in enumerate(r.classes):
            assert (cls is None) == bool(r.settled[j])
            if cls == "slow":
                assert mc.duration < r.extended_times[j] <= 4.0 * mc.duration
    payload = mc.to_dict()
    json.dumps(payload, allow_nan=False)
    assert {run["law"] for run in payload["runs"]} == {"proposed", "gvf"}
    assert all(sum(run["classes"].values()) == run["unsettled"] for run in payload["runs"])
    fig = mc.plot()
    assert len([a for a in fig.axes if a.get_visible()]) == 2
    import matplotlib.pyplot as plt

    plt.close(fig)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"path": "implicit: x**2 + y**2 - 2500"},
        {"winds": [(12.0, 0.0)]},
        {"winds": []},
        {"n": 0},
    ],
)
def test_bad_requests_are_one_line_errors(kwargs):
    args = {"path": PATH, "laws": ["proposed"], "model": Model(10.0, 0.0, 0.0), "winds": [(0.0, 0.0)], "box": BOX, "n": 2, "duration": 1.0}
    args.update(kwargs)
    with pytest.raises(ParameterError):
        monte_carlo_laws(**args)


def test_chained_tail_samples_equal_runs_from_the_start_to_each_time():
    from acvf_design.analysis.montecarlo import TAIL_SAMPLES, _tail_samples
    from acvf_design.analysis.tune.objective import batch_backend, run_batch
    from acvf_design.laws.derive import derive

    derivation = derive(PATH, "proposed")
    backend = batch_backend(derivation)
    model = Model(10.0, 0.0, 0.0, bank_limit=math.radians(45.0))
    starts = np.array([[-50.0, 30.0, 2.0], [10.0, -35.0, -2.5], [60.0, 0.0, 3.0]])
    wind = (np.array([0.0, 8.0, -8.0]), np.zeros(3))
    dt, horizon = 5e-3, 6.0
    got = _tail_samples(derivation, backend, starts, model, {}, wind, horizon, dt)
    steps = int(round(horizon / dt))
    ends = np.unique(np.round(np.linspace(2 * steps // 3, steps, TAIL_SAMPLES)).astype(int))
    direct = [run_batch(derivation, backend, starts=starts, model=model, params={}, duration=end * dt, dt=dt, wind=wind) for end in ends]
    expected = np.array([[m.final_error_m for m in batch.metrics] for batch in direct]).T
    assert got.shape == expected.shape == (3, ends.size)
    assert np.allclose(got, expected, rtol=0.0, atol=1e-9)
