"""Fly a law on a path on a JSBSim airframe, with the kinematic run from the same start beside it.

The guidance is evaluated by the **generated code** a user would embed (by default the compiled C, called
through ctypes: :func:`acvf_design.codegen.load.load_program` with ``backend="compiled"``) at
``guidance_rate`` (50 Hz), JSBSim steps at ``fdm_rate`` (100 Hz). The law's course-rate command
χ̇_c = α(χ_c − χ) becomes the bank of a coordinated turn, φ_c = atan(v_g χ̇_c / (g cos(χ − ψ))), limited to
φ_max (:func:`acvf_design.sim.model.bank_command`, the conversion of the bank-limited kinematic model), and
the inner loop of :mod:`acvf_design.sixdof.inner_loop` flies it. The aircraft is trimmed in the steady wind
at the start state (:mod:`acvf_design.sixdof.trim`); turbulence is JSBSim's own MIL-F-8785C Dryden model.
Every frame conversion is in :mod:`acvf_design.sixdof.jsbsim_frame`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from acvf_design.codegen.load import load_program
from acvf_design.errors import InfeasibleError, ParameterError
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec, parse_path
from acvf_design.sim.limits import BYTES_PER_STEP, MAX_STEPS_ENV, max_steps
from acvf_design.sim.loop import check_params, raise_undefined, resolve
from acvf_design.sim.model import Model, bank_command, crab_cosine
from acvf_design.sim.simulate import simulate
from acvf_design.sixdof.aircraft import open_fdm
from acvf_design.sixdof.identification import RollIdentification, identify
from acvf_design.sixdof.inner_loop import InnerLoop, InnerLoopGains
from acvf_design.sixdof.jsbsim_frame import FT, bank_from_roll, fly_commands, read_state, roll_from_bank, wrap
from acvf_design.sixdof.outcome import FlightResult, classify_run, run_metrics
from acvf_design.sixdof.scaling import auto_scale, scale_params, scale_path, scale_start, time_scale
from acvf_design.sixdof.trim import trim
from acvf_design.workload import human_bytes

#: Turbulence levels: ``{name: (MIL-F-8785C wind speed at 20 ft, kt; probability-of-exceedance index)}``.
TURBULENCE = {"none": None, "light": (15.0, 3), "moderate": (30.0, 4), "severe": (45.0, 6)}
#: JSBSim's ``atmosphere/turb-type`` of the MIL-F-8785C Dryden model.
TURB_TYPE_MILSPEC_DRYDEN = 3
#: The kinematic run's RK4 step, s (the ±2 m and ±5 m metrics are converged at it).
KINEMATIC_DT = 0.01
#: Below this height above the ground (m) a run is stopped: the airframe is not flying the path any more.
MIN_HEIGHT = 20.0


def check_flight_steps(duration: float, guidance_rate: float, fdm_rate: float, limit: int | None = None, *, kinematic: bool = True) -> None:
    """Refuse a flight whose steps are above the step limit, before any work, with its memory.

    The flight is JSBSim's ``duration × fdm_rate`` steps, the guidance's ``duration × guidance_rate``
    recorded samples and the kinematic run's ``duration / KINEMATIC_DT`` recorded RK4 steps; the larger
    step count is held against :func:`acvf_design.sim.limits.max_steps` (``limit``, else
    ``$ACVF_MAX_STEPS``, else one million).

    Parameters
    ----------
    duration
        Flight time, s.
    guidance_rate, fdm_rate
        Hz of the guidance and of JSBSim.
    limit
        The step limit (``acvf fly --max-steps N``); ``None`` for the environment's or the default.
    kinematic
        Whether the kinematic run beside it is flown (and counted).

    Raises
    ------
    ParameterError
        When the flight is above the limit (naming its steps, its memory and how to raise the limit).

    Examples
    --------
    >>> check_flight_steps(60.0, 50.0, 100.0)
    >>> check_flight_steps(1e9, 50.0, 100.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: a flight of 1e+09 s: 1e+11 JSBSim steps at 100 Hz and ... above the limit of 1000000 steps; ...
    """
    allowed = max_steps(limit)
    fdm_steps = duration * fdm_rate
    kin_steps = duration / KINEMATIC_DT if kinematic else 0.0
    if max(fdm_steps, kin_steps) <= allowed:
        return
    memory = (duration * guidance_rate + 1) * len(_RECORDED) * 8 + (kin_steps + 1) * BYTES_PER_STEP * kinematic
    kin = f" and {kin_steps:.4g} kinematic RK4 steps" if kinematic else ""
    raise ParameterError(
        f"a flight of {duration:g} s: {fdm_steps:.4g} JSBSim steps at {fdm_rate:g} Hz{kin} (~{human_bytes(memory)} of histories), "
        f"above the limit of {allowed} steps; shorten the duration or raise the limit (--max-steps N or {MAX_STEPS_ENV}=N)"
    )


@dataclass(frozen=True)
class FlightSetup:
    """Where and how to fly (SI units, angles in radians).

    Attributes
    ----------
    aircraft
        A bundled model (``J3Cub``, ``c172p``, ``c172x``) or the path of an aircraft folder.
    airspeed
        Trimmed airspeed, m/s.
    wind_speed, wind_direction
        Steady wind, m/s, and the direction the air moves toward (rad, CCW from +x).
    altitude
        Altitude held, m above sea level (the terrain is at 0 m).
    duration
        Flight time, s.
    bank_limit
        φ_max, rad.
    turbulence
        ``none``, ``light``, ``moderate`` or ``severe``.
    seed
        JSBSim's random seed (turbulence repeats with it).
    guidance_rate, fdm_rate
        Hz of the guidance and inner loop, and of JSBSim.
    backend
        How the generated guidance is evaluated: ``compiled`` (C through ctypes), ``math`` or ``numpy``.
    gains
        Inner-loop gains.
    max_steps
        The step limit of the flight (:func:`check_flight_steps`); ``None``: ``$ACVF_MAX_STEPS`` or the default.

    Raises
    ------
    ParameterError
        For an airspeed, wind or bank limit the kinematic :class:`~acvf_design.sim.model.Model` refuses, an
        unknown turbulence level, a duration that is not positive and finite or shorter than one guidance
        step, rates that are not positive and finite, an altitude not above 2 × :data:`MIN_HEIGHT`, a JSBSim
        rate that is not a whole multiple of the guidance rate, or a flight above the step limit.

    Examples
    --------
    >>> setup = FlightSetup(airspeed=20.0, wind_speed=4.0, duration=30.0)
    >>> setup.aircraft, [round(w, 3) for w in setup.wind]
    ('J3Cub', [3.464, 2.0])
    >>> round(setup.to_dict()["bank_limit_deg"], 9)
    30.0
    >>> FlightSetup(guidance_rate=30.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: JSBSim rate 100 Hz must be a whole multiple of the guidance rate 30 Hz
    """

    aircraft: str = "J3Cub"
    airspeed: float = 25.0
    wind_speed: float = 5.0
    wind_direction: float = math.radians(30.0)
    altitude: float = 300.0
    duration: float = 60.0
    bank_limit: float = math.radians(30.0)
    turbulence: str = "none"
    seed: int = 0
    guidance_rate: float = 50.0
    fdm_rate: float = 100.0
    backend: str = "compiled"
    gains: InnerLoopGains = field(default_factory=InnerLoopGains)
    max_steps: int | None = None

    def __post_init__(self) -> None:
        Model(self.airspeed, self.wind_speed, self.wind_direction, bank_limit=self.bank_limit)  # the common checks
        if self.turbulence not in TURBULENCE:
            raise ParameterError(f"turbulence must be one of {', '.join(TURBULENCE)}, got {self.turbulence!r}")
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration) and self.duration > 0):
            raise ParameterError(f"duration must be a positive, finite number of seconds, got {self.duration!r}")
        if not (math.isfinite(self.guidance_rate) and math.isfinite(self.fdm_rate)):
            raise ParameterError("guidance and JSBSim rates must be finite")
        if not (math.isfinite(self.altitude) and self.altitude > 2 * MIN_HEIGHT):
            raise ParameterError(f"altitude must be above {2 * MIN_HEIGHT:g} m, got {self.altitude:g} m")
        if not (self.guidance_rate > 0 and self.fdm_rate > 0):
            raise ParameterError("guidance and JSBSim rates must be positive")
        ratio = self.fdm_rate / self.guidance_rate
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ParameterError(
                f"JSBSim rate {self.fdm_rate:g} Hz must be a whole multiple of the guidance rate {self.guidance_rate:g} Hz"
            )
        if self.duration * self.guidance_rate < 1:
            raise ParameterError(f"duration {self.duration:g} s is shorter than one guidance step ({1 / self.guidance_rate:g} s)")
        check_flight_steps(self.duration, self.guidance_rate, self.fdm_rate, self.max_steps)

    @property
    def wind(self) -> tuple[float, float]:
        """(w_x, w_y), m/s."""
        return self.wind_speed * math.cos(self.wind_direction), self.wind_speed * math.sin(self.wind_direction)

    @property
    def model(self) -> Model:
        """The bank-limited kinematic model of the same flight."""
        return Model(self.airspeed, self.wind_speed, self.wind_direction, bank_limit=self.bank_limit)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (angles in degrees; ``max_steps`` only when set)."""
        out = asdict(self)
        if out["max_steps"] is None:
            del out["max_steps"]
        out["wind_direction_deg"] = math.degrees(out.pop("wind_direction"))
        out["bank_limit_deg"] = math.degrees(out.pop("bank_limit"))
        return out


@dataclass(frozen=True)
class Scenario:
    """A law on a path from a start with its parameters, after any scaling (what both runs fly).

    Attributes
    ----------
    derivation
        The law derived on the (scaled) path.
    start
        ``(x, y, chi)``, m, m, rad.
    params
        The law parameters flown.
    scale
        The length scale applied (1 for none).
    notes
        What the scaling changed, for people.

    Examples
    --------
    >>> from acvf_design.sim.loop import resolve
    >>> sc = Scenario(resolve("10*sin(0.05*x)", "proposed"), (-100.0, -20.0, 1.5708), {"alpha": 1.0})
    >>> sc.scale, sc.notes, sc.derivation.law.name
    (1.0, (), 'proposed')
    """

    derivation: Derivation
    start: tuple[float, float, float]
    params: dict[str, float]
    scale: float = 1.0
    notes: tuple[str, ...] = ()


def scenario(
    path: PathSpec | str,
    law: Law | str,
    start: Sequence[float],
    airspeed: float,
    params: Mapping[str, float] | None = None,
    scale: float | str | None = None,
) -> Scenario:
    """The law on ``path`` from ``start``, scaled when asked: what both runs of a flight fly.

    Parameters
    ----------
    path
        The path (text or a parsed :class:`~acvf_design.paths.PathSpec`).
    law
        A registered law's name or a :class:`~acvf_design.laws.Law`.
    start
        ``(x, y, chi)``: m, m, rad.
    airspeed
        The airframe's airspeed, m/s (it sets ``s = (V/10)²`` for ``scale="auto"``).
    params
        Law parameters; with a scale they are read as the values for 10 m/s and scaled with the law's defaults.
    scale
        ``None`` (no scaling), ``"auto"`` (s = (V/10)²) or a positive length scale s.

    Returns
    -------
    Scenario
        The derivation on the (scaled) path, the (scaled) start and parameters, the scale and notes.

    Raises
    ------
    ParameterError
        For a scale that is neither ``"auto"`` nor a positive number, or a parameter the law does not have.

    Examples
    --------
    >>> sc = scenario("10*sin(0.05*x)", "proposed", (-100.0, -20.0, 1.5708), 25.0, scale="auto")
    >>> sc.scale, sc.start[:2]
    (6.25, (-625.0, -125.0))
    """
    spec = parse_path(path) if isinstance(path, str) else path
    s = 1.0
    notes: list[str] = []
    if scale is not None:
        s = auto_scale(airspeed) if scale == "auto" else float(scale)
        if not (math.isfinite(s) and s > 0):
            raise ParameterError(f"scale must be 'auto' or a positive number, got {scale!r}")
    if s != 1.0:
        scaled = scale_path(spec, s)
        notes.append(f"scaled by s = {s:.6g} (lengths x s, time x {time_scale(s):.4g}): path y = {spec.text} -> {scaled.text}")
        spec = scaled
        start = scale_start(tuple(start), s)  # type: ignore[arg-type]
    derivation = resolve(spec, law)
    program = derivation.program
    given = dict(params or {})
    full = {p.name: float(given.get(p.name, p.default)) for p in program.params if p.name not in ("w_x", "w_y")}
    unknown = set(given) - set(program.param_names)
    if unknown:
        raise ParameterError(f"law {derivation.law.name!r} has no parameter(s) {', '.join(sorted(unknown))}")
    if s != 1.0:
        full, changed = scale_params(full, {p.name: p.description for p in program.params}, s)
        notes.append("gains for dynamic similarity (k x 1/s, rates x 10/V, eps kept): " + ("; ".join(changed) or "none changed"))
    x0, y0, chi0 = (float(v) for v in start)
    return Scenario(derivation, (x0, y0, chi0), full, s, tuple(notes))


def _set_turbulence(fdm: Any, level: str) -> None:
    spec = TURBULENCE[level]
    if spec is None:
        fdm["atmosphere/turb-type"] = 0
        return
    w20_kt, severity = spec
    fdm["atmosphere/turb-type"] = TURB_TYPE_MILSPEC_DRYDEN
    fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20_kt * 1852.0 / 3600.0 / FT
    fdm["atmosphere/turbulence/milspec/severity"] = severity


_RECORDED = ("t", "x", "y", "chi", "e", "bank_cmd", "bank", "saturated", "h", "airspeed", "beta")


def fly_sixdof(sc: Scenario, setup: FlightSetup) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Fly ``sc`` on the JSBSim airframe of ``setup``.

    Parameters
    ----------
    sc
        The scenario (law on the scaled path, start, parameters).
    setup
        The airframe, wind, turbulence, rates, inner-loop gains and duration.

    Returns
    -------
    tuple of (dict of numpy.ndarray, dict)
        The histories at the guidance rate (see :class:`~acvf_design.sixdof.outcome.FlightResult`)
        and the trimmed state as a dict.

    Raises
    ------
    InfeasibleError
        When the trim fails or the airframe loses the altitude it holds (below :data:`MIN_HEIGHT`).
    PathDomainError
        When the guidance is undefined where the airframe flies.
    """
    fdm = open_fdm(setup.aircraft, 1.0 / setup.fdm_rate)
    fdm["simulation/randomseed"] = int(setup.seed)
    x0, y0, chi0 = sc.start
    wx, wy = setup.wind
    state_trim = trim(fdm, setup.airspeed, (wx, wy), chi0, setup.altitude)
    if math.hypot(state_trim.wind[0] - wx, state_trim.wind[1] - wy) > 0.05:
        raise InfeasibleError(f"JSBSim holds wind {state_trim.wind} m/s after the trim, not the {(wx, wy)} asked for")
    _set_turbulence(fdm, setup.turbulence)
    origin = (fdm["position/lat-gc-rad"], fdm["position/long-gc-rad"], x0, y0)
    guidance = load_program(sc.derivation.program, backend=setup.backend)
    params = check_params(sc.derivation, sc.params, wind=(wx, wy))
    stateful = "w_prev" in {s.name for s in sc.derivation.program.inputs}
    w_prev = None
    dt = 1.0 / setup.guidance_rate
    substeps = int(round(setup.fdm_rate / setup.guidance_rate))
    loop = InnerLoop(setup.gains, state_trim, dt)
    n = int(round(setup.duration / dt))
    rec = {key: np.empty(n + 1) for key in _RECORDED}
    alpha = params["alpha"]
    for i in range(n + 1):
        s = read_state(fdm, origin)
        if stateful and w_prev is None:
            from acvf_design.geometry.parametric import closest_parameter

            w_prev = closest_parameter(sc.derivation.spec, s["x"], s["y"])
        extra = (w_prev,) if stateful else ()
        terms = guidance(s["x"], s["y"], s["chi"], s["v_g"], *extra, **params)
        e, chi_c = float(np.asarray(terms["e"])), float(np.asarray(terms["chi_c"]))
        if not (math.isfinite(e) and math.isfinite(chi_c)):
            raise_undefined(sc.derivation, (s["x"], s["y"]), i * dt)
        if stateful:
            w_prev = float(np.asarray(terms["w_star"]))
        chi_dot_c = alpha * wrap(chi_c - s["chi"])
        cos_crab = crab_cosine(s["chi"], setup.airspeed, wx, wy, math)
        bank_c = bank_command(chi_dot_c, s["v_g"], cos_crab, math)
        saturated = abs(bank_c) >= setup.bank_limit
        bank_c = max(-setup.bank_limit, min(setup.bank_limit, bank_c))
        for key, value in (("t", i * dt), ("e", e), ("bank_cmd", bank_c), ("bank", bank_from_roll(s["phi"])), ("saturated", saturated)):
            rec[key][i] = value
        for key in ("x", "y", "chi", "h", "airspeed", "beta"):
            rec[key][i] = s[key]
        if s["h"] < MIN_HEIGHT:
            raise InfeasibleError(
                f"the airframe lost its altitude (h = {s['h']:.0f} m at t = {i * dt:g} s): the inner loop cannot fly this"
            )
        if i == n:
            break
        fly_commands(fdm, loop.command(s, roll_from_bank(bank_c)), substeps)
    return rec, state_trim.to_dict()


def kinematic_run(sc: Scenario, setup: FlightSetup, model: Model | None = None) -> dict[str, np.ndarray]:
    """The kinematic run of ``sc`` from the same start (bank-limited model, RK4 at :data:`KINEMATIC_DT`), every step.

    Flown by the single-run simulator: the scenario's path is scaled to the airframe, so the batched kernel
    would be compiled for this one run, which costs more than the run itself.

    Parameters
    ----------
    sc
        The scenario (law on the scaled path, start, parameters).
    setup
        The flight's setup: its airspeed, wind, bank limit, duration and step limit.
    model
        The vehicle model flown; ``None`` for ``setup.model`` (the predicted run passes it with the identified
        roll dynamics, :meth:`~acvf_design.sixdof.identification.RollIdentification.apply`).

    Returns
    -------
    dict of numpy.ndarray
        ``t, x, y, chi, e, bank`` (rad, positive turns left) and ``saturated``, one value per RK4 step.
    """
    model = model or setup.model
    dt = KINEMATIC_DT
    duration = round(setup.duration / dt) * dt
    result = simulate(sc.derivation, start=sc.start, model=model, params=sc.params, duration=duration, dt=dt, max_steps=setup.max_steps)
    h = result.history
    if "phi" in h and "bank_saturated" in h:  # the bank-limited simulator records the bank flown and where it was clipped
        bank, saturated = h["phi"], h["bank_saturated"] > 0.5
    else:
        wx, wy = model.wind
        bank = bank_command(h["chi_dot"], h["v_g"], crab_cosine(h["chi"], model.airspeed, wx, wy))
        saturated = np.abs(bank) >= setup.bank_limit * (1 - 1e-9)
    return {"t": h["t"], "x": h["x"], "y": h["y"], "chi": h["chi"], "e": h["e"], "bank": bank, "saturated": saturated}


def fly(
    path: PathSpec | str,
    law: Law | str = "proposed",
    start: Sequence[float] = (-100.0, -20.0, math.pi / 2),
    setup: FlightSetup | None = None,
    params: Mapping[str, float] | None = None,
    scale: float | str | None = None,
    kinematic: bool = True,
    predicted: bool | RollIdentification = False,
) -> FlightResult:
    """Fly ``law`` on ``path`` on a JSBSim 6-DoF airframe, with the kinematic run from the same start beside it.

    The guidance is the law's generated code (``setup.backend``; compiled C by default) at the guidance
    rate; its course-rate command becomes the bank of a coordinated turn, limited to the bank limit and
    flown by the inner loop on the airframe trimmed in the setup's steady wind.

    Parameters
    ----------
    path
        The path: text in the path language (``"10*sin(0.05*x)"``, ``"implicit: ..."``) or a parsed
        :class:`~acvf_design.paths.PathSpec`.
    law
        A registered law's name (``acvf laws``) or a :class:`~acvf_design.laws.Law`.
    start
        ``(x, y, chi)``: m, m, and the course in rad (counter-clockwise from +x), before any scaling.
    setup
        The airframe, airspeed, wind, altitude, duration, bank limit, turbulence, rates, guidance backend
        and inner-loop gains; ``None`` for :class:`FlightSetup`'s defaults (J3Cub at 25 m/s, 5 m/s wind
        toward 30°, 60 s).
    params
        Law parameters (the law's defaults for the others); with ``scale`` they are read as the values
        for 10 m/s.
    scale
        ``None`` flies the path as written; ``"auto"`` or a positive number scales the path, the start
        and the gains for dynamic similarity (:mod:`acvf_design.sixdof.scaling`; ``"auto"``: s = (V/10)²).
    kinematic
        Whether to fly the bank-limited kinematic model from the same start beside the airframe.
    predicted
        Whether to fly the identified model as well (``predicted``): the kinematic model with the roll dynamics
        identified on this airframe at this airspeed, in this wind and bank limit, with these inner-loop gains
        (:func:`~acvf_design.sixdof.identification.identify`, cached); or the
        :class:`~acvf_design.sixdof.identification.RollIdentification` to fly.

    Returns
    -------
    FlightResult
        The metrics of the runs (``sixdof``, ``kinematic``, ``predicted``), their histories and behaviour, the
        trim, the identification, the setting flown (after scaling) and notes.

    Raises
    ------
    ParameterError
        For an unknown law or aircraft, a bad scale or parameter, or a flight above the step limit.
    InfeasibleError
        When the airframe cannot be trimmed in the wind or loses its altitude.
    PathDomainError
        When the guidance is undefined where the airframe flies.

    Examples
    --------
    A one-second flight on the default airframe, without the kinematic run:

    >>> result = fly("10*sin(0.05*x)", "proposed", setup=FlightSetup(duration=1.0), kinematic=False)
    >>> result.setup.aircraft, len(result.sixdof_history["t"])
    ('J3Cub', 51)
    >>> result.sixdof.settling_time_2m_s is None  # 1 s is far too short to settle from 20 m off the path
    True
    """
    began = time.perf_counter()
    setup = setup or FlightSetup()
    sc = scenario(path, law, start, setup.airspeed, params, scale)
    rec, trim_state = fly_sixdof(sc, setup)
    targets = (trim_state["altitude"], trim_state["airspeed"])
    six = run_metrics(rec["t"], rec["e"], rec["bank"], rec["saturated"], rec["h"], rec["airspeed"], rec["beta"], targets)
    kin_rec = kin = pred_rec = pred = ident = None
    notes = list(sc.notes)
    behaviour = {"sixdof": classify_run(rec["t"], rec["e"], rec["h"], trim_state["altitude"])}
    if predicted is not False:
        ident = predicted if isinstance(predicted, RollIdentification) else identify_roll(setup)
        pred_rec = kinematic_run(sc, setup, ident.apply(setup.model))
        pred = run_metrics(pred_rec["t"], pred_rec["e"], pred_rec["bank"], pred_rec["saturated"])
        behaviour["predicted"] = classify_run(pred_rec["t"], pred_rec["e"])
    if kinematic:
        kin_rec = kinematic_run(sc, setup)
        kin = run_metrics(kin_rec["t"], kin_rec["e"], kin_rec["bank"], kin_rec["saturated"])
        behaviour["kinematic"] = classify_run(kin_rec["t"], kin_rec["e"])
        if kin.peak_bank_deg > math.degrees(setup.bank_limit) + 0.01:
            notes.append(
                f"the kinematic model flew a {kin.peak_bank_deg:.1f} deg bank, beyond the {math.degrees(setup.bank_limit):g} deg limit: "
                "its simulator does not limit the bank (the saturation fraction is the time the law asked for more)"
            )
    return FlightResult(
        path=sc.derivation.spec.text,
        law=sc.derivation.law.name,
        params=sc.params,
        start=sc.start,
        scale=sc.scale,
        notes=tuple(notes),
        setup=setup,
        trim=trim_state,
        sixdof=six,
        kinematic=kin,
        sixdof_history=rec,
        kinematic_history=kin_rec,
        spec=sc.derivation.spec,
        wall_time_s=time.perf_counter() - began,
        predicted=pred,
        predicted_history=pred_rec,
        identification=ident,
        behaviour={k: behaviour[k] for k in ("kinematic", "predicted", "sixdof") if k in behaviour},
    )


def identify_roll(setup: FlightSetup) -> RollIdentification:
    """The roll identification of ``setup``'s airframe, airspeed, wind, bank limit, altitude and inner-loop gains (cached).

    Parameters
    ----------
    setup
        The flight's setup.

    Returns
    -------
    RollIdentification
        :func:`~acvf_design.sixdof.identification.identify`'s result for it.

    Examples
    --------
    >>> ident = identify_roll(FlightSetup(aircraft="J3Cub", airspeed=25.0))
    >>> ident.aircraft, ident.airspeed_m_s, ident.wind_speed_m_s
    ('J3Cub', 25.0, 5.0)
    """
    return identify(
        setup.aircraft,
        setup.airspeed,
        (setup.wind_speed, math.degrees(setup.wind_direction)),
        bank_limit_deg=math.degrees(setup.bank_limit),
        altitude=setup.altitude,
        gains=setup.gains,
        guidance_rate=setup.guidance_rate,
        fdm_rate=setup.fdm_rate,
    )


__all__ = ["KINEMATIC_DT", "TURBULENCE", "FlightSetup", "Scenario", "check_flight_steps", "fly", "identify_roll", "scenario"]
