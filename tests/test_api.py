"""The notebook API: ``import acvf_design as acvf`` gives functions and classes, not modules of the same name."""

from __future__ import annotations

import json
import types

import matplotlib
import pytest

import acvf_design as acvf


@pytest.mark.parametrize("name", [n for n in acvf.__all__ if n not in ("__version__", "laws")])
def test_every_public_name_is_a_function_or_a_class(name: str):
    value = getattr(acvf, name)
    assert not isinstance(value, types.ModuleType)
    assert callable(value)


def test_laws_is_the_registry():
    assert "proposed" in acvf.laws.law_names()
    assert acvf.get_law("nelson").name == "nelson"


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError):
        acvf.no_such_thing  # noqa: B018


def test_notebook_flow_short_summary_strict_json_and_plot_on_the_current_backend():
    backend = matplotlib.get_backend()
    spec = acvf.parse_path("10*sin(0.05*x)")
    assert isinstance(spec, acvf.ExplicitPath)
    run = acvf.simulate(spec, "proposed", (-100.0, -20.0, 1.5708), duration=3.0)
    text = repr(run)
    assert len(text.splitlines()) <= 4 and len(text) < 400 and "proposed" in text
    json.dumps(run.to_dict(), allow_nan=False)
    figure = run.plot()
    assert hasattr(figure, "savefig")
    assert matplotlib.get_backend() == backend


def test_typed_specs_come_from_parse_path():
    assert isinstance(acvf.parse_path("implicit: x**2 + y**2 - 2500"), acvf.ImplicitCurve)
    assert isinstance(acvf.parse_path("parametric: 50*cos(t), 50*sin(t); t in [0, 2*pi]"), acvf.ParametricCurve)
