"""acvf_design: design and check arccosine vector-field path-following guidance for UAVs.

The notebook API, python-control style::

    import acvf_design as acvf

    spec = acvf.parse_path("10*sin(0.05*x)")              # a typed spec, parsed once
    run = acvf.simulate(spec, "proposed", (-100, -20, 1.5708))  # start (x, y, chi) in m, m, rad
    print(run)                                            # a short summary
    run.plot()                                            # on the current matplotlib backend

``acvf.derive`` gives every term of a law, ``acvf.compare`` flies several laws, ``acvf.verify``
checks the Lyapunov claims, ``acvf.ocp(acvf.OcpProblem(spec, settle_by=5.0))`` finds the best
minimum-effort trajectory found from many starts (a local optimum: an upper bound on the minimum), ``acvf.Model``
is the vehicle and wind, ``acvf.laws`` the law registry. Names load on first use, so importing
the package stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

from acvf_design.version import __version__

#: Public name -> (module, attribute) it lives in.
_API: dict[str, tuple[str, str]] = {
    "parse_path": ("acvf_design.paths", "parse_path"),
    "PathSpec": ("acvf_design.paths", "PathSpec"),
    "ExplicitPath": ("acvf_design.paths", "ExplicitPath"),
    "ImplicitCurve": ("acvf_design.paths", "ImplicitCurve"),
    "ParametricCurve": ("acvf_design.paths", "ParametricCurve"),
    "derive": ("acvf_design.laws.derive", "derive"),
    "Derivation": ("acvf_design.laws.derive", "Derivation"),
    "get_law": ("acvf_design.laws", "get_law"),
    "law_names": ("acvf_design.laws", "law_names"),
    "Model": ("acvf_design.sim.model", "Model"),
    "simulate": ("acvf_design.sim.simulate", "simulate"),
    "SimResult": ("acvf_design.sim.results", "SimResult"),
    "compare": ("acvf_design.analysis.compare", "compare"),
    "Comparison": ("acvf_design.analysis.compare", "Comparison"),
    "verify": ("acvf_design.analysis.verify", "verify"),
    "ocp": ("acvf_design.analysis.ocp", "solve_ocp"),
    "OcpProblem": ("acvf_design.analysis.ocp", "OcpProblem"),
    "load_scenario": ("acvf_design.sim.scenarios", "load_scenario"),
}

__all__ = ["__version__", "laws", *_API]


def __getattr__(name: str) -> Any:
    if name == "laws":
        return importlib.import_module("acvf_design.laws")
    if name not in _API:
        raise AttributeError(f"module 'acvf_design' has no attribute {name!r}")
    module, attribute = _API[name]
    value = getattr(importlib.import_module(module), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
