"""The whole wind envelope: every law on one path in winds from calm air up to 1.5 × the airspeed.

Winds from the airspeed up are flown in the heading form (:attr:`~acvf_design.sim.model.Model.heading_form`:
the state is the air-relative heading, the law's command a limited bank), so every run here has a bank limit
(:data:`BANK_LIMIT_DEG`). Each law flies from one start in each wind of :data:`RATIOS` (w / v_a) ×
:data:`DIRECTIONS_DEG` (toward, from the path's mean direction +x) on the compiled kernel, its state recorded every
:data:`SAMPLE_DT` s. The start is the scenario's position on the course the wind allows nearest the path's tangent
there (:func:`feasible_course`: above the airspeed only courses within asin(v_a / w) of the wind are flown forward).

Each run gives numbers, never prose:

- **drift**: max |e| over the last half of the run (e = f(x) − y, the paper's error, sampled every
  :data:`SAMPLE_DT` s);
- **growing**: e keeps one sign over the last quarter and its max |e| there is above :data:`GROWTH` times that
  of the third quarter plus the settling band (a run drifting off to one side; an error that swings across the
  path with a period longer than a quarter of the run is not read as growth);
- **bounded**: flown to the end, drift ≤ :data:`DRIFT_LIMIT_M` and not growing;
- **progress**: the mean ground speed along +x over the last half (negative: blown back along the path);
- **tail**: ``settled`` (|e| within the settling band from some time on), ``failed`` (with the run's one-line
  reason), ``drifting off`` (growing), ``oscillating`` (e changes sign over the last half) or ``offset`` (it keeps
  one sign there). These are read from the whole last half rather than by
  :func:`~acvf_design.analysis.montecarlo.classify_samples`, whose halves of the last third read an error that
  swings across the path slowly (in a strong cross wind one period of a
  periodic path can take longer than that third to cover) as diverging.

Beside each wind, :func:`path_holdable` says whether any vehicle of the model could hold the path exactly (e = 0)
over x0 ± v_a T (where the path is not defined on all of it, over the stretch the runs covered), forward or backward: a course along the path the wind allows at every point,
and a bank within the limit for the path's curvature there. Where it cannot, no law can keep the drift bounded
for ever, and the verdicts say so.

:func:`envelope_montecarlo` is the per-law Monte Carlo (:func:`~acvf_design.analysis.montecarlo.monte_carlo_laws`)
over the same ratios: random starts over every course, so that above the airspeed some starts are on a course the
wind does not allow (counted apart from the runs that fail). It is flown without the extended horizon and the
history classification (``extend = 1``, ``histories = 0``): those re-fly a run from its final course, which in the
heading form does not say which of the two headings it was flying.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.montecarlo import monte_carlo_laws
from acvf_design.codegen.compiler import CompilerUnavailable
from acvf_design.errors import AcvfError, ParameterError
from acvf_design.laws import law_names
from acvf_design.paths import PathSpec, parse_path
from acvf_design.sim.batch import batch_result, kernel_values, model_kernel
from acvf_design.sim.closed_loop import Unsupported, check_supported
from acvf_design.sim.loop import ClosedLoop, resolve
from acvf_design.sim.metrics import SETTLING_BAND
from acvf_design.sim.model import GRAVITY, Model, heading_course, start_heading
from acvf_design.sim.scenarios import load_scenario
from acvf_design.sim.simulate import simulate
from acvf_design.studies.registry import StudyResult, register

#: Wind speeds of the study as multiples of the airspeed, w / v_a.
RATIOS = (0.0, 0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5)
#: Directions the wind blows toward (degrees from the path's mean direction +x): tail, cross (+y), head, cross (−y).
DIRECTIONS_DEG = (0.0, 90.0, 180.0, 270.0)
#: Bank limit of the model (degrees): the heading form needs one.
BANK_LIMIT_DEG = 30.0
#: Horizon (s), RK4 step (s) and the spacing of the recorded samples (s).
DURATION_S = 60.0
DT = 0.01
SAMPLE_DT = 0.1
#: Largest drift (m; max |e| over the last half) that counts as bounded: the Table I sinusoid's amplitude.
DRIFT_LIMIT_M = 10.0
#: A run's |e| is growing when its last quarter's max exceeds this many times its third quarter's (plus the band).
GROWTH = 1.25
#: Margin (degrees) kept inside the courses a wind above the airspeed allows when the start's course is moved there.
START_MARGIN_DEG = 5.0
#: Points of the path's stretch checked by :func:`path_holdable`.
HOLD_SAMPLES = 2001
#: A ground speed below this fraction of the airspeed is taken as zero by :func:`path_holdable` (rounding).
_TINY = 1e-9
#: The Monte Carlo over the envelope: laws, ratios, directions (deg), starts, horizon (s) and step (s).
MC_LAWS = ("proposed", "npfg", "gvf", "l1")
MC_RATIOS = (0.0, 0.5, 1.0, 1.25, 1.5)
MC_DIRECTIONS_DEG = (0.0, 90.0, 180.0)
MC_STARTS = 8
MC_DURATION_S = 20.0
MC_DT = 0.01
#: The failure text of a batch start whose course the wind does not allow (what the Monte Carlo counts apart).
_REFUSED = "cannot be flown in this wind"


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def feasible_course(chi: float, airspeed: float, wind_speed: float, wind_direction: float, margin_deg: float = START_MARGIN_DEG) -> float:
    """The course nearest ``chi`` that the wind lets the vehicle fly with a ground speed above zero.

    Below the airspeed every course is flown, so ``chi`` itself. From the airspeed up the courses flown are
    those within asin(v_a / w) of the wind's direction (90° at w = v_a); a course outside is moved to that
    cone's edge less ``margin_deg``.

    Parameters
    ----------
    chi
        The course asked for (rad).
    airspeed
        v_a (m/s).
    wind_speed
        w (m/s).
    wind_direction
        The direction the wind blows toward (rad).
    margin_deg
        Degrees kept inside the cone's edge.

    Returns
    -------
    float
        The course (rad).

    Raises
    ------
    ParameterError
        When the margin leaves no course (a wind far above the airspeed).

    Examples
    --------
    >>> import math
    >>> feasible_course(0.3, 10.0, 5.0, math.pi)  # below the airspeed: unchanged
    0.3
    >>> round(math.degrees(feasible_course(math.pi / 2, 10.0, 15.0, 0.0)), 3)  # asin(10/15) = 41.81 deg, less 5 deg
    36.81
    """
    if wind_speed < airspeed:
        return chi
    half = math.asin(airspeed / wind_speed) if wind_speed > airspeed else math.pi / 2
    edge = half - math.radians(margin_deg)
    if edge <= 0:
        raise ParameterError(f"a {wind_speed:g} m/s wind at {airspeed:g} m/s airspeed leaves no course within {margin_deg:g} deg of its edge")
    delta = _wrap(chi - wind_direction)
    if abs(delta) <= edge:
        return chi
    return _wrap(wind_direction + math.copysign(edge, delta))


def path_holdable(
    spec: PathSpec, xs: np.ndarray, airspeed: float, wind_x: float, wind_y: float, bank_limit: float
) -> tuple[str | None, str]:
    """Whether a vehicle of the model could fly the explicit path exactly at the abscissae ``xs``, and which way.

    At each x the path's course (forward: along +x; backward: the opposite) must be one the wind allows with a
    ground speed v_g > 0 (of either heading that gives it), and its curvature κ must be flown within the bank
    limit: v_g² |κ| ≤ g tan φ_max |cos(χ − ψ)|, the coordinated turn of the model. A necessary condition for a
    bounded drift for ever, not a sufficient one.

    Parameters
    ----------
    spec
        An explicit path y = f(x).
    xs
        The abscissae checked (m).
    airspeed
        v_a (m/s).
    wind_x, wind_y
        The wind (m/s).
    bank_limit
        φ_max (rad).

    Returns
    -------
    tuple
        (``"forward"``, ``"backward"`` or ``None``; ``""`` or the one-line reason neither way holds).

    Examples
    --------
    >>> import math, numpy as np
    >>> from acvf_design.paths import parse_path
    >>> spec, xs = parse_path("10*sin(0.05*x)"), np.linspace(0.0, 200.0, 401)
    >>> path_holdable(spec, xs, 10.0, 0.0, 0.0, math.radians(30))
    ('forward', '')
    >>> path_holdable(spec, xs, 10.0, -15.0, 0.0, math.radians(30))  # 1.5 v_a against it: only backwards
    ('backward', '')
    >>> path_holdable(spec, xs, 10.0, 0.0, 12.0, math.radians(30))[1]
    'forward: the cross wind exceeds the airspeed at x = 0; backward: the cross wind exceeds the airspeed at x = 0'
    """
    geo = spec.evaluate(np.asarray(xs, dtype=float))
    slope, bend = geo["df"], geo["d2f"]
    kappa = np.abs(bend) / (1.0 + slope**2) ** 1.5
    theta = np.arctan(slope)
    limit = math.tan(bank_limit)
    reasons = []
    for name, chi in (("forward", theta), ("backward", theta + math.pi)):
        c, s = np.cos(chi), np.sin(chi)
        cross = wind_x * s - wind_y * c
        along = wind_x * c + wind_y * s
        square = airspeed**2 - cross**2
        root = np.sqrt(np.maximum(square, 0.0))
        need = np.full(np.shape(xs), np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            for v_g in (along + root, along - root):
                bank = np.where((square > 0) & (v_g > _TINY * airspeed), v_g**2 * kappa * airspeed / (GRAVITY * root), np.inf)
                need = np.fmin(need, np.where(np.isnan(bank), np.inf, bank))
        bad = ~(need <= limit)
        if not np.any(bad):
            return name, ""
        no_course = bad & ~np.isfinite(need)
        if np.any(no_course):  # the first x where the wind allows no course along the path
            i = int(np.argmax(no_course))
            why = "the cross wind exceeds the airspeed" if square[i] <= 0 else "the wind against it is at least the airspeed"
            reasons.append(f"{name}: {why} at x = {float(xs[i]):.4g}")
        else:  # the largest bank the path's curvature asks for
            i = int(np.argmax(need))
            reasons.append(f"{name}: it needs a bank of {math.degrees(math.atan(need[i])):.3g} deg at x = {float(xs[i]):.4g}")
    return None, "; ".join(reasons)


@dataclass(frozen=True)
class EnvelopeRun:
    """One law in one wind from the study's start (see the module docstring for each number).

    Attributes
    ----------
    law
        The law.
    ratio
        w / v_a.
    direction_deg
        The direction the wind blows toward (degrees).
    start_course_deg
        The start's course (degrees).
    drift_m
        Max |e| over the last half (m); ``None`` for a failed run.
    growth
        Max |e| of the last quarter over that of the third quarter; ``None`` for a failed run.
    growing
        e keeps one sign over the last quarter, whose max |e| is above :data:`GROWTH` times the third quarter's plus
        the settling band.
    progress_mps
        Mean ground speed along +x over the last half (m/s); ``None`` for a failed run.
    tail
        The class of the tail: ``settled``, ``failed``, ``drifting off``, ``oscillating`` or ``offset``.
    failure
        The one-line reason of a failed run, else ``None``.
    drift_limit_m
        The drift that still counts as bounded (m).

    Examples
    --------
    >>> run = EnvelopeRun("proposed", 1.5, 180.0, 143.2, 3.0, 1.0, False, -4.0, "oscillating", None, 10.0)
    >>> run.bounded, run.blown_back
    (True, True)
    """

    law: str
    ratio: float
    direction_deg: float
    start_course_deg: float
    drift_m: float | None
    growth: float | None
    growing: bool
    progress_mps: float | None
    tail: str
    failure: str | None
    drift_limit_m: float = DRIFT_LIMIT_M

    @property
    def bounded(self) -> bool:
        """Flown to the end with drift ≤ the limit and not growing."""
        return self.failure is None and self.drift_m is not None and self.drift_m <= self.drift_limit_m and not self.growing

    @property
    def blown_back(self) -> bool:
        """The mean ground speed along +x over the last half is negative."""
        return self.progress_mps is not None and self.progress_mps < 0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form, with :attr:`bounded` and :attr:`blown_back`.

        Returns
        -------
        dict
            The fields by name.

        Examples
        --------
        >>> EnvelopeRun("gvf", 0.0, 0.0, 26.6, None, None, False, None, "failed", "undefined", 10.0).to_dict()["bounded"]
        False
        """
        return {
            "law": self.law,
            "ratio": self.ratio,
            "direction_deg": self.direction_deg,
            "start_course_deg": self.start_course_deg,
            "drift_m": self.drift_m,
            "growth": self.growth,
            "growing": self.growing,
            "progress_mps": self.progress_mps,
            "tail": self.tail,
            "failure": self.failure,
            "bounded": self.bounded,
            "blown_back": self.blown_back,
        }


@dataclass(repr=False)
class WindEnvelope:
    """Every law in every wind of the study (see the module docstring).

    Attributes
    ----------
    path
        The path's text.
    airspeed
        v_a (m/s).
    bank_limit_deg
        φ_max (degrees).
    ratios
        w / v_a of the winds.
    directions_deg
        Their directions (degrees, toward).
    duration, dt, sample_dt
        Horizon, RK4 step and sample spacing (s).
    start
        The start's position (m) and the course asked for (rad), before :func:`feasible_course`.
    laws
        The laws flown (those derived on the path).
    runs
        Every run, law by law.
    holdable
        ``{(ratio, direction_deg): ("forward" | "backward" | None, reason)}`` from :func:`path_holdable`.
    errors
        ``{law: why}`` for the laws that could not be flown on the path at all.

    Examples
    --------
    >>> env = wind_envelope("10*sin(0.05*x)", ["proposed"], ratios=(0.0, 1.5), directions_deg=(90.0,), duration=2.0, dt=0.02)
    >>> [(r.ratio, r.failure) for r in env.runs], env.holdable[(1.5, 90.0)][0]  # a cross wind above v_a: no way to hold it
    ([(0.0, None), (1.5, None)], None)
    """

    path: str
    airspeed: float
    bank_limit_deg: float
    ratios: tuple[float, ...]
    directions_deg: tuple[float, ...]
    duration: float
    dt: float
    sample_dt: float
    start: tuple[float, float, float]
    laws: list[str]
    runs: list[EnvelopeRun]
    holdable: dict[tuple[float, float], tuple[str | None, str]]
    errors: dict[str, str] = field(default_factory=dict)

    def run(self, law: str, ratio: float, direction_deg: float) -> EnvelopeRun:
        """The run of ``law`` in the wind (``ratio``, ``direction_deg``).

        Parameters
        ----------
        law
            A law of :attr:`laws`.
        ratio
            A ratio of :attr:`ratios`.
        direction_deg
            A direction of :attr:`directions_deg`.

        Returns
        -------
        EnvelopeRun
            The run.

        Examples
        --------
        >>> env = wind_envelope("10*sin(0.05*x)", ["proposed"], ratios=(0.5,), directions_deg=(90.0,), duration=1.0, dt=0.05)
        >>> env.run("proposed", 0.5, 90.0).law
        'proposed'
        """
        return next(r for r in self.runs if r.law == law and r.ratio == ratio and r.direction_deg == direction_deg)

    def worst(self, law: str, ratio: float) -> dict[str, Any]:
        """``law`` at ``ratio`` over every direction: the largest drift and where, and the failures.

        Parameters
        ----------
        law
            A law of :attr:`laws`.
        ratio
            A ratio of :attr:`ratios`.

        Returns
        -------
        dict
            ``ratio``, ``drift_m`` (the largest over the runs flown to the end; None if none was), ``direction_deg``
            (where), ``bounded`` (in every direction), ``blown_back_directions_deg``, ``failures``
            (``[{direction_deg, reason}]``).

        Examples
        --------
        >>> env = wind_envelope("10*sin(0.05*x)", ["proposed"], ratios=(0.0,), directions_deg=(0.0, 90.0), duration=1.0, dt=0.05)
        >>> sorted(env.worst("proposed", 0.0))
        ['blown_back_directions_deg', 'bounded', 'direction_deg', 'drift_m', 'failures', 'ratio']
        """
        runs = [self.run(law, ratio, d) for d in self.directions_deg]
        flown = [r for r in runs if r.drift_m is not None]
        top = max(flown, key=lambda r: r.drift_m or 0.0) if flown else None
        return {
            "ratio": ratio,
            "drift_m": None if top is None else top.drift_m,
            "direction_deg": None if top is None else top.direction_deg,
            "bounded": all(r.bounded for r in runs),
            "blown_back_directions_deg": [r.direction_deg for r in runs if r.blown_back],
            "failures": [{"direction_deg": r.direction_deg, "reason": r.failure} for r in runs if r.failure is not None],
        }

    def bounded_up_to(self, law: str) -> float | None:
        """The largest ratio up to which ``law`` keeps a bounded drift in every direction (None: not even the first).

        Parameters
        ----------
        law
            A law of :attr:`laws`.

        Returns
        -------
        float or None
            A ratio of :attr:`ratios`.

        Examples
        --------
        >>> env = wind_envelope("10*sin(0.05*x)", ["proposed"], ratios=(0.0, 0.25), directions_deg=(0.0,), start=(0.0, 0.0), duration=2.0)
        >>> env.bounded_up_to("proposed")  # a start on the path
        0.25
        """
        best = None
        for ratio in sorted(self.ratios):
            if not self.worst(law, ratio)["bounded"]:
                break
            best = ratio
        return best

    def verdict(self, law: str) -> dict[str, Any]:
        """What the section says of ``law``: bounded up to which ratio, in how many of the holdable winds, and the drift at the top.

        Parameters
        ----------
        law
            A law of :attr:`laws`.

        Returns
        -------
        dict
            ``bounded_up_to`` (:meth:`bounded_up_to`), ``bounded_everywhere``, ``holdable_winds`` and
            ``bounded_in_holdable`` (counts over the winds where :func:`path_holdable` holds), ``bounded_beyond_holdable``
            (bounded runs in winds where it does not), ``top_ratio`` and its ``worst`` (:meth:`worst`), and ``failed`` runs.

        Examples
        --------
        >>> env = wind_envelope("10*sin(0.05*x)", ["proposed"], ratios=(0.0,), directions_deg=(0.0,), duration=2.0, dt=0.05)
        >>> env.verdict("proposed")["holdable_winds"]
        1
        """
        runs = [r for r in self.runs if r.law == law]
        holdable = [r for r in runs if self.holdable[(r.ratio, r.direction_deg)][0] is not None]
        beyond = [r for r in runs if self.holdable[(r.ratio, r.direction_deg)][0] is None]
        top = max(self.ratios)
        return {
            "bounded_up_to": self.bounded_up_to(law),
            "bounded_everywhere": all(r.bounded for r in runs),
            "holdable_winds": len(holdable),
            "bounded_in_holdable": sum(r.bounded for r in holdable),
            "bounded_beyond_holdable": sum(r.bounded for r in beyond),
            "top_ratio": top,
            "worst_at_top": self.worst(law, top),
            "failed": sum(r.failure is not None for r in runs),
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the set-up, every run, the worst per law and ratio, each wind's holdability and the verdicts.

        Returns
        -------
        dict
            ``runs``, ``worst`` (``{law: [per ratio]}``), ``holdable`` (one entry per wind), ``verdicts`` (``{law: ...}``),
            and the set-up.

        Examples
        --------
        >>> env = wind_envelope("10*sin(0.05*x)", ["proposed"], ratios=(0.0,), directions_deg=(0.0,), duration=1.0, dt=0.05)
        >>> sorted(env.to_dict()["worst"]), env.to_dict()["drift_limit_m"]
        (['proposed'], 10.0)
        """
        x0, y0, chi0 = self.start
        return {
            "path": self.path,
            "airspeed": self.airspeed,
            "bank_limit_deg": self.bank_limit_deg,
            "ratios": list(self.ratios),
            "directions_deg": list(self.directions_deg),
            "duration_s": self.duration,
            "dt": self.dt,
            "sample_dt": self.sample_dt,
            "start": {"x": x0, "y": y0, "chi_deg": math.degrees(chi0)},
            "drift_limit_m": DRIFT_LIMIT_M,
            "growth_limit": GROWTH,
            "band_m": SETTLING_BAND,
            "laws": list(self.laws),
            "runs": [r.to_dict() for r in self.runs],
            "worst": {law: [self.worst(law, ratio) for ratio in self.ratios] for law in self.laws},
            "holdable": [
                {"ratio": ratio, "direction_deg": d, "wind_speed": ratio * self.airspeed, "holdable": way, "reason": why}
                for (ratio, d), (way, why) in self.holdable.items()
            ],
            "verdicts": {law: self.verdict(law) for law in self.laws},
            "errors": dict(self.errors),
        }

    def plot(self) -> Any:
        """Worst drift over the directions against w / v_a per law (log scale), and the least along-track progress.

        Returns
        -------
        matplotlib.figure.Figure
            The figure.

        Examples
        --------
        >>> import matplotlib.pyplot as plt
        >>> env = wind_envelope("10*sin(0.05*x)", ["proposed"], ratios=(0.0, 1.5), directions_deg=(0.0,), duration=1.0, dt=0.05)
        >>> fig = env.plot()
        >>> len(fig.axes)
        2
        >>> plt.close(fig)
        """
        import matplotlib.pyplot as plt

        from acvf_design.sim.plotting import law_color

        fig, (left, right) = plt.subplots(1, 2, figsize=(10.0, 3.8))
        floor = 1e-3
        for law in self.laws:
            worst = [self.worst(law, r) for r in self.ratios]
            drift = np.array([np.nan if w["drift_m"] is None else max(w["drift_m"], floor) for w in worst])
            left.plot(self.ratios, drift, marker="o", ms=3.5, lw=1.4, color=law_color(law), label=law)
            progress = []
            for r in self.ratios:
                values = [self.run(law, r, d).progress_mps for d in self.directions_deg]
                known = [v for v in values if v is not None]
                progress.append(min(known) if known else np.nan)
            right.plot(self.ratios, progress, marker="o", ms=3.5, lw=1.4, color=law_color(law), label=law)
        left.axhline(DRIFT_LIMIT_M, color="k", ls="--", lw=0.8)
        left.set_yscale("log")
        left.set_ylabel("worst drift over directions (m)")
        right.axhline(0.0, color="k", lw=0.8)
        right.set_ylabel("least progress along +x (m/s)")
        for a in (left, right):
            a.axvline(1.0, color="0.5", ls=":", lw=0.8)
            a.set_xlabel("w / v_a")
            a.grid(True, alpha=0.3)
        left.legend(fontsize=7, ncol=2, frameon=False)
        fig.suptitle(
            f"y = {self.path}, v_a = {self.airspeed:g} m/s, bank limit {self.bank_limit_deg:g}°, "
            f"{self.duration:g} s, winds toward {', '.join(f'{d:g}°' for d in self.directions_deg)}",
            fontsize=9,
        )
        fig.tight_layout(rect=(0, 0, 1, 0.94))
        return fig


def _fly(
    derivation: Any, model: Model, start: tuple[float, float, float], n_steps: int, dt: float, stride: int
) -> tuple[np.ndarray | None, np.ndarray | None, str | None, bool]:
    """``(x, y, failure, settled)`` of one run, sampled every ``stride`` steps: the compiled kernel, else :func:`simulate`."""
    marks = np.unique(np.concatenate([np.arange(0, n_steps + 1, stride), [n_steps]])).astype(int)
    loop = ClosedLoop(derivation, model, {})
    try:
        check_supported(derivation, allow_state=True)
        kernel = model_kernel(derivation, model)
    except (Unsupported, CompilerUnavailable):
        try:
            result = simulate(derivation, start=start, model=model, duration=n_steps * dt, dt=dt, record_dt=stride * dt)
        except AcvfError as exc:
            return None, None, " ".join(str(exc).split()), False
        t = result.history["t"]
        keep = np.isin(np.round(t / dt).astype(int), marks)
        return result.history["x"][keep], result.history["y"][keep], None, result.metrics.settled
    angle = start_heading(start[2], loop.airspeed, loop.wind_x, loop.wind_y) if loop.heading else start[2]
    state = kernel.run(np.array([(start[0], start[1], angle)]), kernel_values(loop), n_steps, dt, threads=1, record_at=marks)
    course = heading_course(state["psi"], loop.airspeed, loop.wind_x, loop.wind_y)[0] if loop.heading else None
    batch = batch_result(derivation, state, n_steps, dt, course)
    metrics = batch.metrics[0]
    if metrics is None:
        return None, None, f"law {derivation.law.name!r}: {batch.failures[0]}", False
    assert state.recorded is not None
    rec = state.recorded[:, 0, :]
    return rec[:, 0].copy(), rec[:, 1].copy(), None, bool(metrics.settled)


def _measure(spec: PathSpec, x: np.ndarray, y: np.ndarray, duration: float, settled: bool) -> dict[str, Any]:
    """Drift, growth, progress and the tail class of a run sampled at ``x``, ``y`` (evenly over ``duration``)."""
    e = spec.evaluate(x)["f"] - y
    m = e.size
    half, quarter = m // 2, m - m // 4
    drift = float(np.max(np.abs(e[half:])))
    q3 = float(np.max(np.abs(e[half:quarter]))) if quarter > half else drift
    q4 = float(np.max(np.abs(e[quarter:])))
    one_sided = bool(np.all(e[quarter:] > 0) or np.all(e[quarter:] < 0))
    growing = one_sided and q4 > GROWTH * q3 + SETTLING_BAND
    if settled:
        tail = "settled"
    elif growing:
        tail = "drifting off"
    elif np.any(np.signbit(e[half + 1 :]) != np.signbit(e[half:-1])):
        tail = "oscillating"
    else:
        tail = "offset"
    elapsed = duration * (m - 1 - half) / (m - 1)
    return {
        "drift_m": drift,
        "growth": q4 / q3 if q3 > 0 else None,
        "growing": bool(growing),
        "progress_mps": float((x[-1] - x[half]) / elapsed),
        "tail": tail,
    }


def wind_envelope(
    path: PathSpec | str,
    laws: Sequence[str] | None = None,
    airspeed: float = 10.0,
    ratios: Sequence[float] = RATIOS,
    directions_deg: Sequence[float] = DIRECTIONS_DEG,
    bank_limit_deg: float = BANK_LIMIT_DEG,
    start: tuple[float, float] | None = None,
    duration: float = DURATION_S,
    dt: float = DT,
    sample_dt: float = SAMPLE_DT,
) -> WindEnvelope:
    """Fly every law of ``laws`` in every wind of ``ratios`` × ``directions_deg`` from one start and measure each run.

    Parameters
    ----------
    path
        An explicit path y = f(x) (its mean direction is +x).
    laws
        Law names; default every registered law.
    airspeed
        v_a (m/s).
    ratios
        Wind speeds as multiples of the airspeed, each in [0, 1.5].
    directions_deg
        Directions the wind blows toward (degrees from +x).
    bank_limit_deg
        φ_max (degrees, in (0, 90)).
    start
        The start's position (x, y) in m; default the Table I start's (−100, −20). Its course is the path's
        tangent there, moved by :func:`feasible_course` where the wind does not allow it.
    duration
        Horizon (s).
    dt
        RK4 step (s).
    sample_dt
        Spacing of the samples the drift is read from (s, rounded to whole steps).

    Returns
    -------
    WindEnvelope
        Every run; a law that cannot be derived on the path is listed in ``errors``.

    Raises
    ------
    ParameterError
        For a curve (the envelope is measured along +x of y = f(x)), bad timing, or a wind the model refuses.

    Examples
    --------
    >>> env = wind_envelope("10*sin(0.05*x)", ["proposed"], ratios=(1.25,), directions_deg=(180.0,), duration=4.0, dt=0.02)
    >>> run = env.runs[0]
    >>> round(run.start_course_deg, 2), run.blown_back  # the tangent (8.07 deg) moved to within asin(10/12.5) - 5 deg of 180 deg
    (131.87, True)
    """
    spec = parse_path(path) if isinstance(path, str) else path
    if spec.is_curve:
        raise ParameterError("the wind envelope measures the drift from an explicit path y = f(x) along +x; this path is a curve")
    if not (math.isfinite(duration) and duration > 0 and math.isfinite(dt) and 0 < dt <= duration):
        raise ParameterError(f"the envelope needs 0 < dt <= duration, got dt = {dt:g} s, duration = {duration:g} s")
    laws = list(law_names() if laws is None else laws)
    x0, y0 = (-100.0, -20.0) if start is None else (float(start[0]), float(start[1]))
    chi0 = math.atan(float(spec.evaluate(np.array([x0]))["df"][0]))
    bank = math.radians(bank_limit_deg)
    n_steps = int(round(duration / dt))
    stride = max(1, int(round(sample_dt / dt)))
    winds = [(float(r), float(d)) for r in ratios for d in directions_deg]
    models = {w: Model(airspeed, w[0] * airspeed, math.radians(w[1]), bank_limit=bank) for w in winds}
    courses = {w: feasible_course(chi0, airspeed, m.wind_speed, m.wind_direction) for w, m in models.items()}
    reach: dict[tuple[float, float], list[float]] = {w: [x0, x0] for w in winds}
    runs: list[EnvelopeRun] = []
    errors: dict[str, str] = {}
    for law in laws:
        try:
            derivation = resolve(spec, law)
        except AcvfError as exc:
            errors[law] = " ".join(str(exc).split())
            continue
        calm: dict[str, Any] | None = None  # calm air: one run serves every direction
        for w in winds:
            start_state = (x0, y0, courses[w])
            if w[0] == 0.0 and calm is not None:
                measured = calm
            else:
                x, y, failure, settled = _fly(derivation, models[w], start_state, n_steps, dt, stride)
                if failure is None and x is not None and y is not None:
                    measured = {**_measure(spec, x, y, n_steps * dt, settled), "failure": None}
                    reach[w] = [min(reach[w][0], float(np.min(x))), max(reach[w][1], float(np.max(x)))]
                else:
                    measured = {"drift_m": None, "growth": None, "growing": False, "progress_mps": None, "tail": "failed", "failure": failure}
                if w[0] == 0.0:
                    calm = measured
            runs.append(EnvelopeRun(law, w[0], w[1], math.degrees(courses[w]), drift_limit_m=DRIFT_LIMIT_M, **measured))
    holdable: dict[tuple[float, float], tuple[str | None, str]] = {}
    span = airspeed * n_steps * dt
    for w in winds:
        try:  # x0 ± v_a T, or where the path is not defined on all of it, the stretch the runs covered
            holdable[w] = path_holdable(spec, np.linspace(x0 - span, x0 + span, HOLD_SAMPLES), airspeed, *models[w].wind, bank)
        except AcvfError:
            try:
                holdable[w] = path_holdable(spec, np.linspace(reach[w][0], reach[w][1], HOLD_SAMPLES), airspeed, *models[w].wind, bank)
            except AcvfError as exc:
                holdable[w] = (None, " ".join(str(exc).split()))
    return WindEnvelope(
        path=spec.text,
        airspeed=float(airspeed),
        bank_limit_deg=float(bank_limit_deg),
        ratios=tuple(float(r) for r in ratios),
        directions_deg=tuple(float(d) for d in directions_deg),
        duration=n_steps * dt,
        dt=float(dt),
        sample_dt=stride * dt,
        start=(x0, y0, chi0),
        laws=[law for law in laws if law not in errors],
        runs=runs,
        holdable=holdable,
        errors=errors,
    )


def envelope_montecarlo(
    path: PathSpec | str,
    laws: Sequence[str] = MC_LAWS,
    airspeed: float = 10.0,
    ratios: Sequence[float] = MC_RATIOS,
    directions_deg: Sequence[float] = MC_DIRECTIONS_DEG,
    bank_limit_deg: float = BANK_LIMIT_DEG,
    starts: int = MC_STARTS,
    duration: float = MC_DURATION_S,
    dt: float = MC_DT,
) -> dict[str, Any]:
    """The per-law Monte Carlo over w / v_a (the stability map's start box and seed), bank-limited, summarised per law and wind.

    Parameters
    ----------
    path
        An explicit path y = f(x).
    laws
        Law names.
    airspeed
        v_a (m/s).
    ratios
        w / v_a of the winds (0: calm air, once).
    directions_deg
        Directions the winds blow toward (degrees).
    bank_limit_deg
        φ_max (degrees).
    starts
        Sobol starts per law and wind.
    duration
        Horizon (s).
    dt
        RK4 step (s).

    Returns
    -------
    dict
        The Monte Carlo's set-up and ``rows``: per law and wind the ``ratio``, ``direction_deg``, ``settled`` starts, ``refused`` starts
        (a course the wind does not allow), ``failed`` (other failures, with ``reasons``) and ``settled_of_flown``.

    Examples
    --------
    >>> mc = envelope_montecarlo("10*sin(0.05*x)", ["proposed"], ratios=(0.0, 1.5), directions_deg=(90.0,), starts=4, duration=1.0, dt=0.05)
    >>> [(row["ratio"], row["starts"]) for row in mc["rows"]]
    [(0.0, 4), (1.5, 4)]
    """
    from acvf_design.studies.montecarlo_laws import BOX, SEED

    winds = [(0.0, 0.0)] if 0.0 in ratios else []
    winds += [(r * airspeed, math.radians(d)) for r in ratios if r > 0 for d in directions_deg]
    model = Model(airspeed, 0.0, 0.0, bank_limit=math.radians(bank_limit_deg))
    with warnings.catch_warnings(), np.errstate(invalid="ignore"):  # a path tangent the wind does not allow has no ground speed
        warnings.simplefilter("ignore", RuntimeWarning)
        mc = monte_carlo_laws(path, laws, model, winds, BOX, n=starts, duration=duration, dt=dt, seed=SEED, extend=1.0, histories=0)
    rows = []
    for r in mc.runs:
        refused = sum(1 for f in r.failures if f is not None and _REFUSED in f)
        others = [f for f in r.failures if f is not None and _REFUSED not in f]
        settled = int(np.sum(r.settled))
        flown = mc.n - refused
        rows.append(
            {
                "law": r.law,
                "ratio": r.wind.speed / airspeed,
                "direction_deg": math.degrees(r.wind.direction),
                "wind": r.wind.label,
                "starts": mc.n,
                "settled": settled,
                "refused": refused,
                "failed": len(others),
                "reasons": sorted(set(others)),
                "settled_of_flown": settled / flown if flown else None,
            }
        )
    return {
        "path": mc.path,
        "airspeed": airspeed,
        "bank_limit_deg": bank_limit_deg,
        "box": mc.box,
        "starts": mc.n,
        "seed": mc.seed,
        "duration_s": mc.duration,
        "dt": mc.dt,
        "errors": mc.errors,
        "rows": rows,
    }


@register("wind_envelope")
def wind_envelope_study(
    laws: Sequence[str] | None = None,
    ratios: Sequence[float] = RATIOS,
    directions_deg: Sequence[float] = DIRECTIONS_DEG,
    bank_limit_deg: float = BANK_LIMIT_DEG,
    duration: float | None = None,
    dt: float | None = None,
    path: PathSpec | str | None = None,
    airspeed: float | None = None,
    montecarlo: bool = True,
) -> StudyResult:
    """Every law in winds up to 1.5 × the airspeed (heading form, bank-limited): drift, progress, tail and the Monte Carlo.

    Parameters
    ----------
    laws
        Law names; default every registered law (the Monte Carlo flies those of :data:`MC_LAWS` among them).
    ratios
        w / v_a of the winds.
    directions_deg
        Directions the winds blow toward (degrees).
    bank_limit_deg
        φ_max (degrees).
    duration
        Horizon (s); default :data:`DURATION_S`.
    dt
        RK4 step (s); default :data:`DT`.
    path
        The path; default the Table I sinusoid.
    airspeed
        v_a (m/s); default the Table I scenario's.
    montecarlo
        Also fly :func:`envelope_montecarlo`.

    Returns
    -------
    StudyResult
        ``wind_envelope.json`` (the envelope's :meth:`WindEnvelope.to_dict` and ``montecarlo``), one CSV row per law and
        wind, and the figure ``wind_envelope.png``.

    Examples
    --------
    >>> result = wind_envelope_study(["proposed"], ratios=(0.0, 1.5), directions_deg=(0.0,), duration=1.0, dt=0.05, montecarlo=False)
    >>> len(result.rows), sorted(result.figures)
    (2, ['wind_envelope'])
    >>> result.close()
    """
    sc = load_scenario("table1")
    path = sc.path if path is None else path
    airspeed = sc.model.airspeed if airspeed is None else float(airspeed)
    env = wind_envelope(
        path, laws, airspeed, ratios, directions_deg, bank_limit_deg, (sc.start[0], sc.start[1]), duration or DURATION_S, dt or DT
    )
    data = env.to_dict()
    if montecarlo:
        mc_laws = [law for law in MC_LAWS if law in env.laws] or env.laws[:1]
        data["montecarlo"] = envelope_montecarlo(path, mc_laws, airspeed, bank_limit_deg=bank_limit_deg)
    rows = [
        {**r.to_dict(), "holdable": env.holdable[(r.ratio, r.direction_deg)][0] or "no"}
        for r in env.runs
    ]
    return StudyResult("wind_envelope", data, rows=rows, figures={"wind_envelope": env.plot()})


__all__ = [
    "BANK_LIMIT_DEG",
    "DIRECTIONS_DEG",
    "DRIFT_LIMIT_M",
    "DT",
    "DURATION_S",
    "GROWTH",
    "HOLD_SAMPLES",
    "MC_DIRECTIONS_DEG",
    "MC_DT",
    "MC_DURATION_S",
    "MC_LAWS",
    "MC_RATIOS",
    "MC_STARTS",
    "RATIOS",
    "SAMPLE_DT",
    "START_MARGIN_DEG",
    "EnvelopeRun",
    "WindEnvelope",
    "envelope_montecarlo",
    "feasible_course",
    "path_holdable",
    "wind_envelope",
    "wind_envelope_study",
]
