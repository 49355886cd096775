"""acvf_design: design and check arccosine vector-field path-following guidance for UAVs.

The notebook API, python-control style::

    import acvf_design as acvf

    spec = acvf.parse_path("10*sin(0.05*x)")              # a typed spec, parsed once
    run = acvf.simulate(spec, "proposed", (-100, -20, 1.5708))  # start (x, y, chi) in m, m, rad
    print(run)                                            # a short summary
    run.plot()                                            # on the current matplotlib backend
    acvf.generate_code(spec, "guidance/")                 # the folder `acvf derive --out` writes

``acvf.derive`` gives every term of a law, ``acvf.generate_code`` its Python and C, ``acvf.compare``
flies several laws, ``acvf.simulate_batch`` many cases at once, ``acvf.verify`` checks the Lyapunov
claims, ``acvf.solve_ocp(acvf.OcpProblem(spec, settle_by=5.0))`` finds the best minimum-effort
trajectory found from many starts (a local optimum: an upper bound on the minimum), ``acvf.tune``
designs a law's gains, ``acvf.fly`` flies the generated code on a JSBSim 6-DoF airframe,
``acvf.run_sweep`` runs a resumable sweep, ``acvf.build_report`` the HTML report; ``acvf.Model`` is
the vehicle and wind, ``acvf.laws`` the law registry. Names load on first use, so importing the package
stays cheap (``__init__.pyi`` declares them for editors).
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any

from acvf_design.version import __version__

#: Public name -> (module, attribute) it lives in: one line per name, so a module that moves is one edit here.
_API: dict[str, tuple[str, str]] = {
    # paths and laws
    "parse_path": ("acvf_design.paths", "parse_path"),
    "PathSpec": ("acvf_design.paths", "PathSpec"),
    "ExplicitPath": ("acvf_design.paths", "ExplicitPath"),
    "ImplicitCurve": ("acvf_design.paths", "ImplicitCurve"),
    "ParametricCurve": ("acvf_design.paths", "ParametricCurve"),
    "derive": ("acvf_design.laws.derive", "derive"),
    "Derivation": ("acvf_design.laws.derive", "Derivation"),
    "get_law": ("acvf_design.laws", "get_law"),
    "law_names": ("acvf_design.laws", "law_names"),
    # the generated code
    "generate_code": ("acvf_design.laws.generate", "generate_code"),
    "GeneratedFolder": ("acvf_design.laws.generate", "GeneratedFolder"),
    # simulation
    "Model": ("acvf_design.sim.model", "Model"),
    "load_scenario": ("acvf_design.sim.scenarios", "load_scenario"),
    "simulate": ("acvf_design.sim.simulate", "simulate"),
    "simulate_batch": ("acvf_design.sim.simulate", "simulate_batch"),
    "SimResult": ("acvf_design.sim.results", "SimResult"),
    "BatchResult": ("acvf_design.sim.results", "BatchResult"),
    # JSBSim 6-DoF
    "fly": ("acvf_design.sixdof", "fly"),
    "FlightSetup": ("acvf_design.sixdof", "FlightSetup"),
    "FlightResult": ("acvf_design.sixdof", "FlightResult"),
    # analysis
    "compare": ("acvf_design.analysis.compare", "compare"),
    "Comparison": ("acvf_design.analysis.compare", "Comparison"),
    "verify": ("acvf_design.analysis.verify", "verify"),
    "VerificationResult": ("acvf_design.analysis.verify", "VerificationResult"),
    "VerifyOptions": ("acvf_design.analysis.verify", "VerifyOptions"),
    "solve_ocp": ("acvf_design.analysis.ocp", "solve_ocp"),
    "OcpProblem": ("acvf_design.analysis.ocp", "OcpProblem"),
    "OcpResult": ("acvf_design.analysis.ocp", "OcpResult"),
    "tune": ("acvf_design.analysis.tune", "tune"),
    "TuneCase": ("acvf_design.analysis.tune", "TuneCase"),
    "TuneResult": ("acvf_design.analysis.tune", "TuneResult"),
    # sweeps and the report
    "run_sweep": ("acvf_design.sweep.run", "run_sweep"),
    "SweepConfig": ("acvf_design.sweep.config", "SweepConfig"),
    "SweepSummary": ("acvf_design.sweep.run", "SweepSummary"),
    "build_report": ("acvf_design.report.build", "build_report"),
    "ReportOptions": ("acvf_design.report.config", "ReportOptions"),
    "ReportOutcome": ("acvf_design.report.build", "ReportOutcome"),
}

#: Old name -> the name that replaces it; each still works for one release, with a DeprecationWarning.
_DEPRECATED: dict[str, str] = {
    "ocp": "solve_ocp",
}

__all__ = ["__version__", "laws", *_API]


def __getattr__(name: str) -> Any:
    if name == "laws":
        return importlib.import_module("acvf_design.laws")
    if name in _DEPRECATED:
        new = _DEPRECATED[name]
        warnings.warn(f"acvf_design.{name} is deprecated; use acvf_design.{new}", DeprecationWarning, stacklevel=2)
        return __getattr__(new)  # not cached under the old name: every use warns
    if name not in _API:
        raise AttributeError(f"module 'acvf_design' has no attribute {name!r}")
    module, attribute = _API[name]
    value = getattr(importlib.import_module(module), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
