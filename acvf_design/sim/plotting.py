"""The four-panel figure of the paper's Figs. 3-5: trajectory, course, tracking error (zoomed), a_u.

Nothing here chooses a matplotlib backend: figures are made with whatever backend the user (or the
command line, which picks Agg before writing a file) has set.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from acvf_design.fileio import atomic_write_bytes


def pyplot() -> Any:
    """``matplotlib.pyplot``, imported on first use (the backend is left as it is).

    Returns
    -------
    module
        :mod:`matplotlib.pyplot`.

    Examples
    --------
    >>> pyplot().__name__
    'matplotlib.pyplot'
    """
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: str | os.PathLike[str], dpi: int = 120) -> None:
    """Write ``fig`` to ``path`` atomically, in the format its suffix names (PNG when there is none).

    Parameters
    ----------
    fig
        A matplotlib figure.
    path
        The file to write; its suffix (``.png``, ``.pdf``, ``.svg``, ...) names the format.
    dpi
        Resolution of a raster format, dots per inch.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from matplotlib.figure import Figure
    >>> fig = Figure(figsize=(2, 2))
    >>> _ = fig.subplots().plot([0, 1], [0, 1])
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     save_figure(fig, Path(folder) / "line.svg")
    ...     print((Path(folder) / "line.svg").read_text()[:5])
    <?xml
    """
    path = Path(path)
    buffer = io.BytesIO()
    fig.savefig(buffer, format=path.suffix.lstrip(".") or "png", dpi=dpi)
    atomic_write_bytes(path, buffer.getvalue())


#: The colour of the minimum-effort (best found) trajectory and front in every figure.
BEST_FOUND_COLOR = "k"


def law_color(law: str) -> str | None:
    """The colour of ``law`` in every figure (the one palette): its place in the law registry on matplotlib's ``C0``..``C9`` cycle.

    ``"ocp"`` (the best-found minimum-effort run) is :data:`BEST_FOUND_COLOR`; ``None`` (the axes' own
    cycle) for a name that is not a registered law.

    Parameters
    ----------
    law
        A law's registered name, or ``"ocp"``.

    Returns
    -------
    str or None
        A matplotlib colour (``"C0"``.. ``"C9"`` or ``"k"``), or ``None``.

    Examples
    --------
    >>> law_color("proposed"), law_color("ocp"), law_color("no such law")
    ('C0', 'k', None)
    """
    from acvf_design.laws import law_names

    if law == "ocp":
        return BEST_FOUND_COLOR
    names = law_names()
    return f"C{names.index(law) % 10}" if law in names else None


def run_colors(runs: Sequence[Any]) -> list[str | None]:
    """One colour per run: the law's own where each law flies once, else the axes' cycle (runs of one law)."""
    laws = [getattr(run, "law", None) for run in runs]
    if len(set(laws)) < len(laws):
        return [None] * len(runs)
    return [law_color(law) if law else None for law in laws]


def plot_runs(
    runs: Sequence[Any],
    axes: Any = None,
    labels: Sequence[str] | None = None,
    zoom: tuple[float, float] | None = (-0.5, 0.5),
    title: str | None = None,
) -> Any:
    """Overlay ``runs`` (:class:`~acvf_design.sim.results.SimResult`) on four panels; returns the figure.

    Each run is drawn in its law's colour (:func:`law_color`) where each law flies once, with the path
    dashed under the trajectories and the settling band (±0.2 m) shaded on the error panel.

    Parameters
    ----------
    runs
        The runs to draw (:class:`~acvf_design.sim.results.SimResult`, with a history).
    axes
        The four panels of an earlier figure (a 2x2 array or ``fig.axes[:4]``) to draw into; ``None``
        for a new :mod:`matplotlib.pyplot` figure.
    labels
        One legend entry per run; default each run's label, else its law.
    zoom
        The error range (m) of an inset that zooms on the last 80 % of the run; ``None`` for no inset.
    title
        The figure's title above the panels, or ``None`` for none.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from acvf_design.sim.simulate import simulate
    >>> run = simulate("10*sin(0.05*x)", "proposed", duration=1.0, dt=0.01)
    >>> fig = Figure()
    >>> plot_runs([run], axes=fig.subplots(2, 2), zoom=None) is fig
    True
    >>> [ax.get_title() for ax in fig.axes]
    ['(a) trajectory', '(b) course angle', '(c) tracking error', '(d) lateral acceleration']
    """
    if axes is None:
        fig, axes = pyplot().subplots(2, 2, figsize=(11, 8))
    else:
        fig = np.ravel(axes)[0].figure
    ax_traj, ax_course, ax_err, ax_acc = np.ravel(axes)
    labels = list(labels) if labels is not None else [r.label or r.law for r in runs]
    drawn = []
    for run, label, color in zip(runs, labels, run_colors(runs), strict=True):
        h = run.history
        line = ax_traj.plot(h["x"], h["y"], label=label, color=color)[0]
        color = line.get_color()
        ax_traj.plot(h["x"][0], h["y"][0], "o", color=color, ms=4)
        ax_course.plot(h["t"], np.degrees(h["chi"]), label=label, color=color)
        ax_err.plot(h["t"], h["e"], label=label, color=color)
        ax_acc.plot(h["t"], h["a_u"], label=label, color=color)
        drawn.append(color)
    _draw_paths(ax_traj, runs)
    ax_traj.set(xlabel="x (m)", ylabel="y (m)", title="(a) trajectory")
    ax_traj.set_aspect("equal", adjustable="datalim")
    ax_course.set(xlabel="t (s)", ylabel="course χ (deg)", title="(b) course angle")
    ax_err.set(xlabel="t (s)", ylabel="e (m)", title="(c) tracking error")
    ax_acc.set(xlabel="t (s)", ylabel="a_u (m/s²)", title="(d) lateral acceleration")
    ax_err.axhspan(-0.2, 0.2, color="0.9", zorder=0)
    if zoom is not None and runs:
        t_end = max(float(r.history["t"][-1]) for r in runs)
        inset = ax_err.inset_axes([0.45, 0.45, 0.5, 0.45])
        for run, color in zip(runs, drawn, strict=True):
            inset.plot(run.history["t"], run.history["e"], color=color)
        inset.set_xlim(0.2 * t_end, t_end)
        inset.set_ylim(*zoom)
        inset.axhline(0.2, color="0.6", lw=0.6, ls="--")
        inset.axhline(-0.2, color="0.6", lw=0.6, ls="--")
        inset.set_title("zoom: e (m) against t (s)", fontsize=8)
        inset.tick_params(labelsize=7)
    for ax in (ax_traj, ax_course, ax_err, ax_acc):
        ax.grid(True, alpha=0.3)
    # the legend goes below the four panels, off the data (one entry per run, and the path)
    handles, names = ax_traj.get_legend_handles_labels()
    for old in fig.legends:
        old.remove()
    rows = math.ceil(len(names) / 5) if names else 0
    bottom = min(0.2, 0.035 * rows + 0.01)
    if names:
        fig.legend(handles, names, loc="lower center", ncol=min(5, len(names)), fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0.0, bottom, 1.0, 0.97 if title else 1.0))  # one layout: the legend's rows and the title kept clear
    return fig


def _draw_paths(ax: Any, runs: Sequence[Any]) -> None:
    """Draw each distinct path once, over the x-range the runs cover."""
    from acvf_design.paths import parse_path

    seen: set[str] = set()
    for run in runs:
        if run.path in seen:
            continue
        seen.add(run.path)
        spec = run.spec
        if spec is None:
            try:
                spec = parse_path(run.path)
            except Exception:
                continue
        if spec.is_curve:
            for i, line in enumerate(spec.polylines()):
                label = f"path {run.path}" if (len(seen) == 1 and i == 0) else None
                ax.plot(line[:, 0], line[:, 1], "k--", lw=1.0, label=label)
            continue
        xs = np.asarray(run.history["x"])
        lo, hi = float(np.min(xs)), float(np.max(xs))
        pad = 0.05 * max(hi - lo, 1.0)
        grid = np.linspace(lo - pad, hi + pad, 600)
        try:
            ys = spec.evaluate(grid)["f"]
        except Exception:
            continue
        ax.plot(grid, ys, "k--", lw=1.0, label=f"path y = {run.path}" if len(seen) == 1 else None)


def degrees(value: float) -> float:
    """Radians to degrees (for labels)."""
    return math.degrees(value)


__all__ = ["law_color", "plot_runs", "pyplot", "save_figure"]
