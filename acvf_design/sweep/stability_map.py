"""Stability maps: settled fraction, worst settling time and max V̇ over (k, η) and over (wind speed, direction).

The study behind ``studies/stability_sweep.py`` and the report's stability map. It is two grid
sweeps run through the sweep machinery (:func:`~acvf_design.sweep.run.run_sweep` into a resumable
store), pivoted into maps, so it sits with the sweep rather than among the studies below it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from acvf_design.fileio import jsonable
from acvf_design.sweep.config import SweepConfig, config_from_dict, plan
from acvf_design.sweep.run import run_sweep
from acvf_design.sweep.store import SweepStore


@dataclass
class StabilityMaps:
    """Maps over (k, η) and over (wind speed, wind direction) of settled fraction, worst settling time, max V̇.

    Attributes
    ----------
    gains
        The (k, η) map in the paper's wind: ``k`` and ``eta`` (the row and column values), and
        ``settled_fraction``, ``worst_settling_time_s`` (s), ``max_vdot``, each a list of rows (one
        per k) of values (one per η), None where a value does not exist.
    winds
        The same over ``wind_speed`` (m/s, rows) and ``wind_direction_deg`` (deg, columns) with the paper's gains.
    settings
        The path, the starts, the horizon (s) and step, the V̇ samples, and each run's summary.

    Examples
    --------
    >>> maps = StabilityMaps(
    ...     gains={"k": [0.08, 0.12], "eta": [1.0], "settled_fraction": [[1.0], [0.5]]},
    ...     winds={"wind_speed": [0.0, 5.0], "wind_direction_deg": [0.0, 90.0], "settled_fraction": [[1.0, 1.0], [1.0, None]]},
    ...     settings={"path": "10*sin(0.05*x)"},
    ... )
    >>> maps
    StabilityMaps(path='10*sin(0.05*x)', gains 2 x 1 (k x eta), winds 2 x 2 (speed x direction))
    >>> maps.to_dict()["winds"]["settled_fraction"]
    [[1.0, 1.0], [1.0, None]]
    """

    gains: dict[str, Any]
    winds: dict[str, Any]
    settings: dict[str, Any]

    def __repr__(self) -> str:
        gains = f"{len(self.gains.get('k', []))} x {len(self.gains.get('eta', []))}"
        winds = f"{len(self.winds.get('wind_speed', []))} x {len(self.winds.get('wind_direction_deg', []))}"
        return f"StabilityMaps(path={self.settings.get('path')!r}, gains {gains} (k x eta), winds {winds} (speed x direction))"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (None where a value does not exist)."""
        return jsonable({"gains": self.gains, "winds": self.winds, "settings": self.settings})

    def plot(self) -> Any:
        """A 2 x 3 figure of heat maps; returns the matplotlib figure (the backend is left as it is)."""
        import matplotlib.pyplot as plt
        import numpy as np

        fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), constrained_layout=True)
        quantities = (
            ("settled_fraction", "settled fraction", "fraction of starts settled (0–1)"),
            ("worst_settling_time_s", "worst settling time (s)", "settling time (s)"),
            ("max_vdot", "max V̇ (composite)", "V̇ (m²/s)"),
        )
        for row, (grid, xname, yname, xlabel, ylabel) in enumerate(
            (
                (self.gains, "eta", "k", "η (rad/s)", "k (1/m)"),
                (self.winds, "wind_direction_deg", "wind_speed", "wind direction (deg)", "wind speed (m/s)"),
            )
        ):
            for col, (key, title, unit) in enumerate(quantities):
                ax = axes[row][col]
                data = np.array([[np.nan if v is None else v for v in line] for line in grid[key]], dtype=float)
                limits = {"vmin": 0.0, "vmax": 1.0} if key == "settled_fraction" else {}
                image = ax.imshow(data, origin="lower", aspect="auto", cmap="viridis", **limits)
                ax.set_xticks(range(len(grid[xname])), [f"{v:g}" for v in grid[xname]])
                ax.set_yticks(range(len(grid[yname])), [f"{v:g}" for v in grid[yname]])
                ax.set_xlabel(xlabel)
                ax.set_ylabel(ylabel)
                ax.set_title(title)
                for (i, j), value in np.ndenumerate(data):
                    text, color = ("not settled", "k") if not np.isfinite(value) else (f"{value:.3g}", "w")
                    ax.text(j, i, text, ha="center", va="center", color=color, fontsize=8)
                fig.colorbar(image, ax=ax, label=unit)
        return fig


def stability_maps(
    store: str | os.PathLike[str],
    *,
    path: str = "10*sin(0.05*x)",
    k_values: Sequence[float] = (0.06, 0.12, 0.24),
    eta_values: Sequence[float] = (0.5, 1.0, 2.0),
    wind_speeds: Sequence[float] = (0.0, 2.5, 5.0, 7.5),
    wind_directions_deg: Sequence[float] = (0.0, 90.0, 180.0, 270.0),
    starts: int = 16,
    start_box: Mapping[str, Sequence[float]] | None = None,
    duration: float = 20.0,
    dt: float = 1e-3,
    verify_samples: int = 4096,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> StabilityMaps:
    """Run (or reuse from ``store``) the two grids and pivot them into maps.

    Each cell flies ``starts`` Sobol starts drawn in ``start_box`` (x, e, chi_deg) and samples the
    composite V̇; the gain map uses the paper's wind (5 m/s toward 30°), the wind map the paper's gains.

    Parameters
    ----------
    store
        The sweep store both grids are run into (cases already there are reused).
    path
        The path flown.
    k_values, eta_values
        The gain map's rows (k, 1/m) and columns (η, rad/s).
    wind_speeds, wind_directions_deg
        The wind map's rows (m/s) and columns (deg, the direction the air moves toward).
    starts
        Sobol starts per cell.
    start_box
        ``x``, ``e`` and ``chi_deg`` ranges of the starts (defaults ±100 m, ±40 m, every course).
    duration, dt
        Horizon and step of each run, s.
    verify_samples
        Composite V̇ samples per cell.
    scheduler, workers, progress
        As :func:`~acvf_design.sweep.run.run_sweep`.

    Returns
    -------
    StabilityMaps
        The two maps and the setting they were computed in.

    Examples
    --------
    One cell per map, two one-second runs and 64 V̇ samples each:

    >>> import tempfile
    >>> store = os.path.join(tempfile.mkdtemp(), "maps.sqlite")
    >>> maps = stability_maps(store, k_values=[0.12], eta_values=[1.0], wind_speeds=[5.0], wind_directions_deg=[30.0],
    ...                       starts=2, duration=1.0, dt=0.01, verify_samples=64, workers=0)
    >>> maps.gains["settled_fraction"], maps.winds["settled_fraction"]
    ([[0.0]], [[0.0]])
    """
    box = {"x": [-100.0, 100.0], "e": [-40.0, 40.0], "chi_deg": [-180.0, 180.0], **dict(start_box or {})}
    ic = {"random": int(starts), "x": list(box["x"]), "e": list(box["e"]), "chi_deg": list(box["chi_deg"]), "seed": 7}
    common = {
        "sweep": {"design": "grid", "compute": ["metrics", "verify"]},
        "initial_conditions": {"spread": ic},
        "simulation": {"duration": float(duration), "dt": float(dt)},
        "verify": {"samples": int(verify_samples)},
    }
    gains_cfg = config_from_dict(
        {**common, "parameters": {"path": path, "k": list(k_values), "eta": list(eta_values), "initial_conditions": "spread"}},
        "stability-gains",
    )
    winds_cfg = config_from_dict(
        {
            **common,
            "parameters": {
                "path": path,
                "wind_speed": list(wind_speeds),
                "wind_direction_deg": list(wind_directions_deg),
                "initial_conditions": "spread",
            },
        },
        "stability-winds",
    )
    summaries = [run_sweep(c, store, scheduler=scheduler, workers=workers, progress=progress) for c in (gains_cfg, winds_cfg)]

    def pivot(cfg: SweepConfig, row_name: str, col_name: str, rows_v: Sequence[float], cols_v: Sequence[float]) -> dict[str, Any]:
        with SweepStore(store) as db:
            stored = {r["key"]: r for r in db.rows(c.key for c in plan(cfg))}
        grid = {"settled_fraction": [], "worst_settling_time_s": [], "max_vdot": [], row_name: list(rows_v), col_name: list(cols_v)}
        by_values = {}
        for case in plan(cfg):
            spec = case.spec
            value_of = {
                "k": spec["params"].get("k"),
                "eta": spec["params"].get("eta"),
                "wind_speed": spec["wind_speed"],
                "wind_direction_deg": spec["wind_direction_deg"],
            }
            by_values[(value_of[row_name], value_of[col_name])] = stored.get(case.key)
        for r in rows_v:
            lines = {key: [] for key in ("settled_fraction", "worst_settling_time_s", "max_vdot")}
            for c in cols_v:
                row = by_values.get((float(r), float(c)))
                res = (row or {}).get("result") or {}
                lines["settled_fraction"].append(res.get("metrics", {}).get("settled_fraction"))
                lines["worst_settling_time_s"].append(res.get("metrics", {}).get("worst_settling_time_s"))
                lines["max_vdot"].append(res.get("verify", {}).get("max_vdot"))
            for key, line in lines.items():
                grid[key].append(line)
        return grid

    gains = pivot(gains_cfg, "k", "eta", [float(v) for v in k_values], [float(v) for v in eta_values])
    winds = pivot(winds_cfg, "wind_speed", "wind_direction_deg", [float(v) for v in wind_speeds], [float(v) for v in wind_directions_deg])
    settings = {
        "path": path,
        "starts": ic,
        "duration_s": duration,
        "dt": dt,
        "verify_samples": verify_samples,
        "runs": [s.to_dict() for s in summaries],
        "worst_settling_time": "largest settling time over the starts; None where some start did not settle",
        "max_vdot": "largest sampled composite Vdot of Theorem 1 over the verify box (x in [-150, 150] m, e in [-40, 40] m, every course)",
    }
    return StabilityMaps(gains, winds, settings)


__all__ = ["StabilityMaps", "stability_maps"]
