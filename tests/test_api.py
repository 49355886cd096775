"""The notebook API: ``import acvf_design as acvf`` gives functions and classes (not modules of the same name), loaded on
first use and declared in ``__init__.pyi``; ``generate_code`` writes what ``acvf derive --out`` writes, byte for byte."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
import types
from collections.abc import Mapping
from pathlib import Path

import matplotlib
import pytest
from cli_checks import run_cli

import acvf_design as acvf
from acvf_design.errors import ParameterError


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


# --- the main job: generate_code is what `acvf derive --out` writes ---------------------------------------------------

DERIVE_CASES = [
    ("10*sin(0.05*x)", {}, []),
    ("0.008*x**2", {"frame": "ned", "precision": "float", "prefix": "para", "bank_limit": 35.0}, ["--frame", "ned", "--precision", "float", "--prefix", "para", "--bank-limit", "35"]),
    ("implicit: x**2/6400 + y**2/1600 - 1", {"law": "nelson", "frame": "ned"}, ["--law", "nelson", "--frame", "ned"]),
    ("A*sin(0.05*x)", {"path_params": {"A": 10.0}, "prefix": "fam"}, ["--path-param", "A=10", "--prefix", "fam"]),
]


def _read_folder(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize(("path", "kwargs", "argv"), DERIVE_CASES, ids=["table1", "ned-float-prefix", "implicit-nelson", "family"])
def test_generate_code_writes_what_acvf_derive_writes_byte_for_byte(tmp_path, capsys, path, kwargs, argv):
    rc, _, err = run_cli(capsys, "derive", "--path", path, *argv, "--out", str(tmp_path / "cli"))
    assert rc == 0, err
    files = acvf.generate_code(path, **kwargs)  # the file map
    written = acvf.generate_code(path, tmp_path / "api", **kwargs)  # a folder
    cli = _read_folder(tmp_path / "cli")
    assert {name: text.encode("utf-8") for name, text in files.items()} == cli
    assert _read_folder(tmp_path / "api") == cli
    assert dict(written) == dict(files)


def test_generate_code_takes_a_spec_or_a_derivation_and_returns_a_read_only_file_map():
    spec = acvf.parse_path("10*sin(0.05*x)")
    files = acvf.generate_code(spec)
    assert isinstance(files, acvf.GeneratedFolder) and isinstance(files, Mapping)
    assert list(files)[:3] == ["guidance.py", "guidance.c", "guidance.h"]
    assert dict(acvf.generate_code(acvf.derive(spec, "proposed"))) == dict(files)
    assert files.warnings == () and files.peak_turn_rate > 0
    assert "guidance.c" in repr(files) and len(repr(files)) < 300
    with pytest.raises(TypeError):
        files["guidance.c"] = ""  # type: ignore[index]


def test_generate_code_refuses_bad_options_and_foreign_folders(tmp_path):
    derivation = acvf.derive("10*sin(0.05*x)")
    with pytest.raises(ParameterError, match="frame"):
        acvf.generate_code(derivation, frame="enu")
    with pytest.raises(ParameterError, match="prefix"):
        acvf.generate_code(derivation, prefix="not an identifier")
    with pytest.raises(ParameterError, match="derivation"):
        acvf.generate_code(derivation, law="nelson")
    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "mine.txt").write_text("keep")
    with pytest.raises(ParameterError, match="does not hold acvf derive output"):
        acvf.generate_code("10*sin(0.05*x)", foreign)
    assert _read_folder(foreign) == {"mine.txt": b"keep"}


def test_an_explicit_prefix_names_the_files_and_none_keeps_the_contract_names():
    default = acvf.generate_code("0.008*x**2")
    named = acvf.generate_code("0.008*x**2", prefix="acvf")
    assert "guidance.c" in default and "GUIDANCE_H_INCLUDED" in default["guidance.h"]
    assert "acvf_guidance.c" in named and "ACVF_H" in named["acvf_guidance.h"]


# --- the namespace: lazy names, the stub, the deprecated alias ---------------------------------------------------------


def test_ocp_is_a_deprecated_alias_of_solve_ocp():
    with pytest.warns(DeprecationWarning, match="solve_ocp"):
        alias = acvf.ocp
    assert alias is acvf.solve_ocp
    assert "ocp" not in acvf.__all__ and "solve_ocp" in acvf.__all__


def _stub() -> dict[str, tuple[str, str]]:
    """``{name: (module, attribute)}`` the stub declares, and its ``__all__``."""
    tree = ast.parse((Path(acvf.__file__).parent / "__init__.pyi").read_text(encoding="utf-8"))
    names: dict[str, tuple[str, str]] = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                names[alias.asname or alias.name] = (node.module or "", alias.name)
    return names


def test_the_stub_declares_every_public_name_from_where_it_loads():
    stub = _stub()
    tree = ast.parse((Path(acvf.__file__).parent / "__init__.pyi").read_text(encoding="utf-8"))
    declared_all = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == "__all__")  # type: ignore[attr-defined]
    assert sorted(declared_all) == sorted(acvf.__all__)
    assert sorted(stub) == sorted(acvf.__all__)
    for name, (module, attribute) in acvf._API.items():
        assert stub[name] == (module, attribute), name


def test_importing_the_package_loads_none_of_the_heavy_modules():
    code = "import sys, acvf_design; print(sorted(m for m in ('sympy', 'numpy', 'casadi', 'jsbsim', 'scipy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
    assert set(acvf.__all__) <= set(dir(acvf))


def test_every_module_imports_without_side_effects_for_doctest_collection(tmp_path):
    # pytest --doctest-modules imports every module of the package: none may write files (a cache, a log)
    # or warn on import, wherever it is imported from
    home, work = tmp_path / "home", tmp_path / "work"
    home.mkdir()
    work.mkdir()
    code = (
        "import importlib, pkgutil, warnings, acvf_design\n"
        "warnings.simplefilter('error')\n"
        "names = [m.name for m in pkgutil.walk_packages(acvf_design.__path__, 'acvf_design.')]\n"
        "for name in names: importlib.import_module(name)\n"
        "print(len(names))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("ACVF_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(HOME=str(home), PYTHONPATH=str(Path(acvf.__file__).parents[1]) + os.pathsep + env.get("PYTHONPATH", ""))
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=work, env=env, timeout=300)
    assert run.returncode == 0, run.stderr
    assert int(run.stdout) > 100
    assert list(work.rglob("*")) == []
    written = sorted(str(p.relative_to(home)) for p in home.rglob("*") if p.is_file())
    assert written == [], f"importing the modules wrote {len(written)} files under HOME (a module computes at import): {written[:3]}"
