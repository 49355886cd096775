"""The paper's Table I proposed row is reproduced by the default simulation and by the documented command."""

import json
import math
import subprocess
import sys

from acvf_design.sim.model import Model
from acvf_design.sim.simulate import simulate


def test_table1_proposed_row_reproduces():
    result = simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, math.radians(90.0)), Model.from_degrees(10, 5, 30), duration=15.0)
    assert result.metrics.settled
    assert abs(result.metrics.settling_time_s - 4.24) <= 0.01
    assert abs(result.metrics.control_effort - 342.5) / 342.5 <= 0.01


def test_the_documented_simulate_command_reproduces_table1():
    args = ["simulate", "--path", "10*sin(0.05*x)", "--start", "-100", "-20", "90", "--airspeed", "10", "--wind", "5", "30"]
    args += ["--param", "k=0.12", "--param", "eta=1", "--param", "eps=1", "--duration", "15", "--json"]
    done = subprocess.run([sys.executable, "-m", "acvf_design.commands.cli", *args], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    payload = json.loads(done.stdout)
    for key in ("settling_time_s", "control_effort", "final_error_m", "peak_accel"):
        assert key in payload
    assert abs(payload["settling_time_s"] - 4.24) <= 0.01
    assert abs(payload["control_effort"] - 342.5) <= 0.01 * 342.5
