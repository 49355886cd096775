"""The paper's Table I proposed row is reproduced by the default simulation."""

import math

from acvf_design.model import Model
from acvf_design.simulate import simulate


def test_table1_proposed_row_reproduces():
    result = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.radians(90.0)), Model.from_degrees(10, 5, 30), duration=15.0)
    assert result.metrics.settled
    assert abs(result.metrics.settling_time_s - 4.24) <= 0.01
    assert abs(result.metrics.control_effort - 342.5) / 342.5 <= 0.01
