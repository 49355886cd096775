"""What a flight on an airframe gives: the metrics of each run and :class:`FlightResult`, with its figure.

The paper's ±0.2 m band is too fine for a 6-DoF airframe (one slow excursion of a few decimetres pushes it
past the horizon), so a run is judged by its settling to **±2 m** and **±5 m**, the RMS and largest |e| after
it settled to ±2 m, and the bank it needed. A band the run ends outside was not settled into: ``None``,
never a number.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from acvf_design.fileio import jsonable

#: The settling bands, metres.
BANDS = (2.0, 5.0)


def settling_time(t: np.ndarray, e: np.ndarray, band: float) -> float | None:
    """The first time after which ``|e| <= band`` to the end (interpolated), or ``None`` if the last sample is outside.

    Parameters
    ----------
    t, e
        Times (s) and path errors (m) of a run.
    band
        The half-width of the band, m.

    Returns
    -------
    float or None
        The settling time, s.

    Examples
    --------
    >>> settling_time(np.array([0.0, 1.0, 2.0]), np.array([6.0, 3.0, 1.0]), 2.0)
    1.5
    """
    outside = np.abs(e) > band
    if outside[-1]:
        return None
    if not outside.any():
        return float(t[0])
    i = int(np.flatnonzero(outside)[-1])  # last sample outside; i + 1 is inside
    a, b = abs(e[i]), abs(e[i + 1])
    frac = (a - band) / (a - b) if a != b else 1.0
    return float(t[i] + frac * (t[i + 1] - t[i]))


@dataclass(frozen=True)
class RunMetrics:
    """The metrics of one run (s, m, deg, m/s); ``None`` where a value does not exist.

    Attributes
    ----------
    settling_time_2m_s, settling_time_5m_s
        First time after which |e| stays within 2 m / 5 m to the end.
    rms_after_settling_m, max_after_settling_m
        RMS and largest |e| after settling to ±2 m.
    bank_saturation_fraction
        Fraction of the run with the bank command at the limit (kinematic: the bank the law asks for beyond it).
    peak_bank_deg
        Largest |bank| flown (kinematic: the bank of a coordinated turn at the course rate flown).
    final_error_m
        |e| at the end.
    rms_final_third_m, max_final_third_m
        RMS and largest |e| over the last third of the run, settled or not (the steady error; the largest |e|
        after settling to ±2 m is at most 2 m by construction, this one is not).
    altitude_excursion_m, airspeed_excursion_mps, peak_sideslip_deg
        6-DoF only: the largest departure from the trimmed altitude and airspeed, and the largest |β|.

    Examples
    --------
    >>> m = RunMetrics(12.5, 8.0, 0.4, 1.1, 0.05, 28.0, 0.3)
    >>> m.to_dict()["settling_time_2m_s"], m.altitude_excursion_m
    (12.5, None)
    """

    settling_time_2m_s: float | None
    settling_time_5m_s: float | None
    rms_after_settling_m: float | None
    max_after_settling_m: float | None
    bank_saturation_fraction: float
    peak_bank_deg: float
    final_error_m: float
    rms_final_third_m: float = 0.0
    max_final_third_m: float = 0.0
    altitude_excursion_m: float | None = None
    airspeed_excursion_mps: float | None = None
    peak_sideslip_deg: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict."""
        return asdict(self)


def run_metrics(
    t: np.ndarray,
    e: np.ndarray,
    bank: np.ndarray,
    saturated: np.ndarray,
    altitude: np.ndarray | None = None,
    airspeed: np.ndarray | None = None,
    beta: np.ndarray | None = None,
    targets: tuple[float, float] | None = None,
) -> RunMetrics:
    """The :class:`RunMetrics` of one run from its histories.

    Parameters
    ----------
    t, e
        Times (s) and path errors (m).
    bank
        Bank flown, rad.
    saturated
        Whether the bank command was at the limit, per sample.
    altitude, airspeed, beta
        6-DoF only: altitude (m), airspeed (m/s) and sideslip (rad); ``None`` for a kinematic run.
    targets
        6-DoF only: the trimmed altitude (m) and airspeed (m/s) the excursions are measured from.

    Returns
    -------
    RunMetrics
        Settling to ±2 m and ±5 m, the error after settling and over the last third, the bank, and (6-DoF)
        the excursions.

    Examples
    --------
    >>> t = np.linspace(0.0, 4.0, 5)
    >>> m = run_metrics(t, np.array([6.0, 3.0, 1.0, 0.5, 0.0]), np.zeros(5), np.zeros(5, bool))
    >>> m.settling_time_2m_s, m.settling_time_5m_s, m.final_error_m
    (1.5, 0.3333333333333333, 0.0)
    """
    t, e = np.asarray(t, float), np.asarray(e, float)
    s2, s5 = (settling_time(t, e, band) for band in BANDS)
    rms = peak = None
    if s2 is not None:
        after = np.abs(e[t >= s2])
        if after.size:
            rms, peak = float(np.sqrt(np.mean(after**2))), float(np.max(after))
    tail = e[t >= t[0] + (t[-1] - t[0]) * 2.0 / 3.0]
    extra: dict[str, float] = {}
    if altitude is not None and targets is not None:
        extra["altitude_excursion_m"] = float(np.max(np.abs(np.asarray(altitude) - targets[0])))
    if airspeed is not None and targets is not None:
        extra["airspeed_excursion_mps"] = float(np.max(np.abs(np.asarray(airspeed) - targets[1])))
    if beta is not None:
        extra["peak_sideslip_deg"] = math.degrees(float(np.max(np.abs(beta))))
    return RunMetrics(
        settling_time_2m_s=s2,
        settling_time_5m_s=s5,
        rms_after_settling_m=rms,
        max_after_settling_m=peak,
        bank_saturation_fraction=float(np.mean(np.asarray(saturated, bool))),
        peak_bank_deg=math.degrees(float(np.max(np.abs(bank)))),
        final_error_m=float(abs(e[-1])),
        rms_final_third_m=float(np.sqrt(np.mean(tail**2))),
        max_final_third_m=float(np.max(np.abs(tail))),
        **extra,
    )


#: Below the trimmed altitude by more than this (m) at some point, a run has lost its altitude.
LOST_ALTITUDE_M = 30.0
#: The envelope of |e| over the last quarter against the quarter before: above ``GROWING`` diverging, below ``SHRINKING`` slow.
GROWING, SHRINKING = 1.25, 0.8


@dataclass(frozen=True)
class RunBehaviour:
    """What a run did, in one word and one line: settled, slow, limit cycle, steady offset, diverging or lost altitude.

    Attributes
    ----------
    kind
        ``"settled"`` (to ±2 m within the first two thirds of the run), ``"slow"`` (settled later, or not settled
        but |e| still shrinking), ``"limit cycle"`` (not settled, oscillating about the path with a steady
        amplitude), ``"steady offset"`` (not settled, neither oscillating nor shrinking), ``"diverging"`` (|e|
        growing at the end) or ``"lost altitude"`` (more than :data:`LOST_ALTITUDE_M` below the trimmed altitude).
    line
        The same for people, with its numbers.
    period_s, amplitude_m
        A limit cycle's period and amplitude (half its peak-to-peak) over the second half of the run.
    offset_m
        The mean error over the last third of the run.

    Examples
    --------
    >>> RunBehaviour("settled", "settled to ±2 m at 12.0 s").to_dict()["kind"]
    'settled'
    """

    kind: str
    line: str
    period_s: float | None = None
    amplitude_m: float | None = None
    offset_m: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict."""
        return asdict(self)


def _crossings(t: np.ndarray, x: np.ndarray, hysteresis: float) -> list[float]:
    """Times where ``x`` crosses zero, counted only after it has gone beyond ±hysteresis on the other side."""
    out: list[float] = []
    side = 0
    for ti, xi in zip(t, x, strict=True):
        if xi > hysteresis and side <= 0:
            if side < 0:
                out.append(float(ti))
            side = 1
        elif xi < -hysteresis and side >= 0:
            if side > 0:
                out.append(float(ti))
            side = -1
    return out


def classify_run(
    t: np.ndarray,
    e: np.ndarray,
    altitude: np.ndarray | None = None,
    altitude_target: float | None = None,
    band: float = BANDS[0],
) -> RunBehaviour:
    """Classify a run from its history (:class:`RunBehaviour`): lost altitude, settled, diverging, limit cycle, slow or steady offset.

    The first that holds, in that order: below the trimmed altitude by more than :data:`LOST_ALTITUDE_M`;
    settled to ±``band`` within the first two thirds of the run; the largest |e| of the last quarter above
    :data:`GROWING` times that of the quarter before (and outside the band); over the last half, an oscillation
    about its mean (at least three crossings, with a hysteresis of 30 % of the amplitude) whose amplitude is
    above half the band and the mean's size and is not shrinking; settled later, or |e| shrinking (the last
    quarter's largest below :data:`SHRINKING` times the quarter before's); else a steady offset.

    Parameters
    ----------
    t, e
        Times (s) and path errors (m).
    altitude, altitude_target
        6-DoF only: the altitude flown and the trimmed altitude (m); ``None`` for a kinematic run.
    band
        The settling band, m (±2 m).

    Returns
    -------
    RunBehaviour
        The kind and a line that says it with its numbers.

    Examples
    --------
    >>> t = np.linspace(0.0, 60.0, 601)
    >>> classify_run(t, 20.0 * np.exp(-t / 5.0)).line
    'settled to ±2 m at 11.5 s'
    >>> classify_run(t, 4.0 * np.sin(2 * np.pi * t / 8.0)).line
    'limit cycle: period 8.0 s, amplitude 4.0 m (not settled to ±2 m)'
    >>> classify_run(t, 3.0 + 0.1 * np.sin(t)).kind, classify_run(t, np.exp(t / 10.0)).kind, classify_run(t, 30.0 - 0.4 * t).kind
    ('steady offset', 'diverging', 'slow')
    """
    t, e = np.asarray(t, float), np.asarray(e, float)
    t0, t1 = float(t[0]), float(t[-1])
    span = t1 - t0
    if altitude is not None and altitude_target is not None:
        below = altitude_target - np.asarray(altitude, float)
        i = int(np.argmax(below))
        if below[i] > LOST_ALTITUDE_M:
            return RunBehaviour("lost altitude", f"lost altitude: {below[i]:.0f} m below the trimmed altitude at {t[i]:.1f} s")
    settled = settling_time(t, e, band)
    offset = float(np.mean(e[t >= t0 + span * 2.0 / 3.0]))
    if settled is not None and settled <= t0 + span * 2.0 / 3.0:
        return RunBehaviour("settled", f"settled to ±{band:g} m at {settled:.1f} s", offset_m=offset)
    q2, q3 = t0 + span / 2.0, t0 + span * 3.0 / 4.0
    before, last = float(np.max(np.abs(e[(t >= q2) & (t < q3)]))), float(np.max(np.abs(e[t >= q3])))
    if last > GROWING * before and last > band:
        return RunBehaviour("diverging", f"diverging: max |e| {before:.1f} m -> {last:.1f} m over the last half", offset_m=offset)
    shrinking = last < SHRINKING * before
    half = e[t >= q2]
    mean = float(np.mean(half))
    amplitude = float(np.max(half) - np.min(half)) / 2.0
    cross = _crossings(t[t >= q2], half - mean, 0.3 * amplitude)
    if not shrinking and len(cross) >= 3 and amplitude >= 0.5 * abs(mean) and amplitude > band / 2.0:
        period = 2.0 * (cross[-1] - cross[0]) / (len(cross) - 1)
        return RunBehaviour(
            "limit cycle",
            f"limit cycle: period {period:.1f} s, amplitude {amplitude:.1f} m (not settled to ±{band:g} m)",
            period_s=period,
            amplitude_m=amplitude,
            offset_m=offset,
        )
    if settled is not None:
        return RunBehaviour("slow", f"slow: settled to ±{band:g} m only at {settled:.1f} s of {span:g} s", offset_m=offset)
    if shrinking:
        line = f"slow: |e| still shrinking ({before:.1f} m -> {last:.1f} m over the last half), not settled to ±{band:g} m"
        return RunBehaviour("slow", line, offset_m=offset)
    return RunBehaviour("steady offset", f"steady offset: mean e = {offset:+.1f} m over the last third (not settled to ±{band:g} m)", offset_m=offset)


@dataclass
class FlightResult:
    """A law flown on a JSBSim airframe and kinematically, from the same start.

    Attributes
    ----------
    path, law
        The path flown (after scaling) and the law's name.
    params
        The law parameters flown (after scaling).
    start
        ``(x, y, chi)``: m, m, rad.
    scale
        The length scale s applied (1 for none).
    notes
        What the scaling changed and anything the numbers need said beside them.
    setup
        The :class:`~acvf_design.sixdof.guided_flight.FlightSetup` (airframe, wind, rates, turbulence, inner-loop gains).
    trim
        The trimmed state (controls, attitude, airspeed and wind read back).
    sixdof, kinematic
        The :class:`RunMetrics` of each run (``kinematic`` ``None`` when not run).
    sixdof_history, kinematic_history
        Arrays at the guidance rate / the kinematic step: ``t, x, y, chi, e, bank`` (rad, toolkit sign:
        positive turns left), ``saturated``; the 6-DoF run adds ``bank_cmd, h, airspeed, beta``.
    spec
        The parsed path (for drawing).
    wall_time_s
        Wall-clock time of the runs, s.
    predicted, predicted_history
        The :class:`RunMetrics` and history (as the kinematic run's) of the run on the identified model: the
        kinematic model with the roll dynamics identified on the airframe; ``None`` when not run.
    identification
        The :class:`~acvf_design.sixdof.identification.RollIdentification` the predicted run flew, or ``None``.
    behaviour
        ``{"sixdof" | "kinematic" | "predicted": RunBehaviour}`` for the runs flown (:func:`classify_run`).

    Examples
    --------
    :func:`~acvf_design.sixdof.guided_flight.fly` returns one after a flight; built by hand here from a
    five-sample history (only the keys the metrics read; :meth:`plot` also needs ``bank_cmd``):

    >>> from acvf_design.sixdof.guided_flight import FlightSetup
    >>> t = np.linspace(0.0, 4.0, 5)
    >>> history = {"t": t, "e": np.array([6.0, 3.0, 1.0, 0.5, 0.0]), "bank": np.zeros(5), "saturated": np.zeros(5, bool)}
    >>> result = FlightResult(
    ...     path="10*sin(0.05*x)", law="proposed", params={"k": 0.12}, start=(-100.0, -20.0, math.pi / 2), scale=1.0,
    ...     notes=(), setup=FlightSetup(duration=4.0), trim={}, sixdof=run_metrics(**history), kinematic=None,
    ...     sixdof_history=history, kinematic_history=None,
    ... )
    >>> result.sixdof.settling_time_2m_s, result.sixdof.final_error_m
    (1.5, 0.0)
    >>> result.to_dict()["start"]
    {'x': -100.0, 'y': -20.0, 'chi_deg': 90.0}
    """

    path: str
    law: str
    params: dict[str, float]
    start: tuple[float, float, float]
    scale: float
    notes: tuple[str, ...]
    setup: Any
    trim: dict[str, Any]
    sixdof: Any
    kinematic: Any
    sixdof_history: dict[str, np.ndarray] = field(repr=False)
    kinematic_history: dict[str, np.ndarray] | None = field(repr=False)
    spec: Any = field(default=None, repr=False)
    wall_time_s: float = 0.0
    predicted: Any = None
    predicted_history: dict[str, np.ndarray] | None = field(default=None, repr=False)
    identification: Any = field(default=None, repr=False)
    behaviour: dict[str, RunBehaviour] = field(default_factory=dict, repr=False)

    def __repr__(self) -> str:
        s = self.sixdof.settling_time_2m_s
        k = self.kinematic.settling_time_2m_s if self.kinematic is not None else None
        fmt = lambda v: "not settled" if v is None else f"{v:.1f} s"  # noqa: E731
        return f"FlightResult({self.law} on y = {self.path}, {self.setup.aircraft}: ±2 m in {fmt(s)} (kinematic {fmt(k)}))"

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON dict: ``kinematic``, ``predicted``, ``sixdof`` (metrics), ``behaviour``, ``identification``, ``wall_time_s`` and the setting."""
        return jsonable(
            {
                "path": self.path,
                "law": self.law,
                "params": self.params,
                "start": {"x": self.start[0], "y": self.start[1], "chi_deg": math.degrees(self.start[2])},
                "scale": self.scale,
                "notes": list(self.notes),
                "setup": self.setup.to_dict(),
                "trim": self.trim,
                "kinematic": self.kinematic.to_dict() if self.kinematic is not None else None,
                "predicted": self.predicted.to_dict() if self.predicted is not None else None,
                "sixdof": self.sixdof.to_dict(),
                "behaviour": {name: b.to_dict() for name, b in self.behaviour.items()},
                "identification": self.identification.to_dict(history=False) if self.identification is not None else None,
                "wall_time_s": self.wall_time_s,
            }
        )

    def plot(self, ax: Any = None) -> Any:
        """Track over the path, error vs time, bank command vs flown. Never changes the matplotlib backend.

        Parameters
        ----------
        ax
            Three matplotlib axes to draw on, or ``None`` for a new figure.

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn on.
        """
        if ax is None:
            import matplotlib.pyplot as plt

            fig, axes = plt.subplots(1, 3, figsize=(15, 4.2), constrained_layout=True)
        else:
            axes = list(ax)
            fig = axes[0].figure
        a_track, a_err, a_bank = axes
        six, kin = self.sixdof_history, self.kinematic_history
        _draw_path(a_track, self.spec, six["x"])
        if kin is not None:
            a_track.plot(kin["x"], kin["y"], color="tab:blue", lw=1.2, label="kinematic")
            a_err.plot(kin["t"], kin["e"], color="tab:blue", lw=1.2, label="kinematic")
            a_bank.plot(kin["t"], np.degrees(kin["bank"]), color="tab:blue", lw=1.0, label="kinematic bank")
        pred = self.predicted_history
        if pred is not None:
            a_track.plot(pred["x"], pred["y"], color="tab:green", lw=1.0, ls="--", label="predicted")
            a_err.plot(pred["t"], pred["e"], color="tab:green", lw=1.0, ls="--", label="predicted")
            a_bank.plot(pred["t"], np.degrees(pred["bank"]), color="tab:green", lw=0.9, ls="--", label="predicted bank")
        a_track.plot(six["x"], six["y"], color="tab:red", lw=1.2, label=f"6-DoF ({self.setup.aircraft})")
        a_track.plot([self.start[0]], [self.start[1]], "ko", ms=4)
        a_track.set(xlabel="x (m)", ylabel="y (m)", title=f"{self.law}: track over the path")
        a_track.set_aspect("equal", adjustable="datalim")
        a_track.legend(fontsize=8)
        a_err.plot(six["t"], six["e"], color="tab:red", lw=1.2, label="6-DoF")
        for band in (2.0, -2.0):
            a_err.axhline(band, color="0.6", lw=0.8, ls=":")
        a_err.set(xlabel="t (s)", ylabel="e (m)", title="error (±2 m dotted)")
        a_err.set_ylim(-10, 10)
        a_err.legend(fontsize=8, loc="lower right")  # the error is near 0 there once the run has joined the path
        a_bank.plot(six["t"], np.degrees(six["bank_cmd"]), color="tab:orange", lw=1.0, label="6-DoF bank command")
        a_bank.plot(six["t"], np.degrees(six["bank"]), color="tab:red", lw=1.0, label="6-DoF bank flown")
        limit = math.degrees(self.setup.bank_limit)
        for v in (limit, -limit):
            a_bank.axhline(v, color="0.6", lw=0.8, ls=":")
        a_bank.set(xlabel="t (s)", ylabel="bank (deg, + turns left)", title="bank: command vs flown")
        low, high = a_bank.get_ylim()
        a_bank.set_ylim(low, high + 0.3 * (high - low))  # a strip above the data for the legend
        a_bank.legend(fontsize=8, loc="upper center", ncol=3, columnspacing=1.0, handlelength=1.5)
        return fig


def _draw_path(ax: Any, spec: Any, xs: np.ndarray) -> None:
    if spec is None:
        return
    if spec.is_curve:
        for line in spec.polylines():
            ax.plot(line[:, 0], line[:, 1], "k--", lw=1.0)
        return
    lo, hi = float(np.min(xs)), float(np.max(xs))
    grid = np.linspace(lo, hi, 600)
    try:
        ax.plot(grid, spec.evaluate(grid)["f"], "k--", lw=1.0, label="path")
    except Exception:  # the path is undefined somewhere on the grid: leave it out of the figure
        return


__all__ = ["LOST_ALTITUDE_M", "FlightResult", "RunBehaviour", "RunMetrics", "classify_run", "run_metrics", "settling_time"]
