"""The cache cannot be hijacked (issue 21, item 2).

A cache folder that another user owns, or that others may write to, is not used; the fallback is a
private folder of this process, not a fixed name in the shared temporary folder; generated Python is
run from its source text (a planted ``.pyc`` beside it never runs); a cached shared library is loaded
only when its bytes match the digest recorded when it was built.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import py_compile
import shutil
import stat
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from cli_checks import json_error

from acvf_design import fileio
from acvf_design.errors import ConfigError
from acvf_design.program import Program

#: The cache's subfolders that hold code or what code is made from.
SUBFOLDERS = ("kernels", "kernels/__pycache__", "programs", "cse", "kernel_sources")


@pytest.fixture
def fresh(monkeypatch, tmp_path):
    """No private fallback yet and no warning given yet in this process; mkdtemp works under tmp_path."""
    monkeypatch.setattr(fileio, "_PRIVATE_CACHE", None, raising=False)
    monkeypatch.setattr(fileio, "_CACHE_WARNED", set(), raising=False)
    temp = tmp_path / "temp"
    temp.mkdir(mode=0o700)
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    return tmp_path


def _cache_warnings(caught) -> list[str]:
    return [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning) and "cache" in str(w.message)]


def _cache_dir_with_warnings():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        folder = fileio.cache_dir()
    return folder, _cache_warnings(caught)


def _assert_private_fallback(folder, configured) -> None:
    info = os.stat(folder)
    assert folder != configured
    assert folder.name.startswith("acvf_design-cache-")
    assert stat.S_IMODE(info.st_mode) == 0o700
    if hasattr(os, "getuid"):
        assert info.st_uid == os.getuid()
    assert folder != Path(tempfile.gettempdir()) / "acvf_design_cache"


def test_a_private_cache_folder_passes_and_is_made_private(fresh, monkeypatch):
    ok = fresh / "ok"
    ok.mkdir(mode=0o755)
    os.chmod(ok, 0o755)  # the usual home cache: owner-writable, readable by all
    monkeypatch.setenv("ACVF_CACHE_DIR", str(ok))
    folder, messages = _cache_dir_with_warnings()
    assert folder == ok and messages == []
    new = fresh / "new" / "cache"
    monkeypatch.setenv("ACVF_CACHE_DIR", str(new))
    folder, messages = _cache_dir_with_warnings()
    assert folder == new and messages == []
    for sub in ("", *SUBFOLDERS):
        assert stat.S_IMODE(os.stat(new / sub).st_mode) & 0o077 == 0, sub


def test_an_unwritable_cache_falls_back_to_one_private_folder_with_one_warning(fresh, monkeypatch):
    blocker = fresh / "a-file"
    blocker.write_text("not a folder\n")
    configured = blocker / "cache"
    monkeypatch.setenv("ACVF_CACHE_DIR", str(configured))
    folder, messages = _cache_dir_with_warnings()
    _assert_private_fallback(folder, configured)
    assert len(messages) == 1 and "\n" not in messages[0]
    assert str(configured) in messages[0] and str(folder) in messages[0] and "cannot be written" in messages[0]
    again, more = _cache_dir_with_warnings()
    assert again == folder and more == []  # made once per process, warned once
    assert all((folder / sub).is_dir() for sub in SUBFOLDERS)


@pytest.mark.parametrize("mode", [0o777, 0o775, 0o1777], ids=["0777", "0775", "1777"])
def test_a_group_or_world_writable_cache_folder_is_not_used(fresh, monkeypatch, mode):
    shared = fresh / f"shared{mode:o}"
    shared.mkdir()
    os.chmod(shared, mode)
    monkeypatch.setenv("ACVF_CACHE_DIR", str(shared))
    folder, messages = _cache_dir_with_warnings()
    _assert_private_fallback(folder, shared)
    assert len(messages) == 1 and "\n" not in messages[0] and str(shared) in messages[0] and "may write" in messages[0]
    assert sorted(os.listdir(shared)) == []  # nothing was created in it


def test_the_shared_temporary_folder_itself_is_never_the_cache(fresh, monkeypatch):
    real_tmp = "/tmp" if os.path.isdir("/tmp") else None
    if real_tmp is None or not os.stat(real_tmp).st_mode & 0o002:
        pytest.skip("no world-writable /tmp here")
    before = {sub: os.path.exists(os.path.join(real_tmp, sub)) for sub in SUBFOLDERS}
    monkeypatch.setenv("ACVF_CACHE_DIR", real_tmp)
    folder, messages = _cache_dir_with_warnings()
    _assert_private_fallback(folder, Path(real_tmp))
    assert len(messages) == 1 and "may write" in messages[0]
    assert {sub: os.path.exists(os.path.join(real_tmp, sub)) for sub in SUBFOLDERS} == before  # nothing made in /tmp


def test_a_subfolder_others_may_write_to_makes_the_cache_unusable(fresh, monkeypatch):
    cache = fresh / "cache"
    (cache / "kernels").mkdir(parents=True)
    os.chmod(cache, 0o700)
    os.chmod(cache / "kernels", 0o777)
    monkeypatch.setenv("ACVF_CACHE_DIR", str(cache))
    folder, messages = _cache_dir_with_warnings()
    _assert_private_fallback(folder, cache)
    assert len(messages) == 1 and str(cache / "kernels") in messages[0]


def test_a_cache_folder_owned_by_another_user_is_not_used(fresh, monkeypatch):
    if not hasattr(os, "getuid"):
        pytest.skip("no user ids here")
    theirs = fresh / "theirs"
    theirs.mkdir(mode=0o755)
    if os.getuid() == 0:
        os.chown(theirs, 54321, -1)
    else:
        uid = os.getuid()
        monkeypatch.setattr(os, "getuid", lambda: uid + 1)
    monkeypatch.setenv("ACVF_CACHE_DIR", str(theirs))
    folder, messages = _cache_dir_with_warnings()
    assert folder != theirs and folder.name.startswith("acvf_design-cache-")
    assert len(messages) == 1 and "owned by user id" in messages[0]


def test_the_command_line_warns_in_one_line_and_still_works(fresh, monkeypatch, capsys):
    from acvf_design.commands.cli import main

    shared = fresh / "shared"
    shared.mkdir()
    os.chmod(shared, 0o777)
    monkeypatch.setenv("ACVF_CACHE_DIR", str(shared))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = main(["derive", "--path", "0.01*x**2", "--out", str(fresh / "out"), "--json"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "Traceback" not in err and "internal error" not in err
    messages = _cache_warnings(caught)
    assert len(messages) == 1 and "\n" not in messages[0] and str(shared) in messages[0]
    assert os.listdir(shared) == []


def test_no_usable_cache_at_all_is_a_one_line_error(fresh, monkeypatch, capsys):
    from acvf_design.commands.cli import main

    blocker = fresh / "a-file"
    blocker.write_text("not a folder\n")
    monkeypatch.setenv("ACVF_CACHE_DIR", str(blocker / "cache"))
    monkeypatch.setattr(tempfile, "tempdir", str(blocker))  # no private folder can be made either
    with pytest.raises(ConfigError, match="ACVF_CACHE_DIR"):
        fileio.cache_dir()
    # a path no other test flies, so that nothing of it is memoised in this process and the cache is asked for
    rc = main(["simulate", "--path", "0.00123*x**2 + 0.25", "--duration", "0.1", "--json"])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("acvf: error:"), captured.err
    assert "ACVF_CACHE_DIR" in lines[0] and str(blocker / "cache") in lines[0] and json_error(captured.out, lines[0]) == "ConfigError"


# --- generated Python: never imported through __pycache__ -------------------------------------------------


def _plant_pyc(beside, tmp_path, marker, body):
    """Write a bytecode file for ``beside`` that a normal import would run without checking the source."""
    evil = tmp_path / "evil_source.py"
    evil.write_text(f"open({str(marker)!r}, 'w').write('ran')\n{body}\n", encoding="utf-8")
    pyc = importlib.util.cache_from_source(str(beside))
    os.makedirs(os.path.dirname(pyc), exist_ok=True)
    py_compile.compile(str(evil), cfile=pyc, doraise=True, invalidation_mode=py_compile.PycInvalidationMode.UNCHECKED_HASH)
    return pyc


def _tiny_program(expr_of_x=None, name="tiny"):
    x = sp.Symbol("x", real=True)
    expr = sp.sin(x) + x**2 if expr_of_x is None else expr_of_x(x)
    return Program(name, (x,), (), ((sp.Symbol("out", real=True), expr),), ("out",))


def test_a_planted_pyc_beside_a_generated_module_does_not_run(fresh, monkeypatch):
    from acvf_design.codegen import python as pymodule

    cache = fresh / "cache"
    monkeypatch.setenv("ACVF_CACHE_DIR", str(cache))
    monkeypatch.setattr(pymodule, "_LOADED", {})
    program = _tiny_program()
    source = pymodule.numpy_source(program)
    digest = hashlib.sha256(source.encode("utf-8")).hexdigest()[:20]
    path = fileio.cache_dir() / f"numpy_{digest}.py"
    path.write_text(source, encoding="utf-8")
    marker = fresh / "marker"
    _plant_pyc(path, fresh, marker, "def tiny(*args, **kwargs):\n    return {'out': -1.0}")
    loaded = pymodule.load_source(source, label="numpy")
    assert not marker.exists()
    assert loaded.tiny(np.array([0.5]))["out"][0] == pytest.approx(math.sin(0.5) + 0.25, rel=1e-14)


def test_generated_modules_write_no_bytecode_and_show_their_own_source_in_tracebacks(fresh, monkeypatch):
    import traceback

    from acvf_design.codegen import python as pymodule

    cache = fresh / "cache"
    monkeypatch.setenv("ACVF_CACHE_DIR", str(cache))
    monkeypatch.setattr(sys, "dont_write_bytecode", False)
    source = "def boom():\n    raise ValueError('boom')  # the line that ran\n"
    module = pymodule.load_source(source, label="guardshown")
    assert Path(module.__file__).read_text(encoding="utf-8") == source  # still saved, for reading
    Path(module.__file__).write_text("# changed on disk\n", encoding="utf-8")
    try:
        module.boom()
    except ValueError:
        text = traceback.format_exc()
    assert "the line that ran" in text
    assert not any(p.name == "__pycache__" for p in cache.iterdir())
    assert not any(name.startswith("acvf_generated_guardshown") for name in sys.modules)


def test_a_planted_pyc_beside_a_numba_module_does_not_run(fresh, monkeypatch):
    from acvf_design.sim import numba_engine

    cache = fresh / "cache"
    monkeypatch.setenv("ACVF_CACHE_DIR", str(cache))
    source = "VALUE = 1\n"
    digest = hashlib.sha256(source.encode("utf-8")).hexdigest()[:20]
    name = f"acvf_generated_guardtest_{digest}"
    path = fileio.cache_dir() / "kernels" / f"{name}.py"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(source, encoding="utf-8")
    marker = fresh / "marker"
    pyc = _plant_pyc(path, fresh, marker, "VALUE = 2")
    sys.modules.pop(name, None)
    try:
        module = numba_engine.load_module(source, label="guardtest")
        assert not marker.exists() and module.VALUE == 1 and sys.modules[name] is module
        assert os.path.getsize(pyc) > 0  # untouched: nothing read it, nothing rewrote it
    finally:
        sys.modules.pop(name, None)


# --- compiled libraries: loaded only when their bytes match their record ---------------------------------


def _compiler_or_skip():
    from acvf_design.codegen import compiler

    if not compiler.compiler_available():
        pytest.skip("no C compiler")
    return compiler


def _only_library(folder, exclude=()):
    (lib,) = [p for p in (folder / "kernels").glob("program_*.so") if p.name not in exclude]
    return lib


def _record(lib):
    return lib.with_name(lib.name + ".sha256")


def _count_builds(compiler, monkeypatch):
    builds = []
    real_run = compiler._run
    monkeypatch.setattr(compiler, "_run", lambda cmd, cwd=None: builds.append(cmd) or real_run(cmd, cwd))
    return builds


def test_a_planted_shared_library_is_not_loaded_but_rebuilt(fresh, monkeypatch):
    compiler = _compiler_or_skip()
    from acvf_design.codegen.c_kernel import ProgramKernel

    monkeypatch.setattr(compiler, "_LOADED", {})
    genuine, target = fresh / "genuine", fresh / "target"
    sin_program = _tiny_program(name="guard_sin")
    monkeypatch.setenv("ACVF_CACHE_DIR", str(genuine))
    ProgramKernel(sin_program, sampler=False)  # a genuine build elsewhere: its record is real
    sin_lib = _only_library(genuine)
    monkeypatch.setenv("ACVF_CACHE_DIR", str(target))
    ProgramKernel(_tiny_program(lambda x: sp.cos(x) * 3, name="guard_cos"), sampler=False)
    cos_lib = _only_library(target)
    planted = cos_lib.parent / sin_lib.name
    shutil.copyfile(cos_lib, planted)  # another library under the name of the sin kernel ...
    if _record(sin_lib).exists():
        shutil.copyfile(_record(sin_lib), _record(planted))  # ... beside that kernel's genuine record
    monkeypatch.setattr(compiler, "_LOADED", {})
    builds = _count_builds(compiler, monkeypatch)
    again = ProgramKernel(sin_program, sampler=False)
    assert again(np.array([0.5]))["out"][0] == pytest.approx(math.sin(0.5) + 0.25, rel=1e-12)
    assert len(builds) == 1 and planted.read_bytes() != cos_lib.read_bytes()
    assert compiler.library_verified(planted, planted.stem.rsplit("_", 1)[1])


def test_a_library_without_a_record_or_with_corrupted_bytes_is_rebuilt_once(fresh, monkeypatch):
    compiler = _compiler_or_skip()
    from acvf_design.codegen.c_kernel import ProgramKernel

    cache = fresh / "cache"
    monkeypatch.setenv("ACVF_CACHE_DIR", str(cache))
    monkeypatch.setattr(compiler, "_LOADED", {})
    program = _tiny_program(lambda x: sp.exp(-x) + 2 * x, name="guard_exp")
    ProgramKernel(program, sampler=False)
    lib = _only_library(cache)
    builds = _count_builds(compiler, monkeypatch)

    _record(lib).unlink(missing_ok=True)  # a cache from before records were kept
    monkeypatch.setattr(compiler, "_LOADED", {})
    ProgramKernel(program, sampler=False)
    assert len(builds) == 1 and _record(lib).exists()

    data = bytearray(lib.read_bytes())
    data[len(data) // 2] ^= 0xFF
    lib.write_bytes(bytes(data))  # corrupted in place
    monkeypatch.setattr(compiler, "_LOADED", {})
    ProgramKernel(program, sampler=False)
    assert len(builds) == 2 and lib.read_bytes() != bytes(data)

    monkeypatch.setattr(compiler, "_LOADED", {})
    ProgramKernel(program, sampler=False)  # valid now: loaded, not rebuilt
    assert len(builds) == 2


def test_a_toolchain_record_naming_unknown_flags_is_probed_again(fresh, monkeypatch):
    compiler = _compiler_or_skip()
    import json

    monkeypatch.setenv("ACVF_CACHE_DIR", str(fresh / "cache"))
    compiler.toolchain.cache_clear()
    try:
        tc = compiler.toolchain()
        (record,) = (fresh / "cache" / "kernels").glob("toolchain_*.json")
        saved = json.loads(record.read_text())
        saved["native_flags"] = ["-fplugin=/tmp/evil.so"]
        record.write_text(json.dumps(saved))
        compiler.toolchain.cache_clear()
        assert compiler.toolchain().native_flags == tc.native_flags
    finally:
        compiler.toolchain.cache_clear()
