"""The sweep stage of ``acvf bench``: the example sweep's cases/s, beside a single-core scalar C loop doing the same simulations.

The example configuration (:data:`~acvf_design.sweep.schema.EXAMPLE_CONFIG`, 216 cases) is run once to
warm the kernel cache, then timed into a fresh store, in this process (:func:`run_sweep`) and as the
``acvf sweep`` command in a fresh process (start-up, config check and store included). The scalar-C time
of the same simulations is the sweep's RK4 steps over the hand-written loop's rate
(:mod:`acvf_design.studies.handwritten`, measured on the Table I path; the example's second path,
a parabola, costs about the same per step), so ``vs_scalar_c`` is an estimate and says so.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from acvf_design.sweep.batches import case_steps
from acvf_design.sweep.config import parse_config
from acvf_design.sweep.plan import plan
from acvf_design.sweep.run import run_sweep
from acvf_design.sweep.schema import EXAMPLE_CONFIG

#: The example shortened for ``acvf bench --quick``.
QUICK_EXAMPLE = EXAMPLE_CONFIG.replace("duration = 20.0", "duration = 2.0").replace("samples = 4096", "samples = 512")
#: The goal: the example sweep within this many times the scalar-C time of its simulations.
TARGET_VS_SCALAR_C = 3.0


def sweep_benchmark(quick: bool = False, scalar_steps_per_s: float | None = None, command: bool = True) -> dict[str, Any]:
    """Time the example sweep (see the module docstring); ``scalar_steps_per_s`` is the hand-written loop's rate."""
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
            "crashed": summary.cases_failed,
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


__all__ = ["QUICK_EXAMPLE", "TARGET_VS_SCALAR_C", "sweep_benchmark"]
