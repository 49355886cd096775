"""The paper's flight experiment (Sec. VI): a multirotor follows the position references the law generates.

The paper flew a quadrotor that tracked waypoints produced by the guidance law on y = 0.8 sin(πx) at
0.3 m/s from (−1, −1) m, course 0°, at constant altitude, and compared the reference trajectory with the
tracked one (its Fig. 6). Here the reference is the kinematic closed loop of the law (the generated NumPy
code through :func:`acvf_design.sim.simulate.simulate`) and the multirotor is a **reduced-order closed-loop
model**: each horizontal axis and the altitude follow their reference as the second-order system

    p̈ = ω_n² (p_ref − p) + 2 ζ ω_n (ṗ_ref − ṗ),  |p̈| ≤ a_max,

(position bandwidth ω_n, damping ζ: what a cascaded multirotor position controller looks like from outside),
and the yaw follows the reference course through a first-order lag τ_ψ. The bandwidth is stated in the
result, so a reader can see what it takes: a slower vehicle lags the reference by about 2ζ/ω_n seconds.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from acvf_design.errors import ParameterError
from acvf_design.paths import parse_path
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import simulate

#: The Sec. VI scenario: the path, the speed (m/s), the start (m, m, rad) and the altitude (m).
SEC6_PATH = "0.8*sin(pi*x)"
SEC6_SPEED = 0.3
SEC6_START = (-1.0, -1.0, 0.0)
SEC6_ALTITUDE = 1.0
#: Gains chosen here for the 1 m scale of the experiment (the approach takes about one period of the path).
SEC6_PARAMS = {"k": 3.0, "eta": 1.0, "eps": 1.0}


@dataclass(frozen=True)
class Multirotor:
    """The reduced-order closed-loop multirotor (SI units).

    Attributes
    ----------
    bandwidth
        Position-loop natural frequency ω_n, rad/s.
    damping
        Position-loop damping ζ.
    yaw_tau
        Yaw time constant τ_ψ, s.
    a_max
        Acceleration limit per axis, m/s².

    Raises
    ------
    ParameterError
        For a value that is not positive and finite.

    Examples
    --------
    >>> vehicle = Multirotor(bandwidth=3.0)
    >>> vehicle.damping, round(vehicle.to_dict()["bandwidth_hz"], 4)
    (0.8, 0.4775)
    >>> Multirotor(yaw_tau=0.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: multirotor yaw_tau must be positive, got 0.0
    """

    bandwidth: float = 2.0
    damping: float = 0.8
    yaw_tau: float = 0.5
    a_max: float = 3.0

    def __post_init__(self) -> None:
        for name in ("bandwidth", "damping", "yaw_tau", "a_max"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"multirotor {name} must be positive, got {value!r}")

    def to_dict(self) -> dict[str, float]:
        """Plain JSON-ready dict (with the -3 dB bandwidth in Hz, approximately ω_n / 2π)."""
        return {**asdict(self), "bandwidth_hz": self.bandwidth / (2 * math.pi)}


@dataclass
class MultirotorResult:
    """The Fig. 6 comparison: the law's reference trajectory and the multirotor's tracked one.

    Attributes
    ----------
    path, law, params
        The path, the law and its parameters.
    vehicle
        The :class:`Multirotor` flown.
    history
        Arrays ``t, x_ref, y_ref, z_ref, yaw_ref, x, y, z, yaw, e_ref, e`` (m, rad; ``e`` the path error of
        the tracked trajectory, ``e_ref`` of the reference).
    tracking_rms_m, tracking_max_m
        RMS and largest distance between the tracked and the reference position.
    path_rms_after_m
        RMS path error |e| of the tracked trajectory over the second half of the run.
    reference_path_rms_after_m
        The same for the reference trajectory.
    yaw_rms_deg
        RMS yaw error (tracked − reference), degrees.
    spec
        The parsed path (drawn by :meth:`plot`), or ``None``.

    Examples
    --------
    >>> result = MultirotorResult("0.8*sin(pi*x)", "proposed", {"k": 3.0}, Multirotor(), {}, tracking_rms_m=0.05)
    >>> result
    MultirotorResult(proposed on y = 0.8*sin(pi*x): tracking RMS 0.050 m, bandwidth 2 rad/s)
    >>> result.to_dict()["vehicle"]["bandwidth"]
    2.0
    """

    path: str
    law: str
    params: dict[str, float]
    vehicle: Multirotor
    history: dict[str, np.ndarray] = field(repr=False)
    tracking_rms_m: float = 0.0
    tracking_max_m: float = 0.0
    path_rms_after_m: float = 0.0
    reference_path_rms_after_m: float = 0.0
    yaw_rms_deg: float = 0.0
    spec: Any = field(default=None, repr=False)

    def __repr__(self) -> str:
        return (
            f"MultirotorResult({self.law} on y = {self.path}: tracking RMS {self.tracking_rms_m:.3f} m, "
            f"bandwidth {self.vehicle.bandwidth:g} rad/s)"
        )

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON-ready dict of the metrics and the setting (no histories)."""
        return {
            "path": self.path,
            "law": self.law,
            "params": self.params,
            "vehicle": self.vehicle.to_dict(),
            "tracking_rms_m": self.tracking_rms_m,
            "tracking_max_m": self.tracking_max_m,
            "path_rms_after_m": self.path_rms_after_m,
            "reference_path_rms_after_m": self.reference_path_rms_after_m,
            "yaw_rms_deg": self.yaw_rms_deg,
        }

    def plot(self, ax: Any = None) -> Any:
        """Fig. 6: the track (path, reference, tracked) and x, y, z and yaw vs time.

        Parameters
        ----------
        ax
            Five matplotlib axes to draw on, or ``None`` for a new figure.

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn on.
        """
        if ax is None:
            import matplotlib.pyplot as plt

            fig = plt.figure(figsize=(13, 6), constrained_layout=True)
            grid = fig.add_gridspec(4, 2, width_ratios=(1.3, 1))
            axes = [fig.add_subplot(grid[:, 0])] + [fig.add_subplot(grid[i, 1]) for i in range(4)]
        else:
            axes = list(ax)
            fig = axes[0].figure
        h = self.history
        track = axes[0]
        xs = np.linspace(float(h["x"].min()) - 0.1, float(h["x"].max()) + 0.1, 400)
        if self.spec is not None:
            track.plot(xs, self.spec.evaluate(xs)["f"], "k--", lw=1.0, label=f"path y = {self.path}")
        track.plot(h["x_ref"], h["y_ref"], color="tab:blue", lw=1.4, label="reference (law)")
        track.plot(h["x"], h["y"], color="tab:red", lw=1.2, label="tracked (multirotor)")
        track.set(xlabel="x (m)", ylabel="y (m)", title=f"{self.law}: reference vs tracked, ω_n = {self.vehicle.bandwidth:g} rad/s")
        track.set_aspect("equal", adjustable="datalim")
        track.legend(fontsize=8)
        for axis, key, label in zip(axes[1:], ("x", "y", "z", "yaw"), ("x (m)", "y (m)", "z (m)", "yaw (deg)"), strict=True):
            ref, got = h[f"{key}_ref"], h[key]
            if key == "yaw":
                ref, got = np.degrees(ref), np.degrees(got)
            axis.plot(h["t"], ref, color="tab:blue", lw=1.2, label="reference")
            axis.plot(h["t"], got, color="tab:red", lw=1.0, label="tracked")
            axis.set_ylabel(label)
        axes[-1].set_xlabel("t (s)")
        axes[1].legend(fontsize=8)
        return fig


def track_reference(ref: dict[str, np.ndarray], vehicle: Multirotor, start: tuple[float, float, float, float]) -> dict[str, np.ndarray]:
    """Integrate the multirotor (semi-implicit Euler at the reference's step) from ``start``.

    Parameters
    ----------
    ref
        The reference: ``t`` (uniform steps), ``x_ref``, ``y_ref``, ``z_ref`` (m) and ``yaw_ref`` (rad).
    vehicle
        The multirotor.
    start
        ``(x, y, z, yaw)``: m, m, m, rad.

    Returns
    -------
    dict of numpy.ndarray
        ``x``, ``y``, ``z`` and ``yaw`` at the reference's times.

    Examples
    --------
    >>> t = np.arange(501) * 0.01
    >>> hold = {"t": t, "x_ref": np.ones(t.size), "y_ref": np.zeros(t.size), "z_ref": np.ones(t.size), "yaw_ref": np.zeros(t.size)}
    >>> out = track_reference(hold, Multirotor(), (0.0, 0.0, 1.0, 0.5))  # a 1 m step in x, a 0.5 rad yaw error
    >>> float(out["x"][0]), round(float(out["x"][-1]), 3), round(float(out["yaw"][-1]), 4)
    (0.0, 1.0, 0.0)
    """
    t = ref["t"]
    dt = float(t[1] - t[0])
    wn, zeta, amax = vehicle.bandwidth, vehicle.damping, vehicle.a_max
    keys = ("x", "y", "z")
    pos = np.array(start[:3], dtype=float)
    vel = np.zeros(3)
    yaw = float(start[3])
    out = {key: np.empty(t.size) for key in (*keys, "yaw")}
    p_ref = np.stack([ref[f"{k}_ref"] for k in keys], axis=1)
    v_ref = np.gradient(p_ref, dt, axis=0)
    for i in range(t.size):
        for j, key in enumerate(keys):
            out[key][i] = pos[j]
        out["yaw"][i] = yaw
        acc = wn**2 * (p_ref[i] - pos) + 2 * zeta * wn * (v_ref[i] - vel)
        acc = np.clip(acc, -amax, amax)
        vel = vel + acc * dt
        pos = pos + vel * dt
        yaw_err = math.atan2(math.sin(ref["yaw_ref"][i] - yaw), math.cos(ref["yaw_ref"][i] - yaw))
        yaw += yaw_err * dt / vehicle.yaw_tau
    return out


def simulate_multirotor(
    law: str = "proposed",
    vehicle: Multirotor | None = None,
    params: dict[str, float] | None = None,
    duration: float = 30.0,
    dt: float = 0.01,
) -> MultirotorResult:
    """The Sec. VI scenario: the law's reference on y = 0.8 sin(πx) at 0.3 m/s, tracked by ``vehicle``.

    Parameters
    ----------
    law
        A registered law's name.
    vehicle
        The multirotor; ``None`` for :class:`Multirotor`'s defaults.
    params
        Law parameters (those the law does not take are ignored); ``None`` for :data:`SEC6_PARAMS`.
    duration
        Run time, s.
    dt
        Step of the reference run and of the multirotor's integration, s.

    Returns
    -------
    MultirotorResult
        The reference and tracked trajectories and how far apart they are.

    Examples
    --------
    >>> result = simulate_multirotor("proposed", duration=2.0)
    >>> result.history["t"].size, result.tracking_rms_m < 0.2
    (201, True)
    """
    vehicle = vehicle or Multirotor()
    spec = parse_path(SEC6_PATH)
    given = dict(SEC6_PARAMS if params is None else params)
    from acvf_design.laws import get_law

    law_obj = get_law(law)
    names = {p.name for p in law_obj.params}
    given = {key: value for key, value in given.items() if key in names}
    model = Model(airspeed=SEC6_SPEED, wind_speed=0.0, wind_direction=0.0)
    ref_run = simulate(spec, law_obj, SEC6_START, model, given, duration=duration, dt=dt)
    h = ref_run.history
    ref = {
        "t": h["t"],
        "x_ref": h["x"],
        "y_ref": h["y"],
        "z_ref": np.full(h["t"].size, SEC6_ALTITUDE),
        "yaw_ref": np.unwrap(h["chi"]),
    }
    tracked = track_reference(ref, vehicle, (SEC6_START[0], SEC6_START[1], SEC6_ALTITUDE, SEC6_START[2]))
    tracked["yaw"] = np.unwrap(tracked["yaw"])
    e = spec.evaluate(tracked["x"])["f"] - tracked["y"]
    history = {**ref, **tracked, "e_ref": h["e"], "e": np.asarray(e, dtype=float)}
    dist = np.hypot(tracked["x"] - ref["x_ref"], tracked["y"] - ref["y_ref"])
    half = h["t"] >= duration / 2
    yaw_err = np.angle(np.exp(1j * (tracked["yaw"] - ref["yaw_ref"])))
    return MultirotorResult(
        path=spec.text,
        law=law_obj.name,
        params={k: float(v) for k, v in ref_run.params.items()},
        vehicle=vehicle,
        history=history,
        tracking_rms_m=float(np.sqrt(np.mean(dist**2))),
        tracking_max_m=float(np.max(dist)),
        path_rms_after_m=float(np.sqrt(np.mean(history["e"][half] ** 2))),
        reference_path_rms_after_m=float(np.sqrt(np.mean(h["e"][half] ** 2))),
        yaw_rms_deg=math.degrees(float(np.sqrt(np.mean(yaw_err**2)))),
        spec=spec,
    )


__all__ = ["Multirotor", "MultirotorResult", "simulate_multirotor", "track_reference"]
