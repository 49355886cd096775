"""``acvf identify``: identify the toolkit's roll model (τ, rate limit, delay) on a JSBSim airframe flown by the inner loop."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from acvf_design.commands.options import JsonOption, WindOption, emit, parse_wind
from acvf_design.sixdof.aircraft import BUNDLED

#: ``--wind``'s default for an identification: calm air.
CALM: tuple[float, float] = (0.0, 0.0)


def _text(d: dict[str, Any], written: list[str]) -> str:
    roll, first = d["roll"], d["first_order"]

    def fit(f: dict[str, Any]) -> str:
        rate = "none" if f["rate_limit_deg_s"] is None else f"{f['rate_limit_deg_s']:.1f} deg/s"
        return f"time constant {f['time_constant_s']:.3f} s, rate limit {rate}, delay {f['delay_s']:.3f} s, fit RMS {f['fit_rms_deg']:.2f} deg"

    lines = [
        f"roll model of {d['aircraft']} at {d['airspeed_m_s']:g} m/s, wind {d['wind']['speed_m_s']:g} m/s toward {d['wind']['direction_deg']:g} deg "
        f"(bank steps and doublets to the {d['bank_limit_deg']:g} deg limit; {d['source']})",
        f"  kept:        {fit(roll)}",
    ]
    if d["delay_fitted"]:
        lines.append(f"  first order: {fit(first)} (the delay lowers its RMS by {1 - roll['fit_rms_deg'] / first['fit_rms_deg']:.0%}: kept)")
    lines.append(
        "  use it: --model FILE (this command's --json) on simulate, compare, tune, ocp, verify; from Python "
        "acvf_design.sixdof.load_identification(FILE).apply(model)"
    )
    lines += [f"  wrote {w}" for w in written]
    return "\n".join(lines)


def identify(
    aircraft: Annotated[
        str,
        typer.Option(
            "--aircraft",
            metavar=f"[{'|'.join(BUNDLED)}|FOLDER]",
            help="A bundled airframe, or the path of your own JSBSim aircraft folder.",
        ),
    ] = "J3Cub",
    airspeed: Annotated[float | None, typer.Option("--airspeed", help="Airspeed (m/s); default the airframe's cruise speed.")] = None,
    wind: WindOption = CALM,
    bank_limit: Annotated[float, typer.Option("--bank-limit", help="Bank limit φ_max (deg): the steps and doublets go to it.")] = 30.0,
    altitude: Annotated[float, typer.Option("--altitude", help="Altitude held (m above the terrain at 0 m).")] = 300.0,
    out: Annotated[
        Path | None,
        typer.Option("--out", metavar="DIR", help="Folder to write identify.json (what --json prints, with the manoeuvre flown) and identify.png (the fit)."),
    ] = None,
    cache: Annotated[bool, typer.Option("--cache/--no-cache", help="Read and write the identification cache (ACVF_CACHE_DIR).")] = True,
    as_json: JsonOption = False,
) -> None:
    """Fly bank steps and doublets on a JSBSim airframe with the toolkit's inner loop and fit the roll model every backend flies."""
    import json

    from acvf_design.fileio import atomic_write_text
    from acvf_design.sixdof.aircraft import resolve_aircraft
    from acvf_design.sixdof.identification import identify as run
    from acvf_design.workload import check_output_folder

    if out is not None:
        check_output_folder(Path(out), "--out")  # before any flight
    resolve_aircraft(aircraft)
    speed, direction = parse_wind(wind)
    result = run(aircraft, airspeed, (speed, direction), bank_limit_deg=bank_limit, altitude=altitude, cache=cache)
    doc = result.to_dict()
    written: list[str] = []
    if out is not None:
        import matplotlib

        matplotlib.use("Agg")  # the command line only writes the figure to a file
        from acvf_design.commands.options import write_plot

        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(folder / "identify.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")
        write_plot(result.plot(), folder / "identify.png", "--out")
        written = [str(folder / "identify.json"), str(folder / "identify.png")]
    payload = {k: v for k, v in doc.items() if k != "history"}
    if written:
        payload["written"] = written
    emit(payload, as_json, _text(doc, written))


def register(app: typer.Typer) -> None:
    """Add ``acvf identify`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['identify']
    """
    app.command()(identify)


__all__ = ["register"]
