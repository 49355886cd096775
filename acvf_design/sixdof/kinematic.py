"""The kinematic run beside a 6-DoF flight: every step of the bank-limited model, on the compiled kernel where it can.

The single-run simulator (:func:`acvf_design.sim.simulate.simulate`) steps in Python; the compiled batched
kernel (:mod:`acvf_design.sim.batch`) flies the same RK4 closed loop and, asked to stop at every step
(``record_at``), gives every state ``(x, y, chi)`` to ~1e-12. The recorded terms (e, the bank φ as the
step's RK4 average, the saturation flag) are then evaluated at those states by one vectorised RK4 step of
:class:`~acvf_design.sim.loop.ClosedLoop`, as the simulator evaluates them, and at the last state by the
right-hand side itself. Where the kernel cannot fly the run exactly so (no compiler, a stateful law, a roll
lag, a path with undefined regions in reach, a run that fails) the simulator flies it and raises what it
always raised.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from acvf_design.codegen.c_kernel.compiler import CompilerUnavailable
from acvf_design.laws.derive import Derivation
from acvf_design.sim.batch import batch_kernel, check_model_supported
from acvf_design.sim.closed_loop import A_MAX, AIRSPEED, BANK_LIMIT, WIND_X, WIND_Y, Unsupported, check_supported
from acvf_design.sim.limits import check_steps, reach_regions
from acvf_design.sim.loop import SATURATION_KEY, ClosedLoop, check_start, check_timing
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import simulate

#: The histories of a kinematic run: time, position, course, error, bank flown (rad) and where it was clipped.
KINEMATIC_KEYS = ("t", "x", "y", "chi", "e", "bank", "saturated")


def kinematic_history(
    derivation: Derivation, start: tuple[float, float, float], model: Model, params: Mapping[str, float], duration: float, dt: float
) -> dict[str, np.ndarray]:
    """Every step of the run of ``derivation`` from ``start`` (:data:`KINEMATIC_KEYS`), as the single-run simulator records it.

    ``duration`` is a whole number of steps of ``dt``; ``saturated`` is boolean. Raises what
    :func:`~acvf_design.sim.simulate.simulate` raises for the same run.
    """
    history = _on_kernel(derivation, start, model, params, duration, dt)
    if history is None:
        h = simulate(derivation, start=start, model=model, params=params, duration=duration, dt=dt).history
        history = {"t": h["t"], "x": h["x"], "y": h["y"], "chi": h["chi"], "e": h["e"], "bank": h["phi"], "saturated": h[SATURATION_KEY]}
    history["saturated"] = np.asarray(history["saturated"]) > 0.5
    return history


def _on_kernel(
    derivation: Derivation, start: tuple[float, float, float], model: Model, params: Mapping[str, float], duration: float, dt: float
) -> dict[str, np.ndarray] | None:
    """The history from the compiled kernel, or ``None`` where it cannot fly the run as the simulator would."""
    x0, y0, chi0 = check_start(derivation, start)
    duration_s, n_steps = check_timing(duration, dt, derivation)
    check_steps(n_steps, dt)  # the simulator's limit, so a run refused there is refused here too
    try:
        check_supported(derivation)
        loop = ClosedLoop(derivation, model, dict(params))
        check_model_supported(loop)
        if reach_regions(derivation.spec, [x0], model.airspeed + model.wind_speed, duration_s):
            return None
        kernel = batch_kernel(derivation, limited=model.a_max is not None, bank_limited=model.bank_limit is not None)
    except (Unsupported, CompilerUnavailable):
        return None
    values: dict[str, Any] = dict(loop.params)
    values[WIND_X.name], values[WIND_Y.name], values[AIRSPEED.name] = loop.wind_x, loop.wind_y, loop.airspeed
    if model.a_max is not None:
        values[A_MAX.name] = model.a_max
    if model.bank_limit is not None:
        values[BANK_LIMIT.name] = model.bank_limit
    out = kernel.run(np.array([[x0, y0, chi0]]), values, n_steps, dt, threads=1, record_at=np.arange(n_steps + 1))
    if out["alive"][0] == 0.0 or out.recorded is None:
        return None
    states = out.recorded[:, 0, :]
    x, y, chi, effort = (states[:, k].copy() for k in range(4))
    _, stepped = loop.step((x[:-1], y[:-1], chi[:-1], effort[:-1]), dt)  # the terms the simulator records at each stepped state
    _, last = loop.rhs(x[-1:], y[-1:], chi[-1:])  # and at the final one

    def column(key: str) -> np.ndarray:
        parts = (
            np.broadcast_to(np.asarray(stepped[key], dtype=float), (n_steps,)),
            np.broadcast_to(np.asarray(last[key], dtype=float), (1,)),
        )
        return np.concatenate(parts)

    history = {"t": np.arange(n_steps + 1) * dt, "x": x, "y": y, "chi": chi, "e": column("e"), "bank": column("phi")}
    history["saturated"] = column(SATURATION_KEY)
    if not all(np.all(np.isfinite(history[key])) for key in ("x", "y", "e", "bank")):
        return None
    return history


__all__ = ["KINEMATIC_KEYS", "kinematic_history"]
