"""``acvf study NAME --out DIR``: run one study of the paper's reproduction and write its figures and data files."""

from __future__ import annotations

import enum
import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from acvf_design.commands.options import JsonOption, emit
from acvf_design.studies.catalog import study_names

#: The stability maps over gains and winds: a sweep (a later layer than the studies), sized as in the report.
STABILITY_SWEEP = "stability_sweep"

#: The studies ``acvf study`` runs (``--help`` lists them).
StudyName = enum.Enum("StudyName", {name: name for name in [*study_names(), STABILITY_SWEEP]}, type=str)  # type: ignore[misc]


def study(
    name: Annotated[StudyName | None, typer.Argument(help="The study to run (see --list).", metavar="NAME", show_default=False)] = None,  # type: ignore[valid-type]
    out: Annotated[Path | None, typer.Option("--out", metavar="DIR", help="Folder for the study's figures (PNG) and data (JSON, CSV).")] = None,
    duration: Annotated[float | None, typer.Option("--duration", help="Override the study's horizon (s), e.g. a short run.")] = None,
    dt: Annotated[float | None, typer.Option("--dt", help="Override the study's RK4 step (s).")] = None,
    options: Annotated[
        list[str] | None,
        typer.Option("--set", metavar="NAME=VALUE", help='Any other option of the study, NAME=VALUE with VALUE in JSON, e.g. --set \'laws=["proposed"]\' (repeatable).'),
    ] = None,
    list_: Annotated[bool, typer.Option("--list", help="List the studies, each with its one-line description, and exit.")] = False,
    as_json: JsonOption = False,
) -> None:
    """Run one study (Table I, Figures 3-5, the sensitivity studies, the OCP gap, ...) and write its files into --out.

    Each study is the function the report's section calls, with the report's constants; --duration and --dt make a
    quicker run (its numbers are then not the report's).
    """
    from acvf_design.errors import ParameterError

    if list_:
        listed = [{"name": n, "summary": _summary(n)} for n in [*study_names(), STABILITY_SWEEP]]
        emit({"studies": listed}, as_json, "\n".join(f"{s['name']:<31} {s['summary']}" for s in listed))
        return
    if name is None:
        raise ParameterError("give a study NAME (acvf study --list shows them)")
    if out is None:
        raise ParameterError(f"acvf study {name.value} needs --out DIR, the folder for its files")
    from acvf_design.report.config import check_duration

    if duration is not None:
        check_duration(duration)
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"--dt must be a positive number of seconds, got {dt:g}")
    import matplotlib

    matplotlib.use("Agg")  # the command line only writes figures to files
    from acvf_design.workload import check_output_folder

    check_output_folder(Path(out), "--out")
    kwargs = _options(name.value, duration, dt, options or [])
    result = _stability_sweep(Path(out), **kwargs) if name.value == STABILITY_SWEEP else _run(name.value, kwargs)
    written = result.write(out)
    result.close()
    emit({"study": name.value, "out": str(out), "files": [str(p) for p in written]}, as_json, "\n".join(str(p) for p in written))


def _summary(name: str) -> str:
    if name == STABILITY_SWEEP:
        return "Stability maps over (k, η) and over the wind: settled fraction, worst settling time, max V̇ (the report's grids)."
    from acvf_design.studies.catalog import get_study

    return (get_study(name).__doc__ or "").strip().split("\n")[0]


def _parameters(name: str) -> set[str]:
    import inspect

    if name == STABILITY_SWEEP:
        return {"duration", "dt"}
    from acvf_design.studies.catalog import get_study

    return set(inspect.signature(get_study(name)).parameters)


def _options(name: str, duration: float | None, dt: float | None, pairs: list[str]) -> dict[str, Any]:
    """The keyword options of study ``name``; one that the study does not take is a one-line error naming those it does."""
    from acvf_design.errors import ParameterError

    known = _parameters(name)
    kwargs: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set needs NAME=VALUE, got {pair!r}")
        try:
            kwargs[key.strip()] = json.loads(text)
        except ValueError:
            kwargs[key.strip()] = text  # a bare word: a string
    for key, value in (("duration", duration), ("dt", dt)):
        if value is not None:
            kwargs[key] = value
    unknown = sorted(set(kwargs) - known)
    if unknown:
        raise ParameterError(f"study {name} has no option {', '.join(unknown)}; its options: {', '.join(sorted(known)) or 'none'}")
    return kwargs


def _run(name: str, kwargs: dict[str, Any]) -> Any:
    from acvf_design.studies.catalog import run_study

    return run_study(name, **kwargs)


def _stability_sweep(out: Path, duration: float | None = None, dt: float | None = None) -> Any:
    """The report's stability maps (its grids, starts and horizon), stored in ``out/stability_sweep.sqlite`` (a rerun resumes)."""
    from acvf_design.report.config import DEFAULT
    from acvf_design.studies.registry import StudyResult
    from acvf_design.sweep.stability_map import stability_maps

    s = DEFAULT
    out.mkdir(parents=True, exist_ok=True)
    maps = stability_maps(
        out / "stability_sweep.sqlite",
        k_values=s.map_k,
        eta_values=s.map_eta,
        wind_speeds=s.map_wind_speeds,
        wind_directions_deg=s.map_wind_directions_deg,
        starts=s.map_starts,
        duration=s.map_duration_s if duration is None else duration,
        verify_samples=s.map_verify_samples,
        workers=0,
        **({} if dt is None else {"dt": dt}),
    )
    return StudyResult(STABILITY_SWEEP, maps.to_dict(), figures={STABILITY_SWEEP: maps.plot()})


def register(app: typer.Typer) -> None:
    """Add ``study`` to ``app``.

    Parameters
    ----------
    app
        The ``acvf`` application.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [c.callback.__name__ for c in app.registered_commands]
    ['study']
    """
    app.command()(study)


__all__ = ["register"]
