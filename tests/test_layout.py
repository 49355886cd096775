"""The package's shape: folders import only folders below them, no import cycles (function-level imports
included), consumers ask the path spec instead of comparing kind strings, modules stay short, library code
leaves the matplotlib backend alone, and nothing points at files a user who clones the repo does not have."""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "acvf_design"
ROOT = PACKAGE.parent

#: The flow, lowest first: a module imports only its own folder or folders before it in this list.
LAYERS = [
    ("errors", "version", "fileio", "workload", "symbols", "program", "frames"),
    ("codegen",),
    ("paths",),
    ("geometry",),
    ("laws",),
    ("sim",),
    ("sixdof",),
    ("analysis",),
    ("studies",),
    ("sweep",),
    ("report",),
    ("commands",),
]
MAX_LINES = 1500
KINDS = {"explicit", "implicit", "parametric"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _targets(module: str, node: ast.AST) -> list[str]:
    """Package modules an import statement (anywhere in the file) loads."""
    is_package = MODULES[module].name == "__init__.py"
    base = module.split(".") if is_package else module.split(".")[:-1]
    names: list[str] = []
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    elif isinstance(node, ast.ImportFrom):
        if node.level:
            target = ".".join(base[: len(base) - node.level + 1] + ([node.module] if node.module else []))
        else:
            target = node.module or ""
        names = [f"{target}.{alias.name}" if f"{target}.{alias.name}" in MODULES else target for alias in node.names]
    out = []
    for name in names:
        while name not in MODULES and "." in name:
            name = name.rsplit(".", 1)[0]
        if name in MODULES and name != module and name.startswith("acvf_design"):
            out.append(name)
    return out


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = defaultdict(set)
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[module].update(_targets(module, node))
    return graph


def _layer(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:
        return len(LAYERS)  # the package root: the public API, above everything
    for index, folders in enumerate(LAYERS):
        if parts[1] in folders:
            return index
    raise AssertionError(f"{module} is in no layer: add its folder to LAYERS (and to docs/layout.md)")


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(MODULES):
        if v not in index:
            visit(v)
    return found


def test_the_import_walk_sees_function_level_imports():
    graph = _graph()
    # commands import the package inside their functions (to keep --help fast): the walk must see those
    assert any(t.startswith("acvf_design.laws") for t in graph["acvf_design.commands.derive"])


def test_no_import_cycles():
    assert _cycles(_graph()) == []


def test_cycle_finder_finds_a_cycle():
    fake = {"acvf_design.paths.language": {"acvf_design.paths.specs"}, "acvf_design.paths.specs": {"acvf_design.paths.language"}}
    assert _cycles(fake) == [["acvf_design.paths.language", "acvf_design.paths.specs"]]


def test_no_module_imports_a_folder_above_it():
    upward = [f"{m} -> {t}" for m, targets in _graph().items() for t in sorted(targets) if _layer(t) > _layer(m)]
    assert upward == []


def _kind_comparisons(tree: ast.AST) -> list[int]:
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            names_kind = any(isinstance(o, ast.Attribute) and o.attr == "kind" for o in operands)
            constants = set()
            for o in operands:
                if isinstance(o, ast.Constant) and isinstance(o.value, str):
                    constants.add(o.value)
                if isinstance(o, (ast.Tuple, ast.List, ast.Set)):
                    constants |= {e.value for e in o.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)}
            if names_kind and constants & KINDS:
                lines.append(node.lineno)
    return lines


def test_consumers_ask_the_spec_instead_of_comparing_kind_strings():
    found = {
        str(path.relative_to(ROOT)): lines
        for module, path in MODULES.items()
        if not module.startswith("acvf_design.paths")
        for lines in [_kind_comparisons(ast.parse(path.read_text(encoding="utf-8")))]
        if lines
    }
    assert found == {}


def test_kind_comparison_finder_finds_one():
    assert _kind_comparisons(ast.parse('if spec.kind == "explicit": pass')) == [1]


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_is_short(module: str):
    lines = MODULES[module].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{module} has {lines} lines (split it along its seams)"


def _backend_switches(tree: ast.AST) -> list[tuple[str, int]]:
    """(enclosing function, line) of every ``matplotlib.use(...)`` / ``switch_backend(...)`` call."""
    found = []

    def visit(node: ast.AST, function: str) -> None:
        for child in ast.iter_child_nodes(node):
            name = child.name if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) else function
            if isinstance(child, ast.Call) and isinstance(child.func, ast.Attribute) and child.func.attr in ("use", "switch_backend"):
                owner = child.func.value
                if isinstance(owner, ast.Name) and owner.id in ("matplotlib", "plt", "pyplot"):
                    found.append((function, child.lineno))
            visit(child, name)

    visit(tree, "<module>")
    return found


def test_library_code_leaves_the_matplotlib_backend_alone():
    """Only the CLI, the report and command-line entry points (``*main``) choose a backend."""
    offenders = []
    for module, path in MODULES.items():
        if module.startswith(("acvf_design.commands", "acvf_design.report")):
            continue
        offenders += [f"{module}:{line} in {fn}" for fn, line in _backend_switches(ast.parse(path.read_text(encoding="utf-8"))) if not fn.endswith("main")]
    assert offenders == []


def test_backend_switch_finder_finds_one():
    assert _backend_switches(ast.parse("import matplotlib\ndef f():\n    matplotlib.use('Agg')\n")) == [("f", 3)]


#: Markdown files the toolkit writes (``acvf derive`` and ``acvf report``), not pages of the repository.
WRITTEN_FILES = {"derivation.md", "summary.md"}
MARKDOWN_NAME = re.compile(r"[\w./-]*\b[\w-]+\.md\b")


def _missing_pages(path: Path, text: str) -> list[str]:
    """Markdown files ``text`` names that are neither in the repository nor written by the toolkit."""
    missing = []
    for name in MARKDOWN_NAME.findall(text):
        if Path(name).name in WRITTEN_FILES:
            continue
        if not any((base / name).exists() for base in (path.parent, ROOT, ROOT / "docs")):
            missing.append(name)
    return missing


def test_every_page_the_code_and_docs_name_is_in_the_repo():
    """A user who clones the repository has every page it points to (notes kept elsewhere are not there)."""
    texts = [*PACKAGE.rglob("*.py"), *PACKAGE.rglob("*.md"), *PACKAGE.rglob("*.j2"), ROOT / "README.md", *(ROOT / "docs").rglob("*.md")]
    texts += [*(ROOT / "derivations").glob("*"), *(ROOT / "studies").glob("*.py")]
    offenders = {str(p.relative_to(ROOT)): m for p in texts if p.is_file() for m in [_missing_pages(p, p.read_text(encoding="utf-8"))] if m}
    assert offenders == {}


def test_missing_page_finder_finds_one(tmp_path: Path):
    page = tmp_path / "a.py"
    assert _missing_pages(page, "see NOTES_ELSEWHERE.md and docs/curves.md; writes summary.md") == ["NOTES_ELSEWHERE.md"]


#: A test named in docs/hostile_inputs.md: ``FILE.py::TEST``.
NAMED_TEST = re.compile(r"`(test_\w+\.py)::(test_\w+)`")


def _missing_tests(text: str) -> list[str]:
    """``FILE::TEST`` names in ``text`` whose test function is not defined in ``tests/FILE``."""
    missing = []
    for file, test in NAMED_TEST.findall(text):
        path = ROOT / "tests" / file
        source = path.read_text(encoding="utf-8") if path.is_file() else ""
        if not re.search(rf"^def {test}\(", source, flags=re.MULTILINE):
            missing.append(f"{file}::{test}")
    return missing


def test_every_test_the_hostile_input_table_names_exists():
    """The table of hostile inputs is checked by the tests it names; a renamed or deleted test fails here."""
    text = (ROOT / "docs" / "hostile_inputs.md").read_text(encoding="utf-8")
    assert len(NAMED_TEST.findall(text)) >= 40
    assert _missing_tests(text) == []


def test_missing_test_finder_finds_one():
    assert _missing_tests("`test_layout.py::test_no_such_thing` and `test_layout.py::test_missing_test_finder_finds_one`") == [
        "test_layout.py::test_no_such_thing"
    ]


def _unlisted_modules(page: str, package: Path) -> list[str]:
    """Modules of ``package`` whose file name is missing from the section of ``page`` for their top folder."""
    sections: dict[str, str] = {}
    current = None
    for line in page.splitlines():
        heading = re.match(r"\*\*(\w+)/?\*\*", line)
        if heading:
            current = heading.group(1)
            sections[current] = ""
        if current is not None:
            sections[current] += line + "\n"
    missing = []
    for path in sorted(package.rglob("*.py")):
        if path.name == "__init__.py":
            continue
        parts = path.relative_to(package).parts
        folder = parts[0] if len(parts) > 1 else "foundation"
        if path.name not in sections.get(folder, ""):
            missing.append("/".join(parts))
    return missing


def test_docs_layout_lists_every_module_in_its_folder():
    """docs/layout.md's module list is the tree: a module added, moved or merged without updating it fails here."""
    missing = _unlisted_modules((ROOT / "docs" / "layout.md").read_text(encoding="utf-8"), PACKAGE)
    assert not missing, f"docs/layout.md does not list {missing} under their folder"


def test_unlisted_module_finder_finds_one(tmp_path: Path):
    (tmp_path / "sim").mkdir()
    (tmp_path / "sim" / "loop.py").write_text("")
    (tmp_path / "sim" / "new_engine.py").write_text("")
    assert _unlisted_modules("**sim/**\n- `loop.py` — the loop\n", tmp_path) == ["sim/new_engine.py"]
