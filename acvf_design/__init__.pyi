"""Declarations of the names ``acvf_design`` loads on first use (see ``__init__.py``), for editors and type checkers."""

from acvf_design import laws as laws
from acvf_design.analysis.compare import Comparison as Comparison
from acvf_design.analysis.compare import compare as compare
from acvf_design.analysis.ocp import OcpProblem as OcpProblem
from acvf_design.analysis.ocp import OcpResult as OcpResult
from acvf_design.analysis.ocp import solve_ocp as solve_ocp
from acvf_design.analysis.tune import TuneCase as TuneCase
from acvf_design.analysis.tune import TuneResult as TuneResult
from acvf_design.analysis.tune import tune as tune
from acvf_design.analysis.verify import VerificationResult as VerificationResult
from acvf_design.analysis.verify import VerifyOptions as VerifyOptions
from acvf_design.analysis.verify import verify as verify
from acvf_design.laws import get_law as get_law
from acvf_design.laws import law_names as law_names
from acvf_design.laws.derive import Derivation as Derivation
from acvf_design.laws.derive import derive as derive
from acvf_design.laws.generate import GeneratedFolder as GeneratedFolder
from acvf_design.laws.generate import generate_code as generate_code
from acvf_design.paths import ExplicitPath as ExplicitPath
from acvf_design.paths import ImplicitCurve as ImplicitCurve
from acvf_design.paths import ParametricCurve as ParametricCurve
from acvf_design.paths import PathSpec as PathSpec
from acvf_design.paths import parse_path as parse_path
from acvf_design.report.build import ReportOutcome as ReportOutcome
from acvf_design.report.build import build_report as build_report
from acvf_design.report.config import ReportOptions as ReportOptions
from acvf_design.sim.model import Model as Model
from acvf_design.sim.results import BatchResult as BatchResult
from acvf_design.sim.results import SimResult as SimResult
from acvf_design.sim.scenarios import load_scenario as load_scenario
from acvf_design.sim.simulate import simulate as simulate
from acvf_design.sim.simulate import simulate_batch as simulate_batch
from acvf_design.sixdof import FlightResult as FlightResult
from acvf_design.sixdof import FlightSetup as FlightSetup
from acvf_design.sixdof import fly as fly
from acvf_design.sweep.config import SweepConfig as SweepConfig
from acvf_design.sweep.run import SweepSummary as SweepSummary
from acvf_design.sweep.run import run_sweep as run_sweep
from acvf_design.version import __version__ as __version__

__all__ = [
    "__version__",
    "laws",
    "parse_path",
    "PathSpec",
    "ExplicitPath",
    "ImplicitCurve",
    "ParametricCurve",
    "derive",
    "Derivation",
    "get_law",
    "law_names",
    "generate_code",
    "GeneratedFolder",
    "Model",
    "load_scenario",
    "simulate",
    "simulate_batch",
    "SimResult",
    "BatchResult",
    "fly",
    "FlightSetup",
    "FlightResult",
    "compare",
    "Comparison",
    "verify",
    "VerificationResult",
    "VerifyOptions",
    "solve_ocp",
    "OcpProblem",
    "OcpResult",
    "tune",
    "TuneCase",
    "TuneResult",
    "run_sweep",
    "SweepConfig",
    "SweepSummary",
    "build_report",
    "ReportOptions",
    "ReportOutcome",
]
