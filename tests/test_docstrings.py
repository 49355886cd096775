"""The public API's docstrings, in the spirit of python-control's docstring test.

For every function and class of the top-level namespace (``acvf_design.__all__``) and their public
methods, and for every function and class a module of the package lists in its ``__all__`` (what it
declares public; what it does not list is internal): every parameter of the signature is named in the numpydoc ``Parameters`` section (a class's
constructor parameters may be under ``Attributes``, as dataclasses document them); every top-level
function that returns something has a ``Returns`` (or ``Yields``) section, and every top-level function
and class an ``Examples`` section (which ``pytest --doctest-modules`` runs). Properties are attributes
and are left to the class.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import acvf_design as acvf

#: A numpydoc section header: a title line, then a line of dashes as long.
_HEADER = re.compile(r"^(?P<title>[A-Z][A-Za-z ]+)\n(?P<rule>-+)\n", re.M)
#: A parameter line in a section: ``name``, ``name : type``, ``x, y : float``, ``*args``, ``**kwargs``.
_ENTRY = re.compile(r"^(?P<names>\*{0,2}[A-Za-z_]\w*(?:\s*,\s*\*{0,2}[A-Za-z_]\w*)*)\s*(?::.*)?$")


def sections(doc: str) -> dict[str, str]:
    """``{title: body}`` of the numpydoc sections of a (dedented) docstring."""
    out: dict[str, str] = {}
    matches = [m for m in _HEADER.finditer(doc) if len(m["rule"]) == len(m["title"].rstrip())]
    for i, match in enumerate(matches):
        end = matches[i + 1].start() if i + 1 < len(matches) else len(doc)
        out[match["title"].strip()] = doc[match.end() : end]
    return out


def documented_names(body: str) -> set[str]:
    """Parameter names listed in a section's body (its unindented lines)."""
    names: set[str] = set()
    for line in body.splitlines():
        if not line or line[0].isspace():
            continue
        match = _ENTRY.match(line.strip())
        if match:
            names.update(name.strip().lstrip("*") for name in match["names"].split(","))
    return names


def _parameters(obj: object, skip_first: bool) -> list[str]:
    try:
        signature = inspect.signature(obj)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return []
    params = list(signature.parameters.values())
    if skip_first and params and params[0].name in ("self", "cls"):
        params = params[1:]
    return [p.name for p in params]


def _returns_something(obj: object) -> bool:
    try:
        annotation = inspect.signature(obj).return_annotation  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return True
    return annotation not in (None, "None")  # no annotation: taken to return something


def problems(obj: object, *, kind: str, examples: bool) -> list[str]:
    """What the docstring of ``obj`` (a ``"function"``, ``"class"`` or ``"method"``) lacks."""
    doc = inspect.getdoc(obj) or ""
    if not doc:
        return ["no docstring"]
    found = sections(doc)
    out = []
    if kind == "class":
        params = _parameters(obj, skip_first=False)
        listed = documented_names(found.get("Parameters", "")) | documented_names(found.get("Attributes", ""))
    else:
        params = _parameters(obj, skip_first=kind == "method")
        listed = documented_names(found.get("Parameters", "")) | documented_names(found.get("Other Parameters", ""))
    missing = [p for p in params if p not in listed]
    if missing:
        out.append(f"parameters not documented: {', '.join(missing)}")
    if kind == "function" and _returns_something(obj) and not ({"Returns", "Yields"} & set(found)):
        out.append("no Returns section")
    if examples and "Examples" not in found:
        out.append("no Examples section")
    return out


def _public_methods(cls: type) -> list[tuple[str, object]]:
    """Methods of ``cls`` defined in this package (not inherited from the standard library), public, not properties."""
    out = []
    for name, value in inspect.getmembers(cls):
        if name.startswith("_"):
            continue
        raw = inspect.getattr_static(cls, name)
        if isinstance(raw, (property,)) or type(raw).__name__ == "cached_property":
            continue
        function = raw.__func__ if isinstance(raw, (staticmethod, classmethod)) else raw
        if not inspect.isfunction(function) or not (function.__module__ or "").startswith("acvf_design"):
            continue
        out.append((name, value))
    return out


def _targets() -> list[tuple[str, object, str, bool]]:
    """``(label, object, kind, examples required)`` for every public callable of the top-level namespace."""
    out = []
    for name in acvf.__all__:
        if name in ("__version__", "laws"):
            continue
        value = getattr(acvf, name)
        if inspect.isclass(value):
            out.append((name, value, "class", True))
            out += [(f"{name}.{method}", member, "method", False) for method, member in _public_methods(value)]
        else:
            out.append((name, value, "function", True))
    return out


TARGETS = _targets()


def _module_targets() -> list[tuple[str, object, str]]:
    """``(module:name, object, kind)`` for every function and class a module defines and lists in its ``__all__``."""
    out = []
    for info in pkgutil.walk_packages(acvf.__path__, "acvf_design."):
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", ()):
            value = getattr(module, name, None)
            if getattr(value, "__module__", None) != module.__name__:
                continue  # re-exported: checked where it is defined
            if inspect.isclass(value):
                out.append((f"{info.name}:{name}", value, "class"))
            elif inspect.isfunction(value):
                out.append((f"{info.name}:{name}", value, "function"))
    return out


MODULE_TARGETS = _module_targets()


@pytest.mark.parametrize(("label", "obj", "kind", "examples"), TARGETS, ids=[t[0] for t in TARGETS])
def test_public_docstring_documents_every_parameter_the_result_and_an_example(label, obj, kind, examples):
    found = problems(obj, kind=kind, examples=examples)
    assert not found, f"{label}: " + "; ".join(found)


@pytest.mark.parametrize(("label", "obj", "kind"), MODULE_TARGETS, ids=[t[0] for t in MODULE_TARGETS])
def test_every_public_function_of_a_module_documents_its_parameters_its_result_and_an_example(label, obj, kind):
    found = problems(obj, kind=kind, examples=True)
    assert not found, f"{label}: " + "; ".join(found)


def test_the_module_walk_finds_the_modules_public_functions():
    labels = {label for label, _, _ in MODULE_TARGETS}
    assert {"acvf_design.laws.generate:generate_code", "acvf_design.sim.simulate:simulate"} <= labels
    assert not any(label.endswith(":simulate") and not label.startswith("acvf_design.sim.simulate") for label in labels)


MODULES_WITHOUT_ALL = sorted(
    info.name
    for info in pkgutil.walk_packages(acvf.__path__, "acvf_design.")
    if not info.ispkg and not hasattr(importlib.import_module(info.name), "__all__")
)


def test_every_module_declares_what_it_makes_public():
    """A module's ``__all__`` says what is public (and so documented, above); everything else is internal."""
    assert not MODULES_WITHOUT_ALL, f"no __all__ in {MODULES_WITHOUT_ALL}"


def test_the_checker_sees_a_missing_parameter_a_missing_returns_and_a_missing_example():
    def documented(a: int, b: int = 0) -> int:
        """Add.

        Parameters
        ----------
        a, b : int
            Terms.

        Returns
        -------
        int
            The sum.

        Examples
        --------
        >>> documented(1, 2)
        3
        """
        return a + b

    def undocumented(a: int, extra: int = 0) -> int:
        """Add.

        Parameters
        ----------
        a
            A term.
        """
        return a + extra

    assert problems(documented, kind="function", examples=True) == []
    assert problems(undocumented, kind="function", examples=True) == [
        "parameters not documented: extra",
        "no Returns section",
        "no Examples section",
    ]
