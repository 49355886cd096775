"""``acvf fly``: fly a law on a path on a JSBSim 6-DoF airframe, with the kinematic run from the same start beside it."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from acvf_design.commands.options import (
    START,
    WIND,
    Choice,
    JsonOption,
    ParamOption,
    PathOption,
    StartOption,
    WindOption,
    check_plot_file,
    emit,
    gather_params,
    parse_start,
    parse_wind,
    value_of,
)
from acvf_design.errors import ParameterError
from acvf_design.laws import law_names
from acvf_design.sixdof.aircraft import BUNDLED

#: ``--law``: a registered law, or every one of them.
FlyLaw = Choice("FlyLaw", [(name, name) for name in [*law_names(), "all"]], module=__name__, qualname="FlyLaw")  # type: ignore[misc]


class Backend(Choice):
    """How the generated guidance runs in the flight: C through ctypes, or the generated Python (math or NumPy)."""

    compiled = "compiled"
    math = "math"
    numpy = "numpy"


_ROWS = (
    ("settling_time_2m_s", "settling to ±2 m (s)"),
    ("settling_time_5m_s", "settling to ±5 m (s)"),
    ("rms_after_settling_m", "RMS |e| after ±2 m (m)"),
    ("max_after_settling_m", "max |e| after ±2 m (m)"),
    ("rms_final_third_m", "RMS |e| last third (m)"),
    ("max_final_third_m", "max |e| last third (m)"),
    ("bank_saturation_fraction", "time at the bank limit"),
    ("peak_bank_deg", "peak |bank| (deg)"),
    ("altitude_excursion_m", "altitude excursion (m)"),
    ("airspeed_excursion_mps", "airspeed excursion (m/s)"),
    ("peak_sideslip_deg", "peak |sideslip| (deg)"),
)


def read_gains(path: Path, law: str) -> dict[str, float]:
    """Law gains from a JSON file ``{"gains": {NAME: VALUE}}`` (as ``acvf tune --json`` writes), or per law ``{"gains": {LAW: {...}}}``.

    Parameters
    ----------
    path
        The JSON file (``--gains``).
    law
        The law flown: its entry of a per-law file; a flat file written for another law (its ``"law"``) gives none.

    Returns
    -------
    dict
        ``{name: value}``, empty when the file holds nothing for ``law``.

    Raises
    ------
    ParameterError
        For a file that cannot be read as such an object, or a gain that is not a number.

    Examples
    --------
    >>> import json, tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     file = Path(folder) / "tuned.json"
    ...     _ = file.write_text(json.dumps({"law": "proposed", "gains": {"k": 0.05, "eta": 0.5}}))
    ...     read_gains(file, "proposed"), read_gains(file, "l1")
    ({'k': 0.05, 'eta': 0.5}, {})
    """
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ParameterError(f"--gains {str(path)!r}: cannot read a JSON object ({exc})") from None
    gains = data.get("gains") if isinstance(data, dict) else None
    if not isinstance(gains, dict):
        raise ParameterError(f'--gains {str(path)!r} needs a JSON object with a "gains" object')
    if gains and all(isinstance(v, dict) for v in gains.values()):
        gains = gains.get(law, {})
    elif isinstance(data.get("law"), str) and data["law"] != law:
        return {}
    try:
        return {str(k): float(v) for k, v in gains.items()}
    except (TypeError, ValueError):
        raise ParameterError(f"--gains {str(path)!r}: every gain must be a number") from None


def _fmt(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def _roll_line(ident: dict[str, Any]) -> str:
    roll = ident["roll"]
    rate = "no rate limit" if roll["rate_limit_deg_s"] is None else f"rate limit {roll['rate_limit_deg_s']:.0f} deg/s"
    delay = f", delay {roll['delay_s']:.3f} s" if roll["delay_s"] else ""
    return f"predicted: the kinematic model with the identified roll: tau = {roll['time_constant_s']:.3f} s, {rate}{delay} (fit RMS {roll['fit_rms_deg']:.2f} deg)"


def _text(result: Any) -> str:
    d = result.to_dict()
    lines = [
        f"{d['law']} on y = {d['path']} ({d['setup']['aircraft']}, {d['setup']['airspeed']:g} m/s, turbulence {d['setup']['turbulence']})"
    ]
    lines += [f"  {note}" for note in d["notes"]]
    if d["identification"] is not None:
        lines.append("  " + _roll_line(d["identification"]))
    runs = [(name, label) for name, label in (("kinematic", "kinematic"), ("predicted", "predicted"), ("sixdof", "6-DoF")) if d[name] is not None]
    lines.append(f"  {'':28s} " + " ".join(f"{label:>10s}" for _, label in runs))
    for key, label in _ROWS:
        lines.append(f"  {label:28s} " + " ".join(f"{_fmt(d[name].get(key)):>10s}" for name, _ in runs))
    for name, label in runs:
        if name in d["behaviour"]:
            lines.append(f"  {label + ':':11s}{d['behaviour'][name]['line']}")
    lines.append(f"  wall time {d['wall_time_s']:.2f} s")
    return "\n".join(lines)


def _agreement_text(agreement: dict[str, Any]) -> str:
    return "prediction vs airframe over the laws: " + agreement["statement"]


def fly(
    path: PathOption = "10*sin(0.05*x)",
    aircraft: Annotated[
        str,
        typer.Option(
            "--aircraft",
            metavar=f"[{'|'.join(BUNDLED)}|FOLDER]",
            help="A bundled airframe, or the path of your own JSBSim aircraft folder.",
        ),
    ] = "J3Cub",
    airspeed: Annotated[float | None, typer.Option("--airspeed", help="Airspeed (m/s); default the airframe's cruise speed.")] = None,
    wind: WindOption = WIND,
    start: StartOption = START,
    altitude: Annotated[float, typer.Option("--altitude", help="Altitude held (m above the terrain at 0 m).")] = 300.0,
    duration: Annotated[float, typer.Option("--duration", help="Flight time (s).")] = 60.0,
    law: Annotated[
        FlyLaw,
        typer.Option("--law", case_sensitive=False, help="Guidance law (see `acvf laws`), or all: every law with the paper's gains."),
    ] = FlyLaw.proposed,  # type: ignore[attr-defined]
    param: ParamOption = None,
    gains: Annotated[Path | None, typer.Option("--gains", help='Law gains from a JSON file {"gains": {...}} (e.g. tuned ones).')] = None,
    bank_limit: Annotated[float, typer.Option("--bank-limit", help="Bank limit φ_max (deg).")] = 30.0,
    turbulence: Annotated[str, typer.Option("--turbulence", help="none, light, moderate or severe (JSBSim's Dryden model).")] = "none",
    seed: Annotated[int, typer.Option("--seed", help="Random seed of the turbulence.")] = 0,
    scale: Annotated[
        str | None,
        typer.Option("--scale", help="auto: scale path, start and gains from 10 m/s to the airspeed by s = (V/10)²; or a number s."),
    ] = None,
    rate: Annotated[float, typer.Option("--rate", help="Guidance and inner-loop rate (Hz); JSBSim runs at 100 Hz.")] = 50.0,
    backend: Annotated[
        Backend,
        typer.Option("--backend", case_sensitive=False, help="How the generated guidance runs: C via ctypes, or Python (math or NumPy)."),
    ] = Backend.compiled,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write the figure (track, error, bank) here (PNG or SVG).")] = None,
    predicted: Annotated[
        bool,
        typer.Option(
            "--predicted/--no-predicted",
            help="Also fly the identified model (the kinematic model with the roll dynamics `acvf identify` finds on this airframe; cached).",
        ),
    ] = True,
    max_steps: Annotated[
        int | None,
        typer.Option("--max-steps", help="Most steps of one flight (JSBSim's or the kinematic run's); default $ACVF_MAX_STEPS or 1000000."),
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Fly a law on a path on a JSBSim 6-DoF airframe (trimmed in wind, own inner loop) beside the kinematic model."""
    from acvf_design.laws import get_law
    from acvf_design.sixdof.aircraft import resolve_aircraft
    from acvf_design.sixdof.guided_flight import FlightSetup, identify_roll
    from acvf_design.sixdof.guided_flight import fly as run
    from acvf_design.studies.sixdof import flight_row, prediction_agreement

    began = time.perf_counter()
    law, backend = value_of(law), value_of(backend)
    plot = check_plot_file(plot)  # before any work: a figure that cannot be written is refused first
    resolve_aircraft(aircraft)  # a user's aircraft folder is read and refused here, before anything is derived
    if airspeed is None:
        airspeed = BUNDLED[aircraft].default_airspeed if aircraft in BUNDLED else 25.0
    speed, direction = parse_wind(wind)
    setup = FlightSetup(
        aircraft=aircraft,
        airspeed=airspeed,
        wind_speed=speed,
        wind_direction=math.radians(direction),
        altitude=altitude,
        duration=duration,
        bank_limit=math.radians(bank_limit),
        turbulence=turbulence,
        seed=seed,
        guidance_rate=rate,
        backend=backend,
        max_steps=max_steps,
    )
    scale_value: float | str | None = None
    if scale is not None and scale != "none":
        try:
            scale_value = "auto" if scale == "auto" else float(scale)
        except ValueError:
            raise ParameterError(f"--scale must be auto, none or a number, got {scale!r}") from None
    laws = law_names() if law == "all" else [law]
    ident = identify_roll(setup) if predicted else False  # once for every law (cached by airframe, speed, wind, gains)
    results = []
    for name in laws:
        law_obj = get_law(name)
        names = tuple(p.name for p in law_obj.params)
        params = read_gains(gains, name) if gains is not None else {}
        if law == "all":
            params = {key: value for key, value in params.items() if key in names}
        else:
            params.update(gather_params(names, param))
        results.append(run(path, law_obj, parse_start(start), setup, params, scale=scale_value, predicted=ident))
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")  # the command line only writes the figure to a file
        from acvf_design.sim.plotting import save_figure

        save_figure(results[0].plot(), plot)
    wall = time.perf_counter() - began
    text = "\n\n".join(_text(r) for r in results)
    if law == "all":
        payload: dict[str, Any] = {"laws": [r.to_dict() for r in results], "wall_time_s": wall}
        if gains is None:
            payload["gains"] = "each law's defaults (the paper's gains); pass --gains FILE.json for tuned ones"
        if predicted:
            payload["agreement"] = prediction_agreement([flight_row(r) for r in results])
            text += "\n\n" + _agreement_text(payload["agreement"])
    else:
        payload = {**results[0].to_dict(), "wall_time_s": wall}
    emit(payload, as_json, text + f"\n(total wall time {wall:.2f} s)")


def register(app: typer.Typer) -> None:
    """Add ``acvf fly`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['fly']
    """
    app.command()(fly)


__all__ = ["read_gains", "register"]
