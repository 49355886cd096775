"""The sweep stage of ``acvf bench``: the example sweep's cases/s, beside a single-core scalar C loop doing the same simulations.

The example configuration (:data:`~acvf_design.sweep.config.EXAMPLE_CONFIG`, 216 cases) is run once to
warm the kernel cache, then timed into a fresh store, in this process (:func:`run_sweep`) and as the
``acvf sweep`` command in a fresh process (start-up, config check and store included). The scalar-C time
of the same simulations is the sweep's RK4 steps over the hand-written loop's rate on the Table I path
(:mod:`acvf_design.studies.handwritten`), so ``vs_scalar_c`` is an estimate and says so.

The fly stage (:func:`fly_benchmark`) times a small ``compute = ["fly"]`` sweep: cases/s of JSBSim flights.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from acvf_design.sweep.config import EXAMPLE_CONFIG, parse_config, plan
from acvf_design.sweep.run import case_steps, run_sweep

#: The example shortened for ``acvf bench --quick``.
QUICK_EXAMPLE = EXAMPLE_CONFIG.replace("duration = 20.0", "duration = 2.0").replace("samples = 4096", "samples = 512")
#: The goal: the example sweep within this many times the scalar-C time of its simulations.
TARGET_VS_SCALAR_C = 3.0


def sweep_benchmark(quick: bool = False, scalar_steps_per_s: float | None = None, command: bool = True) -> dict[str, Any]:
    """Time the example sweep (see the module docstring).

    Parameters
    ----------
    quick
        Run :data:`QUICK_EXAMPLE` (2 s horizon, 512 V̇ samples) instead of the example.
    scalar_steps_per_s
        The hand-written scalar C loop's RK4 steps per second, for the ``vs_scalar_c`` estimate; ``None``
        leaves it out.
    command
        Also time ``acvf sweep`` in a fresh process.

    Returns
    -------
    dict
        Cases, seconds, cases/s, RK4 steps/s and the scheduler; with ``command`` the command's wall time;
        with ``scalar_steps_per_s`` the comparison with scalar C and whether :data:`TARGET_VS_SCALAR_C` is met.

    Examples
    --------
    A run (even with ``quick=True``) is too long for an example; the cases it times are those of:

    >>> len(plan(parse_config(QUICK_EXAMPLE, "example.toml")))
    216
    """
    text = QUICK_EXAMPLE if quick else EXAMPLE_CONFIG
    cfg = parse_config(text, "example.toml")
    cases = plan(cfg)
    steps = sum(case_steps(c.spec) for c in cases)
    with tempfile.TemporaryDirectory(prefix="acvf-bench-sweep-") as folder:
        run_sweep(cfg, Path(folder) / "warm.sqlite")  # builds (or loads) the kernels
        summary = run_sweep(cfg, Path(folder) / "timed.sqlite")
        out: dict[str, Any] = {
            "config": "acvf sweep --example" + (" (2 s horizon, 512 V-dot samples: --quick)" if quick else ""),
            "cases": summary.cases_computed,
            "crashed": summary.cases_crashed,
            "errors": summary.cases_errors,
            "seconds": summary.seconds,
            "cases_per_s": summary.cases_per_s,
            "rk4_steps": steps,
            "steps_per_s": steps / summary.seconds if summary.seconds > 0 else None,
            "scheduler": summary.scheduler,
        }
        if command:
            config_path = Path(folder) / "example.toml"
            config_path.write_text(text, encoding="utf-8")
            argv = [
                sys.executable,
                "-m",
                "acvf_design.commands.cli",
                "sweep",
                str(config_path),
                "--store",
                str(Path(folder) / "cmd.sqlite"),
            ]
            started = time.perf_counter()
            proc = subprocess.run(argv, capture_output=True, text=True, timeout=1800, check=False, env={**os.environ})
            out["command_wall_s"] = time.perf_counter() - started if proc.returncode == 0 else None
            if proc.returncode != 0:
                out["command_error"] = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1][:300]
    if scalar_steps_per_s:
        scalar_s = steps / scalar_steps_per_s
        out["scalar_c_estimate_s"] = scalar_s
        out["vs_scalar_c"] = summary.seconds / scalar_s
        out["command_vs_scalar_c"] = out["command_wall_s"] / scalar_s if out.get("command_wall_s") else None
        out["target_vs_scalar_c"] = TARGET_VS_SCALAR_C
        out["met"] = out["vs_scalar_c"] <= TARGET_VS_SCALAR_C
        out["scalar_c_note"] = "the sweep's RK4 steps at the hand-written scalar loop's rate (1 core); V-dot sampling is not in it"
    return out


#: The fly stage: the Table I path and start in 5 m/s wind toward 30°, one case per gain, on J3Cub (JSBSim at 100 Hz).
FLY_CONFIG = """\
[sweep]
name = "bench-fly"
compute = ["fly"]

[parameters]
k = [0.08, 0.12, 0.16, 0.24]
wind_speed = 5.0
wind_direction_deg = 30.0

[fly]
aircraft = "J3Cub"
duration = 10.0
turbulence = "none"
"""
#: JSBSim steps per second of flight in the fly stage (FlightSetup's ``fdm_rate``).
FLY_FDM_RATE = 100.0


def fly_benchmark(quick: bool = False) -> dict[str, Any]:
    """Cases/s of a small ``compute = ["fly"]`` sweep in this process (one core), and JSBSim's own steps/s beside it.

    The sweep (:data:`FLY_CONFIG`: 4 cases of 10 s, or 2 of 5 s with ``quick``) is run once on a one-case
    warm-up (the guidance kernel and JSBSim's model files), then timed into a fresh store. A case's wall
    time holds the trim, the 6-DoF flight (guidance, inner loop, JSBSim) and the kinematic run beside it, so
    ``flight_fdm_steps_per_s`` (the flights' JSBSim steps over that time) is below ``jsbsim_steps_per_s``,
    the trimmed airframe stepped by JSBSim alone with its controls held.

    Parameters
    ----------
    quick
        Two cases of 5 s instead of four of 10 s.

    Returns
    -------
    dict
        Cases flown, seconds, cases/s, the flights' JSBSim steps/s and JSBSim's own; without ``jsbsim``,
        ``cases_per_s`` None and the reason.

    Examples
    --------
    The flights are too long for an example; the cases they fly are those of:

    >>> cases = plan(parse_config(FLY_CONFIG, "bench-fly.toml"))
    >>> [case.spec["params"]["k"] for case in cases], cases[0].spec["fly"]["aircraft"]
    ([0.08, 0.12, 0.16, 0.24], 'J3Cub')
    """
    import importlib.util

    if importlib.util.find_spec("jsbsim") is None:
        return {"cases_per_s": None, "reason": "jsbsim is not installed (pip install jsbsim)"}
    text = FLY_CONFIG
    if quick:
        text = text.replace("k = [0.08, 0.12, 0.16, 0.24]", "k = [0.12, 0.24]").replace("duration = 10.0", "duration = 5.0")
    cfg = parse_config(text, "bench-fly.toml")
    cases = plan(cfg)
    duration = float(cases[0].spec["fly"]["duration"])
    warm = parse_config(text.replace("k = [0.08, 0.12, 0.16, 0.24]", "k = 0.12").replace("k = [0.12, 0.24]", "k = 0.12"))
    # JSBSim's banner can reach Python's sys.stdout where that is not file descriptor 1 (a captured stdout): keep it off the JSON
    with contextlib.redirect_stdout(io.StringIO()), tempfile.TemporaryDirectory(prefix="acvf-bench-fly-") as folder:
        run_sweep(warm, Path(folder) / "warm.sqlite", workers=0)
        summary = run_sweep(cfg, Path(folder) / "timed.sqlite", workers=0)
        from acvf_design.sweep.store import SweepStore

        with SweepStore(Path(folder) / "timed.sqlite") as db:
            flown = sum(1 for r in db.rows() if r["status"] == "ok" and (r["result"] or {}).get("fly", {}).get("status") == "flown")
    fdm_steps = len(cases) * round(duration * FLY_FDM_RATE)
    out: dict[str, Any] = {
        "config": f"{len(cases)} cases (proposed law on 10*sin(0.05*x), k varied), J3Cub, {duration:g} s flights, no turbulence",
        "cases": summary.cases_computed,
        "flown": flown,
        "crashed": summary.cases_crashed,
        "errors": summary.cases_errors,
        "seconds": summary.seconds,
        "cases_per_s": summary.cases_per_s,
        "scheduler": summary.scheduler,
        "flight_fdm_steps": fdm_steps,
        "flight_fdm_steps_per_s": fdm_steps / summary.seconds if summary.seconds > 0 else None,
        "note": "one core, in this process; acvf sweep runs fly batches on 2 local processes by default (--workers)",
    }
    with contextlib.redirect_stdout(io.StringIO()):
        out.update(_jsbsim_rate(duration))
    return out


def _jsbsim_rate(duration: float) -> dict[str, Any]:
    """JSBSim's steps/s on the trimmed J3Cub with its controls held (what a flight's steps cost without the toolkit around them)."""
    import math

    from acvf_design.sixdof.aircraft import open_fdm
    from acvf_design.sixdof.trim import trim

    fdm = open_fdm("J3Cub", 1.0 / FLY_FDM_RATE)
    trim(fdm, 25.0, (0.0, 0.0), math.pi / 2, 300.0)
    steps = round(duration * FLY_FDM_RATE)
    started = time.perf_counter()
    for _ in range(steps):
        fdm.run()
    wall = time.perf_counter() - started
    return {"jsbsim_steps": steps, "jsbsim_steps_per_s": steps / wall if wall > 0 else None}


__all__ = ["fly_benchmark", "sweep_benchmark"]
