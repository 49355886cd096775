"""Identify the toolkit's roll model from a JSBSim airframe flown by the inner loop: bank steps and doublets, one fit.

The reduced-order roll model every backend flies is :func:`acvf_design.sim.model.roll_rates`: the bank follows
the bank target through a first-order lag with an optional rate limit, behind an optional transport delay (a
first-order Padé approximant),

    φ̇ = clip((φ_delayed − φ)/τ, ±p_max),  ḋ = 2(φ_t − d)/T_d,  φ_delayed = clip(2d − φ_t, ±φ_max).

:func:`identify` trims the airframe straight and level at the airspeed in the steady wind, flies a fixed
schedule of bank commands (:data:`MANOEUVRE`: steps to half the bank limit and to the limit, a reversal from
one limit to the other, two doublets) through the same inner loop and at the same rates as
:func:`acvf_design.sixdof.guided_flight.fly`, and fits the model to the bank flown with
``scipy.optimize.least_squares``: first the lag and the rate limit (``delay_s`` 0), then the delay as well,
kept when it lowers the RMS by at least :data:`DELAY_GAIN` (the airframes' roll response has a dead time of
0.15-0.35 s behind its lag, which the delayed fit captures with about half the first-order RMS). A rate limit the fit never reaches (leaving it out changes the RMS by less than
:data:`RATE_LIMIT_GAIN`) is reported as ``None``. The model response is integrated with
:func:`~acvf_design.sim.model.roll_rates` itself (RK4, the command held between guidance samples, as the
airframe saw it), so the fitted numbers are those every backend flies.

The result is cached by aircraft, airspeed, wind, bank limit, altitude, inner-loop gains and rates (a JSON file
under ``$ACVF_CACHE_DIR/identify``, written atomically, the same document :meth:`RollIdentification.to_dict`
gives and :func:`load_identification` reads back). :meth:`RollIdentification.apply` puts the fit into a
:class:`~acvf_design.sim.model.Model`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from acvf_design.errors import InfeasibleError, ParameterError
from acvf_design.fileio import atomic_write_text, cache_dir, jsonable
from acvf_design.sim.model import Model, roll_rates
from acvf_design.sixdof.aircraft import BUNDLED, open_fdm, resolve_aircraft
from acvf_design.sixdof.inner_loop import InnerLoop, InnerLoopGains
from acvf_design.sixdof.jsbsim_frame import bank_from_roll, fly_commands, read_state, roll_from_bank
from acvf_design.sixdof.trim import trim
from acvf_design.version import __version__

#: The bank commands flown: ``(seconds, bank as a fraction of the bank limit, + turns left)``, in order.
MANOEUVRE: tuple[tuple[float, float], ...] = (
    (2.0, 0.0),
    (4.0, 0.5),  # step to half the limit
    (4.0, 0.0),
    (4.0, -1.0),  # step to the limit
    (5.0, 1.0),  # reversal: one limit to the other
    (4.0, 0.0),
    (1.5, 0.67),  # doublet
    (1.5, -0.67),
    (3.0, 0.0),
    (1.0, -0.33),  # short doublet, small: the banks near the path that decide the settling
    (1.0, 0.33),
    (3.0, 0.0),
)
#: The delay is kept when it lowers the RMS error of the first-order fit by at least this fraction (the Padé
#: delay's inverse response, the delayed target starting at −φ_t, is not the airframe's, so a delay that buys
#: little is left out).
DELAY_GAIN = 0.1
#: The rate limit is reported (not ``None``) when leaving it out raises the RMS error by at least this fraction.
RATE_LIMIT_GAIN = 0.02
#: Bounds of the fit: time constant (s), rate limit (deg/s), delay (s).
BOUNDS = ((0.02, 5.0), (5.0, 720.0), (0.0, 1.0))
#: The document's ``format`` and ``version`` (what :func:`load_identification` accepts).
FORMAT, FORMAT_VERSION = "acvf_design roll identification", 1
#: Bumped when the manoeuvre or the fit changes, so that cached identifications are made again.
METHOD_VERSION = 4


@dataclass(frozen=True)
class RollFit:
    """One fit of the roll model (the names of ``identify``'s JSON ``roll`` object).

    Attributes
    ----------
    time_constant_s
        τ_φ, s.
    rate_limit_deg_s
        The roll-rate limit, deg/s; ``None`` where the fit does not reach one.
    delay_s
        The transport delay T_d, s (0 for the first-order fit).
    fit_rms_deg
        RMS of the bank flown minus the model's, deg.

    Examples
    --------
    >>> RollFit(0.25, 80.0, 0.0, 0.6).to_dict()
    {'time_constant_s': 0.25, 'rate_limit_deg_s': 80.0, 'delay_s': 0.0, 'fit_rms_deg': 0.6}
    """

    time_constant_s: float
    rate_limit_deg_s: float | None
    delay_s: float
    fit_rms_deg: float

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class RollIdentification:
    """The roll model identified on an airframe: the fit kept, the first-order fit, what was flown.

    Attributes
    ----------
    aircraft
        The airframe (a bundled name or the aircraft folder given).
    airspeed_m_s
        The trimmed airspeed, m/s.
    wind_speed_m_s, wind_direction_deg
        The steady wind: m/s, and the direction the air moves toward (deg, CCW from +x).
    bank_limit_deg
        φ_max the manoeuvre's commands are fractions of, deg.
    roll
        The fit kept (:class:`RollFit`).
    first_order
        The first-order fit (no delay).
    inner_loop
        The inner-loop gains flown (:class:`~acvf_design.sixdof.inner_loop.InnerLoopGains` as a dict).
    history
        ``t`` (s), ``command_deg`` and ``bank_deg`` (toolkit sign) at the guidance rate; empty when a file
        held none.
    source
        Where it came from: ``"flown"``, ``"cache"`` or the file read.

    Examples
    --------
    >>> fit = RollFit(0.25, None, 0.0, 0.6)
    >>> ident = RollIdentification("J3Cub", 25.0, 0.0, 0.0, 30.0, fit, fit, {})
    >>> ident.apply(Model(airspeed=25.0, bank_limit=math.radians(30))).roll_tau
    0.25
    >>> ident.to_dict()["roll"]["time_constant_s"], ident.to_dict()["airspeed_m_s"]
    (0.25, 25.0)
    """

    aircraft: str
    airspeed_m_s: float
    wind_speed_m_s: float
    wind_direction_deg: float
    bank_limit_deg: float
    roll: RollFit
    first_order: RollFit
    inner_loop: dict[str, float]
    history: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    source: str = "flown"

    def apply(self, model: Model) -> Model:
        """``model`` with the identified roll dynamics (``roll_tau``, ``roll_rate_limit``, ``roll_delay``).

        Parameters
        ----------
        model
            The vehicle model (its airspeed, wind and limits are kept).

        Returns
        -------
        Model
            A copy with the fit's τ_φ, rate limit (rad/s; ``None`` where none was identified) and delay.

        Examples
        --------
        >>> ident = RollIdentification("J3Cub", 25.0, 0.0, 0.0, 30.0, RollFit(0.3, 90.0, 0.05, 0.4), RollFit(0.3, 90.0, 0.0, 0.7), {})
        >>> m = ident.apply(Model(airspeed=25.0, wind_speed=0.0))
        >>> m.roll_tau, round(math.degrees(m.roll_rate_limit), 6), m.roll_delay
        (0.3, 90.0, 0.05)
        """
        rate = self.roll.rate_limit_deg_s
        return dataclasses.replace(
            model,
            roll_tau=self.roll.time_constant_s,
            roll_rate_limit=None if rate is None else math.radians(rate),
            roll_delay=self.roll.delay_s,
        )

    def model_response(self, fit: RollFit | None = None) -> np.ndarray:
        """The model's bank (deg) under the recorded command: the fit kept, or ``fit``.

        Parameters
        ----------
        fit
            The fit to fly; ``None`` for :attr:`roll`.

        Returns
        -------
        numpy.ndarray
            The bank, deg, at the history's times.

        Raises
        ------
        ParameterError
            When the identification holds no history (a file written without one).

        Examples
        --------
        >>> t = np.arange(0.0, 2.0, 0.02)
        >>> history = {"t": t, "command_deg": np.where(t > 0.5, 10.0, 0.0), "bank_deg": np.zeros_like(t)}
        >>> fit = RollFit(0.2, None, 0.0, 0.0)
        >>> ident = RollIdentification("J3Cub", 25.0, 0.0, 0.0, 30.0, fit, fit, {}, history)
        >>> round(float(ident.model_response()[-1]), 3)  # 1.46 s after a 10 deg step with tau = 0.2 s: 10 (1 - exp(-7.3))
        9.993
        """
        if not self.history:
            raise ParameterError("this identification holds no history of its manoeuvre (the file had none)")
        fit = fit or self.roll
        h = self.history
        rate = None if fit.rate_limit_deg_s is None else math.radians(fit.rate_limit_deg_s)
        phi = roll_response(
            h["t"], np.radians(h["command_deg"]), fit.time_constant_s, rate, fit.delay_s, math.radians(self.bank_limit_deg),
            phi0=math.radians(float(h["bank_deg"][0])),
        )
        return np.degrees(phi)

    def to_dict(self, history: bool = True) -> dict[str, Any]:
        """The JSON document of ``acvf identify --json`` (and of the cache), which :func:`load_identification` reads.

        Parameters
        ----------
        history
            Whether to include the manoeuvre's history (``t``, ``command_deg``, ``bank_deg``; needed by :meth:`plot`).

        Returns
        -------
        dict
            ``roll`` (the fit kept), ``first_order``, ``aircraft``, ``airspeed_m_s``, ``wind``,
            ``bank_limit_deg``, ``inner_loop``, ``manoeuvre``, ``format``/``version`` and (with ``history``)
            ``history``.
        """
        out: dict[str, Any] = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "roll": self.roll.to_dict(),
            "first_order": self.first_order.to_dict(),
            "delay_fitted": self.roll.delay_s > 0,
            "aircraft": self.aircraft,
            "airspeed_m_s": self.airspeed_m_s,
            "wind": {"speed_m_s": self.wind_speed_m_s, "direction_deg": self.wind_direction_deg},
            "bank_limit_deg": self.bank_limit_deg,
            "inner_loop": dict(self.inner_loop),
            "manoeuvre": [{"seconds": s, "bank_fraction": f} for s, f in MANOEUVRE],
            "source": self.source,
        }
        if history and self.history:
            out["history"] = {k: [round(float(v), 5) for v in self.history[k]] for k in ("t", "command_deg", "bank_deg")}
        return jsonable(out)

    def plot(self, ax: Any = None) -> Any:
        """The fit: the bank command, the bank flown and the model's, and their difference. Never changes the backend.

        Parameters
        ----------
        ax
            Two matplotlib axes (response, difference), or ``None`` for a new figure.

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn on.

        Raises
        ------
        ParameterError
            When the identification holds no history.
        """
        model = self.model_response()
        first = self.model_response(self.first_order) if self.roll.delay_s > 0 else None
        if ax is None:
            import matplotlib.pyplot as plt

            fig, axes = plt.subplots(2, 1, figsize=(11, 6.0), sharex=True, height_ratios=(3, 1), constrained_layout=True)
        else:
            axes = list(ax)
            fig = axes[0].figure
        a_resp, a_err = axes
        h = self.history
        a_resp.plot(h["t"], h["command_deg"], color="0.5", lw=1.0, ls="--", label="bank command")
        a_resp.plot(h["t"], h["bank_deg"], color="tab:red", lw=1.4, label=f"airframe ({self.aircraft})")
        a_resp.plot(h["t"], model, color="tab:blue", lw=1.1, label=_label(self.roll))
        if first is not None:
            a_resp.plot(h["t"], first, color="tab:green", lw=0.9, ls=":", label=_label(self.first_order, "first order"))
        a_resp.set(ylabel="bank (deg, + turns left)", title=f"roll identification: {self.aircraft} at {self.airspeed_m_s:g} m/s", xlabel="")
        # above the axes, off the data (the steps reach the bank limit, the top of the plot)
        a_resp.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.08), ncol=2, frameon=False)
        a_err.plot(h["t"], np.asarray(h["bank_deg"]) - model, color="tab:blue", lw=1.0)
        a_err.axhline(0.0, color="0.6", lw=0.8, ls=":")
        a_err.set(xlabel="t (s)", ylabel="airframe − model (deg)")
        return fig


def _label(fit: RollFit, name: str = "model") -> str:
    rate = "no rate limit" if fit.rate_limit_deg_s is None else f"p_max = {fit.rate_limit_deg_s:.0f}°/s"
    delay = f", T_d = {fit.delay_s:.3f} s" if fit.delay_s > 0 else ""
    return f"{name}: τ = {fit.time_constant_s:.3f} s, {rate}{delay} (RMS {fit.fit_rms_deg:.2f}°)"


def roll_response(
    t: Sequence[float] | np.ndarray,
    command: Sequence[float] | np.ndarray,
    roll_tau: float,
    rate_limit: float | None,
    delay: float,
    bank_limit: float | None,
    phi0: float = 0.0,
) -> np.ndarray:
    """The bank (rad) the roll model flies under ``command`` held between samples, by RK4 on :func:`~acvf_design.sim.model.roll_rates`.

    The command is the bank target φ_t (clipped to ±φ_max as :func:`~acvf_design.sim.model.bank_target` is); each
    interval is integrated in equal RK4 steps no longer than a quarter of the fastest time constant. The delay's
    state starts at the first target (at rest there).

    Parameters
    ----------
    t
        Sample times, s (increasing).
    command
        The bank target at each sample, rad.
    roll_tau
        τ_φ, s.
    rate_limit
        Largest |φ̇|, rad/s; ``None`` for none.
    delay
        T_d, s; 0 for none.
    bank_limit
        φ_max, rad; ``None`` for none.
    phi0
        The bank at ``t[0]``, rad.

    Returns
    -------
    numpy.ndarray
        φ at each sample, rad.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 51)
    >>> phi = roll_response(t, np.full(51, 0.5), 0.5, None, 0.0, None)
    >>> round(float(phi[-1]), 4), round(0.5 * (1 - math.exp(-2.0)), 4)  # the lag's step response
    (0.4323, 0.4323)
    """
    t = np.asarray(t, float)
    cmd = np.asarray(command, float)
    if bank_limit is not None:
        cmd = np.clip(cmd, -bank_limit, bank_limit)
    fastest = min(roll_tau, delay / 2.0) if delay > 0 else roll_tau
    out = np.empty_like(t)
    phi, d = float(phi0), float(cmd[0])
    out[0] = phi
    for i in range(len(t) - 1):
        target = float(cmd[i])
        span = float(t[i + 1] - t[i])
        n = max(1, math.ceil(span / (fastest / 4.0)))
        h = span / n

        def f(p: float, q: float, target: float = target) -> tuple[float, float]:
            return roll_rates(p, q, target, roll_tau, rate_limit, delay, bank_limit, xp=math)

        for _ in range(n):
            k1 = f(phi, d)
            k2 = f(phi + 0.5 * h * k1[0], d + 0.5 * h * k1[1])
            k3 = f(phi + 0.5 * h * k2[0], d + 0.5 * h * k2[1])
            k4 = f(phi + h * k3[0], d + h * k3[1])
            phi += h / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            d += h / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out[i + 1] = phi
    return out


def fly_manoeuvre(
    aircraft: str,
    airspeed: float,
    wind: tuple[float, float],
    bank_limit: float,
    altitude: float = 300.0,
    gains: InnerLoopGains | None = None,
    guidance_rate: float = 50.0,
    fdm_rate: float = 100.0,
) -> dict[str, np.ndarray]:
    """Fly :data:`MANOEUVRE` on the JSBSim airframe through the inner loop, trimmed straight and level in the wind.

    Parameters
    ----------
    aircraft
        A bundled model or an aircraft folder.
    airspeed
        m/s.
    wind
        ``(w_x, w_y)``, m/s.
    bank_limit
        φ_max, rad (the manoeuvre's banks are fractions of it).
    altitude
        m above sea level.
    gains
        The inner-loop gains; ``None`` for the defaults.
    guidance_rate, fdm_rate
        Hz of the bank command and inner loop, and of JSBSim.

    Returns
    -------
    dict of numpy.ndarray
        ``t`` (s), ``command`` and ``bank`` (rad, toolkit sign: + turns left), ``h`` (m) and ``airspeed`` (m/s).

    Raises
    ------
    InfeasibleError
        When the trim fails or the airframe falls below 20 m above the ground.

    Examples
    --------
    >>> rec = fly_manoeuvre("J3Cub", 25.0, (0.0, 0.0), math.radians(30.0))
    >>> round(float(rec["t"][-1]), 1), round(math.degrees(float(np.max(rec["command"]))), 1), bool(np.max(rec["bank"]) > 0.4)
    (34.0, 30.0, True)
    """
    fdm = open_fdm(aircraft, 1.0 / fdm_rate)
    # north (the toolkit's +y), or downwind where the wind is at or above the airspeed and north may not be flyable
    course = math.atan2(wind[1], wind[0]) if math.hypot(*wind) >= airspeed else math.pi / 2
    state_trim = trim(fdm, airspeed, wind, course, altitude)
    origin = (fdm["position/lat-gc-rad"], fdm["position/long-gc-rad"], 0.0, 0.0)
    dt = 1.0 / guidance_rate
    substeps = int(round(fdm_rate / guidance_rate))
    loop = InnerLoop(gains or InnerLoopGains(), state_trim, dt)
    edges = np.cumsum([s for s, _ in MANOEUVRE])
    n = int(round(edges[-1] / dt))
    rec = {key: np.empty(n + 1) for key in ("t", "command", "bank", "h", "airspeed")}
    for i in range(n + 1):
        ti = i * dt
        s = read_state(fdm, origin)
        segment = min(int(np.searchsorted(edges, ti + 1e-9, side="right")), len(MANOEUVRE) - 1)
        command = MANOEUVRE[segment][1] * bank_limit
        for key, value in (("t", ti), ("command", command), ("bank", bank_from_roll(s["phi"])), ("h", s["h"]), ("airspeed", s["airspeed"])):
            rec[key][i] = value
        if s["h"] < 20.0:
            raise InfeasibleError(f"the airframe lost its altitude in the roll manoeuvre (h = {s['h']:.0f} m at t = {ti:g} s)")
        if i == n:
            break
        fly_commands(fdm, loop.command(s, roll_from_bank(command)), substeps)
    return rec


def fit_roll(t: np.ndarray, command: np.ndarray, bank: np.ndarray, bank_limit: float, delay: bool = False) -> RollFit:
    """Least-squares fit of the roll model to the bank flown under ``command`` (``scipy.optimize.least_squares``).

    Parameters
    ----------
    t
        Times, s.
    command, bank
        The bank target and the bank flown, rad.
    bank_limit
        φ_max, rad.
    delay
        Fit the Padé delay too (else 0).

    Returns
    -------
    RollFit
        τ, the rate limit (``None`` where leaving it out costs less than :data:`RATE_LIMIT_GAIN` of the RMS),
        the delay and the RMS error (deg).

    Examples
    --------
    A response made by the model itself is fitted back:

    >>> t = np.arange(0.0, 6.0, 0.02)
    >>> cmd = np.where((t > 0.5) & (t < 3.0), 0.5, -0.3)
    >>> bank = roll_response(t, cmd, 0.3, math.radians(60.0), 0.0, None)
    >>> fit = fit_roll(t, cmd, bank, math.radians(45.0))
    >>> round(fit.time_constant_s, 3), round(fit.rate_limit_deg_s, 1), fit.fit_rms_deg < 1e-3
    (0.3, 60.0, True)
    """
    from scipy.optimize import least_squares

    t, command, bank = (np.asarray(v, float) for v in (t, command, bank))
    phi0 = float(bank[0])
    measured = np.degrees(bank)

    def response(x: np.ndarray, rate: bool = True) -> np.ndarray:
        tau, p_max = float(x[0]), math.radians(float(x[1]))
        t_d = float(x[2]) if delay else 0.0
        return np.degrees(roll_response(t, command, tau, p_max if rate else None, t_d, bank_limit, phi0))

    def residual(x: np.ndarray) -> np.ndarray:
        return response(x) - measured

    peak_rate = float(np.max(np.abs(np.diff(measured)) / np.diff(t)))  # deg/s: a start for the rate limit
    x0 = [0.3, min(max(peak_rate, BOUNDS[1][0] * 2), BOUNDS[1][1] / 2)] + ([0.05] if delay else [])
    bounds = [b for b in BOUNDS[: 2 + delay]]
    lower, upper = [b[0] for b in bounds], [b[1] for b in bounds]
    scale = [0.1, 30.0] + ([0.05] if delay else [])
    best = None
    for start_tau in (0.15, 0.4):
        x0[0] = start_tau
        sol = least_squares(residual, x0, bounds=(lower, upper), x_scale=scale, diff_step=1e-3)
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None
    x = best.x
    rms = float(np.sqrt(np.mean(best.fun**2)))
    rms_free = float(np.sqrt(np.mean((response(x, rate=False) - measured) ** 2)))
    rate_limit: float | None = float(x[1])
    if rms_free <= rms * (1 + RATE_LIMIT_GAIN):
        rate_limit, rms = None, min(rms, rms_free)
    return RollFit(float(x[0]), rate_limit, float(x[2]) if delay else 0.0, rms)


def cache_key(
    aircraft: str,
    airspeed: float,
    wind: tuple[float, float],
    bank_limit_deg: float,
    altitude: float,
    gains: InnerLoopGains,
    rates: tuple[float, float] = (50.0, 100.0),
) -> dict[str, Any]:
    """What an identification depends on (its cache file is named by the hash of this).

    Parameters
    ----------
    aircraft
        The bundled name or aircraft folder.
    airspeed
        m/s.
    wind
        ``(speed m/s, direction deg)``.
    bank_limit_deg
        φ_max, deg.
    altitude
        m.
    gains
        The inner-loop gains.
    rates
        Hz of the inner loop and of JSBSim.

    Returns
    -------
    dict
        The key: the arguments, the folder's XML file's size and time for a user's aircraft, the versions of
        the toolkit, of JSBSim and of this method.

    Examples
    --------
    >>> key = cache_key("J3Cub", 25.0, (0.0, 0.0), 30.0, 300.0, InnerLoopGains())
    >>> key["aircraft"], key["airspeed"], key["gains"]["roll_kp"]
    ('J3Cub', 25.0, 6.0)
    """
    import jsbsim

    name, parent = resolve_aircraft(aircraft)
    stamp = None
    if parent is not None:
        xml = Path(parent) / name / f"{name}.xml"
        info = xml.stat()
        stamp = [str(xml), info.st_size, info.st_mtime_ns]
    return {
        "aircraft": aircraft if parent is None else str(Path(parent) / name),
        "model_file": stamp,
        "airspeed": float(airspeed),
        "wind": [float(wind[0]), float(wind[1])],
        "bank_limit_deg": float(bank_limit_deg),
        "altitude": float(altitude),
        "gains": gains.to_dict(),
        "rates": [float(r) for r in rates],
        "method": METHOD_VERSION,
        "toolkit": __version__,
        "jsbsim": getattr(jsbsim, "__version__", "?"),
    }


def _cache_file(key: Mapping[str, Any]) -> Path:
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:20]
    label = "".join(c if c.isalnum() else "_" for c in Path(str(key["aircraft"])).name)[:40]
    return cache_dir() / "identify" / f"{label}-{key['airspeed']:g}-{digest}.json"


def identify(
    aircraft: str = "J3Cub",
    airspeed: float | None = None,
    wind: tuple[float, float] = (0.0, 0.0),
    *,
    bank_limit_deg: float = 30.0,
    altitude: float = 300.0,
    gains: InnerLoopGains | None = None,
    guidance_rate: float = 50.0,
    fdm_rate: float = 100.0,
    cache: bool = True,
) -> RollIdentification:
    """Identify the roll model of ``aircraft`` at ``airspeed`` in ``wind`` (cached): fly the manoeuvre, fit, keep the better fit.

    Parameters
    ----------
    aircraft
        A bundled model (``J3Cub``, ``c172p``, ``c172x``) or the path of an aircraft folder.
    airspeed
        Trimmed airspeed, m/s; ``None`` for the airframe's cruise speed (25 m/s for a folder).
    wind
        ``(speed m/s, direction deg)``: the steady wind, the direction the air moves toward, CCW from +x (as
        ``--wind``).
    bank_limit_deg
        φ_max, deg: the manoeuvre's banks are fractions of it, and the model clips the delayed target to it.
    altitude
        Altitude held, m above sea level (the terrain at 0 m).
    gains
        Inner-loop gains; ``None`` for the defaults.
    guidance_rate, fdm_rate
        Hz of the bank command and inner loop, and of JSBSim (as :class:`~acvf_design.sixdof.guided_flight.FlightSetup`'s).
    cache
        Read and write the cache (``$ACVF_CACHE_DIR/identify``); ``False`` flies and fits every time.

    Returns
    -------
    RollIdentification
        The fit kept (``roll``), the first-order fit, the manoeuvre's history and where it came from (``source``).

    Raises
    ------
    ParameterError
        For an unknown aircraft, a non-positive airspeed, a negative wind speed, a wind at or above the airspeed
        or a bank limit outside (0, 90) deg.
    InfeasibleError
        When the airframe cannot be trimmed or loses its altitude.

    Examples
    --------
    >>> ident = identify("J3Cub", 25.0)  # about 1 s of CPU the first time, then read from the cache
    >>> ident.roll.fit_rms_deg < 3.0, ident.apply(Model(airspeed=25.0)).roll_tau == ident.roll.time_constant_s
    (True, True)
    """
    if airspeed is None:
        airspeed = BUNDLED[aircraft].default_airspeed if aircraft in BUNDLED else 25.0
    speed, direction = (float(v) for v in wind)
    Model(airspeed=float(airspeed), wind_speed=speed, bank_limit=math.radians(bank_limit_deg))  # the checks of the model flown
    gains = gains or InnerLoopGains()
    key = cache_key(aircraft, airspeed, (speed, direction), bank_limit_deg, altitude, gains, (guidance_rate, fdm_rate))
    path = _cache_file(key)
    if cache and path.is_file():
        try:
            found = load_identification(path)
            if found.inner_loop == gains.to_dict():
                return dataclasses.replace(found, source="cache")
        except ParameterError:
            pass  # a damaged entry is flown again and replaced
    wx, wy = speed * math.cos(math.radians(direction)), speed * math.sin(math.radians(direction))
    limit = math.radians(bank_limit_deg)
    rec = fly_manoeuvre(aircraft, float(airspeed), (wx, wy), limit, altitude, gains, guidance_rate, fdm_rate)
    first = fit_roll(rec["t"], rec["command"], rec["bank"], limit)
    delayed = fit_roll(rec["t"], rec["command"], rec["bank"], limit, delay=True)
    kept = delayed if delayed.fit_rms_deg <= first.fit_rms_deg * (1 - DELAY_GAIN) else first
    history = {"t": rec["t"], "command_deg": np.degrees(rec["command"]), "bank_deg": np.degrees(rec["bank"])}
    result = RollIdentification(aircraft, float(airspeed), speed, direction, float(bank_limit_deg), kept, first, gains.to_dict(), history)
    if cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(path, json.dumps(result.to_dict(), indent=1, allow_nan=False))
        except OSError:
            pass  # a cache that cannot be written only costs the flight again
    return result


def _number(doc: Mapping[str, Any], key: str, where: str, *, positive: bool = False, optional: bool = False) -> float | None:
    value = doc.get(key)
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{where}: {key} must be a finite number, got {value!r}")
    if (positive and value <= 0) or value < 0:
        raise ParameterError(f"{where}: {key} must be {'positive' if positive else 'non-negative'}, got {value!r}")
    return float(value)


def _fit_from(doc: Any, where: str) -> RollFit:
    if not isinstance(doc, dict):
        raise ParameterError(f"{where} must be an object with time_constant_s, rate_limit_deg_s, delay_s and fit_rms_deg")
    tau = _number(doc, "time_constant_s", where, positive=True)
    rate = _number(doc, "rate_limit_deg_s", where, positive=True, optional=True)
    delay = _number(doc, "delay_s", where, optional=True) or 0.0
    rms = _number(doc, "fit_rms_deg", where, optional=True)
    return RollFit(float(tau), rate, delay, float("nan") if rms is None else rms)  # type: ignore[arg-type]


def load_identification(path: str | os.PathLike[str]) -> RollIdentification:
    """The identification in a JSON file written by ``acvf identify --json`` (or ``--out``, or the cache).

    Only ``roll`` (``time_constant_s`` > 0; ``rate_limit_deg_s`` > 0 or ``null``; ``delay_s`` >= 0) is needed; the
    other keys are read where present.

    Parameters
    ----------
    path
        The file.

    Returns
    -------
    RollIdentification
        The identification (``source`` the file's path).

    Raises
    ------
    ParameterError
        In one line, for a file that cannot be read, is not a JSON object, or whose ``roll`` is missing or
        holds a value the model cannot fly.

    Examples
    --------
    >>> import tempfile
    >>> file = Path(tempfile.mkdtemp()) / "roll.json"
    >>> _ = file.write_text('{"roll": {"time_constant_s": 0.3, "rate_limit_deg_s": null, "delay_s": 0.0}}')
    >>> load_identification(file).roll.time_constant_s
    0.3
    >>> _ = file.write_text('{"roll": {"time_constant_s": -1}}')
    >>> load_identification(file)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: identification file .../roll.json: roll: time_constant_s must be positive, got -1
    """
    where = f"identification file {os.fspath(path)}"
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ParameterError(f"{where}: cannot be read ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, ValueError) as exc:
        raise ParameterError(f"{where}: not JSON ({' '.join(str(exc).split())})") from None
    if not isinstance(doc, dict) or "roll" not in doc:
        raise ParameterError(f'{where}: needs a JSON object with a "roll" object (as acvf identify --json writes)')
    roll = _fit_from(doc["roll"], f"{where}: roll")
    first = _fit_from(doc["first_order"], f"{where}: first_order") if "first_order" in doc else roll
    wind = doc.get("wind") if isinstance(doc.get("wind"), dict) else {}
    history: dict[str, np.ndarray] = {}
    raw = doc.get("history")
    if isinstance(raw, dict):
        try:
            history = {k: np.asarray(raw[k], float) for k in ("t", "command_deg", "bank_deg")}
        except (KeyError, TypeError, ValueError):
            raise ParameterError(f"{where}: history must hold equal lists of numbers t, command_deg and bank_deg") from None
        if len({v.shape for v in history.values()}) != 1 or history["t"].ndim != 1 or history["t"].size < 2:
            raise ParameterError(f"{where}: history must hold equal lists of numbers t, command_deg and bank_deg")
    gains = doc.get("inner_loop") if isinstance(doc.get("inner_loop"), dict) else {}
    try:
        return RollIdentification(
            aircraft=str(doc.get("aircraft", "?")),
            airspeed_m_s=float(doc.get("airspeed_m_s") or "nan"),
            wind_speed_m_s=float(wind.get("speed_m_s") or 0.0),
            wind_direction_deg=float(wind.get("direction_deg") or 0.0),
            bank_limit_deg=float(doc.get("bank_limit_deg") or 30.0),
            roll=roll,
            first_order=first,
            inner_loop={str(k): float(v) for k, v in gains.items()},
            history=history,
            source=os.fspath(path),
        )
    except (TypeError, ValueError):
        raise ParameterError(f"{where}: aircraft, airspeed_m_s, wind, bank_limit_deg and inner_loop must hold numbers") from None


__all__ = [
    "MANOEUVRE",
    "RollFit",
    "RollIdentification",
    "cache_key",
    "fit_roll",
    "fly_manoeuvre",
    "identify",
    "load_identification",
    "roll_response",
]
