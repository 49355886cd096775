"""What a report runs: the user's request (:class:`ReportOptions`), the study sizes (:class:`Settings`), and what the
section builders share while it runs (:class:`Context`).

Two sizes: the default (every study the report shows; ``acvf report`` prints how long each part
took), and ``quick`` (short horizons, small samples: for tests and a
first look; its numbers are *not* the paper's comparison and the page says so).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acvf_design.errors import ParameterError
from acvf_design.paths import PathSpec, parse_path
from acvf_design.sim.model import Model
from acvf_design.sim.scenarios import Scenario
from acvf_design.studies import general_curves, montecarlo_laws, ocp_gap, sensitivity


@dataclass(frozen=True)
class Settings:
    """Sizes of the studies a report runs (see the module docstring); every field is recorded in ``results.json``.

    The default sizes are the study modules' own constants (e.g. :data:`acvf_design.studies.ocp_gap.DEFAULT_FRACTIONS`);
    :data:`QUICK` shrinks them for tests and a first look.

    Attributes
    ----------
    quick
        These are the quick sizes (the Monte Carlo and tuned sections fly :data:`QUICK_LAWS`; the page says
        the numbers are not the paper's comparison).
    horizon_s
        Horizon override (s) of the reproduction and baseline runs (``None``: each scenario's own).
    nelson_kappas, nelson_epss
        κ and ε of the Nelson-gains sensitivity study (:func:`~acvf_design.studies.sensitivity.nelson_gains`).
    chatter_epss, sign_dts
        ε and RK4 steps (s) of the chattering study (:func:`~acvf_design.studies.sensitivity.chattering`).
    horizons
        Horizons (s) of the horizon study (:func:`~acvf_design.studies.sensitivity.horizon`).
    arcsine_etas, arcsine_epss
        η and ε of the arcsine reconstructions (:func:`~acvf_design.studies.sensitivity.arcsine_reconstructions`).
    baseline_scenarios
        Scenarios of the Baselines section (``None``: every shipped scenario).
    front_fractions
        OCP: fractions of the horizon on the Table I front (the laws' settling times are added).
    ocp_horizon_s
        OCP: horizon (s) of the Table I front (``None``: the scenario's 15 s).
    front_perturbations
        OCP: perturbed copies of each law start per point of the Table I front.
    ocp_perturbations
        OCP: perturbed copies of each law start for the bound at the proposed law's settling time.
    ocp_other_scenarios
        OCP: also bound the proposed law on the other paper scenarios.
    verify_samples
        Samples of each check of the Stability section's verification.
    mc_cases, mc_duration_s
        Monte Carlo cases and their horizon (s) of that verification.
    map_k, map_eta
        Gains k (1/m) and η (rad/s) of the stability map over gains.
    map_wind_speeds, map_wind_directions_deg
        Wind speeds (m/s) and directions (deg, toward) of the wind map and of the laws' Monte Carlo section.
    map_starts, map_duration_s
        Starts per map cell (and per Monte Carlo wind) and their horizon (s).
    map_verify_samples
        V̇ samples per cell of the maps.
    curves_duration_s, curves_directions
        Horizon (s) and directions (``"ccw"``, ``"cw"``) of the general-curves section.
    curves_verify_samples
        Samples of each verification of the general-curves section.
    curves_baselines
        Fly the baselines on the curve scenarios in that section.
    curves_history_dt
        Step (s) of the recorded curve runs (figure, flags, warm starts); the metrics stay at every step.
    user_duration_s
        Horizon (s) of a user's own path (``acvf report --path``) when ``--duration`` is not given.

    Examples
    --------
    >>> DEFAULT.front_fractions, QUICK.front_fractions
    ((0.2, 0.3, 0.5, 0.8), (0.9,))
    """

    quick: bool
    #: Horizon override of the reproduction and baseline runs (None: each scenario's own).
    horizon_s: float | None
    nelson_kappas: tuple[float, ...]
    nelson_epss: tuple[float, ...]
    chatter_epss: tuple[float, ...]
    sign_dts: tuple[float, ...]
    horizons: tuple[float, ...]
    arcsine_etas: tuple[float, ...]
    arcsine_epss: tuple[float, ...]
    #: Scenarios of the Baselines section (None: every shipped scenario).
    baseline_scenarios: tuple[str, ...] | None
    #: OCP: fractions of the horizon on the Table I front (the laws' settling times are added).
    front_fractions: tuple[float, ...]
    #: OCP: horizon of the Table I front (None: the scenario's 15 s).
    ocp_horizon_s: float | None
    #: OCP: perturbed copies of each law start per point of the Table I front.
    front_perturbations: int
    #: OCP: perturbed copies of each law start for the bound at the proposed law's settling time.
    ocp_perturbations: int
    #: OCP: also bound the proposed law on the other paper scenarios.
    ocp_other_scenarios: bool
    verify_samples: int
    mc_cases: int
    mc_duration_s: float
    map_k: tuple[float, ...]
    map_eta: tuple[float, ...]
    map_wind_speeds: tuple[float, ...]
    map_wind_directions_deg: tuple[float, ...]
    map_starts: int
    map_duration_s: float
    map_verify_samples: int
    curves_duration_s: float
    curves_directions: tuple[str, ...]
    curves_verify_samples: int
    curves_baselines: bool
    #: Step (s) of the recorded curve runs (figure, flags, warm starts); the metrics stay at every step.
    curves_history_dt: float | None
    user_duration_s: float

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (tuples as lists).

        Returns
        -------
        dict
            The fields by name.

        Examples
        --------
        >>> QUICK.to_dict()["map_wind_directions_deg"]
        [30.0, 210.0]
        """
        from dataclasses import asdict

        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


DEFAULT = Settings(
    quick=False,
    horizon_s=None,
    baseline_scenarios=None,
    nelson_kappas=sensitivity.NELSON_KAPPAS,
    nelson_epss=sensitivity.NELSON_EPSS,
    chatter_epss=sensitivity.CHATTER_EPSS,
    sign_dts=sensitivity.SIGN_DTS,
    horizons=sensitivity.HORIZONS,
    arcsine_etas=sensitivity.ARCSINE_ETAS,
    arcsine_epss=sensitivity.ARCSINE_EPSS,
    front_fractions=ocp_gap.DEFAULT_FRACTIONS,
    ocp_horizon_s=None,
    front_perturbations=ocp_gap.FRONT_PERTURBATIONS,
    ocp_perturbations=ocp_gap.BOUND_PERTURBATIONS,
    ocp_other_scenarios=True,
    verify_samples=2**16,
    mc_cases=64,
    mc_duration_s=20.0,
    map_k=(0.06, 0.12, 0.24),
    map_eta=(0.5, 1.0, 2.0),
    map_wind_speeds=montecarlo_laws.WIND_SPEEDS,
    map_wind_directions_deg=montecarlo_laws.WIND_DIRECTIONS_DEG,
    map_starts=montecarlo_laws.STARTS,
    map_duration_s=montecarlo_laws.DURATION_S,
    map_verify_samples=4096,
    curves_duration_s=general_curves.DURATION_S,
    curves_directions=("ccw", "cw"),
    curves_verify_samples=general_curves.VERIFY_SAMPLES,
    curves_baselines=True,
    curves_history_dt=general_curves.HISTORY_DT,
    user_duration_s=30.0,
)

QUICK = Settings(
    quick=True,
    horizon_s=5.0,
    baseline_scenarios=("table1", "parabola1"),
    nelson_kappas=(math.pi / 2, 5.0),
    nelson_epss=(1.0, 0.001),
    chatter_epss=(1.0, 0.01),
    sign_dts=(1e-3,),
    horizons=(2.5, 5.0),
    arcsine_etas=(1.0,),
    arcsine_epss=(1.0,),
    front_fractions=(0.9,),
    ocp_horizon_s=6.0,
    front_perturbations=0,
    ocp_perturbations=0,
    ocp_other_scenarios=False,
    verify_samples=4096,
    mc_cases=8,
    mc_duration_s=5.0,
    map_k=(0.12, 0.24),
    map_eta=(1.0,),
    map_wind_speeds=(5.0,),
    map_wind_directions_deg=(30.0, 210.0),
    map_starts=16,
    map_duration_s=5.0,
    map_verify_samples=1024,
    curves_duration_s=5.0,
    curves_directions=("ccw",),
    curves_verify_samples=1024,
    curves_baselines=False,
    curves_history_dt=general_curves.HISTORY_DT,
    user_duration_s=6.0,
)

#: Laws of the quick report's Monte Carlo and tuned sections.
QUICK_LAWS = ("proposed", "gvf")


@dataclass(frozen=True)
class UserCase:
    """A user's own path (``acvf report --path``): the text, a start, the model and the horizon.

    Attributes
    ----------
    path
        The path's text.
    start
        ``(x, y, chi)`` in m, m and radians.
    model
        Airspeed and wind.
    duration
        Horizon (s).
    direction
        ``"ccw"`` or ``"cw"`` for a closed curve (None: its default).
    parsed
        The spec the command line made of the text (parsed once, at the edge); without it the text is parsed on first use.

    Examples
    --------
    >>> case = UserCase("0.01*x**2", (-100.0, 20.0, 0.0), Model(), 30.0)
    >>> case.scenario(("proposed",)).name
    'user'
    """

    path: str
    start: tuple[float, float, float]
    model: Model
    duration: float
    direction: str | None = None
    parsed: PathSpec | None = field(default=None, compare=False, repr=False)

    def spec(self) -> PathSpec:
        """The parsed path, flown in this case's direction (curves only).

        Returns
        -------
        PathSpec
            The spec (parsed once).

        Examples
        --------
        >>> UserCase("0.01*x**2", (-100.0, 20.0, 0.0), Model(), 30.0).spec().text
        '0.01*x**2'
        """
        if self.parsed is None:
            object.__setattr__(self, "parsed", parse_path(self.path, direction=self.direction))
        return self.parsed  # type: ignore[return-value]

    def scenario(self, laws: tuple[str, ...]) -> Scenario:
        """The case as a :class:`~acvf_design.sim.scenarios.Scenario` (name ``user``) flying ``laws``.

        Parameters
        ----------
        laws
            The laws of the scenario.

        Returns
        -------
        Scenario
            The scenario, its title saying what the user asked for.

        Examples
        --------
        >>> UserCase("0.01*x**2", (-100.0, 20.0, 0.0), Model(), 30.0).scenario(("proposed", "lqr")).laws
        ('proposed', 'lqr')
        """
        x, y, chi = self.start
        title = (
            f"your path {self.path}{f' ({self.direction})' if self.direction else ''}, start ({x:g}, {y:g}) m at {math.degrees(chi):g} deg, "
            f"v_a {self.model.airspeed:g} m/s, wind {self.model.wind_speed:g} m/s toward {math.degrees(self.model.wind_direction):g} deg"
        )
        return Scenario(
            name="user",
            title=title,
            source="acvf report --path",
            path=self.path,
            start=self.start,
            model=self.model,
            duration=self.duration,
            laws=laws,
            direction=self.direction,
        )


@dataclass(frozen=True)
class ReportOptions:
    """One ``acvf report`` request.

    Attributes
    ----------
    out
        The report folder (created, or replaced when it holds an earlier report).
    quick
        Small studies (see :data:`QUICK`).
    user
        A user's path (``acvf report --path``), or None for the paper's scenarios.
    command
        The command line, for the provenance section.
    jobs
        Sections built at once, in worker processes (1: one after another in this process; None: one per CPU).
        ``results.json`` does not depend on it, apart from the run times.

    Examples
    --------
    >>> options = ReportOptions(Path("report"), quick=True)
    >>> options.mode, options.settings is QUICK
    ('paper', True)
    """

    out: Path
    quick: bool = False
    user: UserCase | None = None
    command: list[str] = field(default_factory=list)
    jobs: int | None = 1

    @property
    def settings(self) -> Settings:
        """The study sizes."""
        return QUICK if self.quick else DEFAULT

    @property
    def mode(self) -> str:
        """``"paper"`` or ``"user"``."""
        return "paper" if self.user is None else "user"


@dataclass
class Context:
    """Shared state of one report build.

    Attributes
    ----------
    options
        The request.
    folder
        The folder being built (a temporary folder beside the final one).
    step
        Called with a label as each step starts (the progress bar's postfix).
    comparisons
        :class:`~acvf_design.analysis.compare.Comparison` of each scenario flown by the Baselines section, by
        scenario name; later sections reuse these runs (e.g. as OCP warm starts) instead of flying them again.
    results
        The finished sections' entries of ``results.json``, by key.

    Examples
    --------
    >>> ctx = Context(ReportOptions(Path("report")), Path("report.building"))
    >>> ctx.figures, ctx.settings is DEFAULT
    (PosixPath('report.building/figures'), True)
    """

    options: ReportOptions
    folder: Path
    step: Callable[[str], None] = lambda _label: None
    comparisons: dict[str, Any] = field(default_factory=dict)
    results: dict[str, Any] = field(default_factory=dict)

    @property
    def settings(self) -> Settings:
        """The study sizes."""
        return self.options.settings

    @property
    def figures(self) -> Path:
        """The figures folder."""
        return self.folder / "figures"


def check_duration(duration: float) -> float:
    """A finite positive horizon, or a :class:`ParameterError`.

    Parameters
    ----------
    duration
        The horizon (s).

    Returns
    -------
    float
        The horizon.

    Raises
    ------
    ParameterError
        For zero, a negative or a non-finite horizon.

    Examples
    --------
    >>> check_duration(6)
    6.0
    """
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"--duration must be a positive number of seconds, got {duration:g}")
    return float(duration)


__all__ = ["DEFAULT", "QUICK", "QUICK_LAWS", "Context", "ReportOptions", "Settings", "UserCase", "check_duration"]
