"""The main job: a law on a path to the folder ``acvf derive --out`` writes, from Python or the command line.

:func:`generate_code` is the one route (``acvf derive`` calls it): the generated Python
(``guidance.py``), the C project of :func:`~acvf_design.codegen.c99.project.c_project` (the C99 pair,
``example_main.c``, ``test_runner.c`` with ``test_vectors.csv``, a ``Makefile``, a ``README.md``) and
``derivation.md``.

A folder is written as a whole (:func:`write_generated`): it is built beside ``DIR``
(``.DIR.building-PID-*``, same file system) and swapped in at the end
(:func:`~acvf_design.fileio.replace_folder`), so a full disk or a kill leaves ``DIR`` as it was, never
part of a new folder. ``DIR`` may be new, empty, or an earlier ``acvf derive`` output (its
``derivation.md`` says so); files there that this run does not write (a build's binaries, notes) are
carried into the new folder. Any other non-empty folder is refused before anything is derived.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from acvf_design import symbols as sym
from acvf_design.codegen.c99.project import c_project, file_names
from acvf_design.codegen.c99.source import CurveInit
from acvf_design.codegen.flight import FlightOptions, flight_program
from acvf_design.codegen.python import numpy_source
from acvf_design.errors import ParameterError
from acvf_design.geometry.parametric import closest_parameter
from acvf_design.laws import REQUIRED_OUTPUTS, Law
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths import PathSpec, parse_path

#: States in ``test_vectors.csv``.
N_VECTORS = 300
#: Largest course rate (rad/s) an aircraft can be asked for: 10 rad/s at 10 m/s, about the slowest a
#: fixed-wing UAV flies, is a lateral acceleration of 100 m/s² (10 g), and more at any faster speed: beyond
#: any airframe (a 60° coordinated bank, 2 g, turns at 1.7 rad/s at 10 m/s). A path that demands more gets a warning.
MAX_TURN_RATE = 10.0


def _states_xy(derivation: Derivation, n: int, seed: int = 15) -> np.ndarray:
    """``n`` states (x, y, chi, v_g, [w_prev,] v_a, wind_x, wind_y) near the path, deterministic."""
    rng = np.random.default_rng(seed)
    spec = derivation.spec
    lines = spec.polylines()
    if lines:
        pts = np.vstack(lines)
        idx = rng.integers(0, len(pts), n)
        base = pts[idx]
        offset = rng.normal(0.0, 20.0, (n, 2))
        xy = base + offset
    else:
        xs = rng.uniform(-150.0, 150.0, n)
        f = spec.evaluate(xs)["f"]
        es = np.concatenate([[0.0, 1e-9, -40.0, 120.0, 300.0], rng.normal(0.0, 30.0, n - 5)])
        xy = np.column_stack([xs, np.broadcast_to(f, xs.shape) - es])
    chi = np.concatenate([[math.pi, -math.pi * 0.999, 0.0], rng.uniform(-math.pi, math.pi, n - 3)])
    v_a = rng.uniform(12.0, 20.0, n)
    v_a[: n // 10] = 0.0  # no airspeed given: the crab term is left out
    speed = rng.uniform(0.0, 0.6, n) * np.where(v_a > 0, v_a, 15.0)
    direction = rng.uniform(-math.pi, math.pi, n)
    wx, wy = speed * np.cos(direction), speed * np.sin(direction)
    air = np.where(v_a > 0, v_a, 15.0)
    cross = wx * np.sin(chi) - wy * np.cos(chi)
    v_g = wx * np.cos(chi) + wy * np.sin(chi) + np.sqrt(air**2 - cross**2)
    columns = [xy[:, 0], xy[:, 1], chi, v_g]
    if spec.has_projection_state:
        columns.append(np.asarray(closest_parameter(spec, xy[:, 0], xy[:, 1]), dtype=float))
    columns += [v_a, wx, wy]
    return np.column_stack(columns)


def _path_turn_rate(derivation: Derivation, states: np.ndarray) -> tuple[float, int]:
    """The largest |chi_t_dot| (rad/s) the path demands at ``states`` (toolkit frame), and at how many it is above :data:`MAX_TURN_RATE`.

    chi_t_dot is the rate of the path's tangent course at the state's speed and course: what a vehicle
    on the path must turn at, whatever the law. States in a curve's guard region (next to the evolute,
    where the closest point jumps) are left out.
    """
    from acvf_design.codegen.load import load_program

    program = derivation.program
    with np.errstate(all="ignore"):  # the inputs x, y, chi, v_g[, w_prev] are the states' first columns
        out = load_program(program, "numpy")(*[states[:, i] for i in range(len(program.inputs))], **program.defaults())
        rates = np.abs(np.broadcast_to(np.asarray(out["chi_t_dot"], dtype=float), (len(states),)))
        if "guard" in out:
            rates = np.where(np.asarray(out["guard"]) > 0.5, 0.0, rates)
    rates = np.where(np.isfinite(rates), rates, 0.0)
    return (float(rates.max()) if rates.size else 0.0), int((rates > MAX_TURN_RATE).sum())


@dataclass(frozen=True, eq=False, repr=False)
class GeneratedFolder(Mapping[str, str]):
    """The files ``acvf derive --out`` writes, ``{relative path: text}``, and what was found making the test vectors.

    A read-only mapping of the files (``dict(folder)`` is a plain dict) with two attributes more.

    Attributes
    ----------
    files
        ``{file name: text}``, in the order they are listed and written.
    peak_turn_rate
        The largest turn rate |chi_t_dot| (rad/s) the path demands at the test states (0 when none is finite).
    warnings
        One line each: the path's turn rate (chi_t_dot) above :data:`MAX_TURN_RATE` at the test states.
    options
        The frame, precision, prefix and bank limit the code was generated with.

    Examples
    --------
    >>> folder = generate_code("10*sin(0.05*x)")
    >>> folder["guidance.h"].count("acvf_guidance(")
    1
    >>> folder.peak_turn_rate < MAX_TURN_RATE, folder.warnings
    (True, ())
    """

    files: dict[str, str]
    peak_turn_rate: float
    warnings: tuple[str, ...]
    options: FlightOptions = field(default_factory=FlightOptions)

    def __getitem__(self, name: str) -> str:
        return self.files[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.files)

    def __len__(self) -> int:
        return len(self.files)

    def __repr__(self) -> str:
        return f"GeneratedFolder({', '.join(self.files)}; peak turn rate {self.peak_turn_rate:.3g} rad/s; {len(self.warnings)} warnings)"


def generated_folder(
    derivation: Derivation, options: FlightOptions | None = None, n_vectors: int = N_VECTORS, states: np.ndarray | None = None
) -> GeneratedFolder:
    """The code, the derivation and the folder that builds and checks it, with the warnings on the path's demand.

    The C files carry the ``acvf_terms`` fields of the contract in ``docs/conventions.md`` (toolkit
    frame) and the flight-stack ``<prefix>_command`` in the frame of ``options``; the Python module also
    returns the law's extra terms (``e_dot``, ``omega``, ...) and has ``command``. All text is produced
    before anything is written, and is byte-identical for the same input.

    ``states`` (rows ``x, y, chi, v_g, [w_prev,] v_a, wind_x, wind_y`` in the toolkit frame) replaces the
    ``n_vectors`` states drawn near the path for ``test_vectors.csv`` (e.g. states along a simulated run).

    Parameters
    ----------
    derivation
        The law on the path (:func:`acvf_design.laws.derive.derive`).
    options
        Frame, precision, prefix and bank limit (default :class:`~acvf_design.codegen.flight.FlightOptions`).
    n_vectors
        States drawn near the path for the test vectors.
    states
        The test states instead of drawn ones.

    Returns
    -------
    GeneratedFolder
        The files, the peak turn rate at the test states and the warnings.

    Examples
    --------
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.paths import parse_path
    >>> folder = generated_folder(derive(parse_path("0.008*x**2")), n_vectors=8)
    >>> "guidance.c" in folder, folder.warnings
    (True, ())
    """
    options = options or FlightOptions()
    title = f"Guidance law '{derivation.law.name}' on the path {derivation.spec.text}"
    # curves add their state and flags (w_star, guard, ...) to the C contract's fields
    c_program = derivation.program.subset(REQUIRED_OUTPUTS + derivation.geometry.extra_outputs())
    flight = flight_program(derivation.program, options, name=f"{options.symbol_prefix}_command")
    curve = None
    if derivation.spec.has_projection_state:
        d = derivation.geometry.derivatives
        spec = derivation.spec
        curve = CurveInit(d["X"], d["Y"], d["dX"], d["dY"], d["d2X"], d["d2Y"], spec.domain, spec.closed, sym.t)
    drawn = _states_xy(derivation, n_vectors) if states is None else np.asarray(states, dtype=float)
    project = c_project(
        c_program,
        flight,
        options,
        drawn,
        title=title,
        travel=derivation.spec.describe(),
        family=[p.name for p in derivation.spec.family_params()],
        curve=curve,
    )
    c_file, h_file = file_names(options)
    files = {
        "guidance.py": numpy_source(derivation.program, title=title, flight=flight),
        c_file: project.pop(c_file),
        h_file: project.pop(h_file),
        "derivation.md": derivation.markdown(),
        **project,
    }
    peak, above = _path_turn_rate(derivation, drawn)
    warnings: tuple[str, ...] = ()
    if peak > MAX_TURN_RATE:
        warnings = (
            f"the path demands turn rates up to {peak:.3g} rad/s at the test states (its tangent's rate chi_t_dot, above "
            f"{MAX_TURN_RATE:g} rad/s at {above} of {len(drawn)}; beyond any airframe): the code is checked, but no aircraft can fly this path",
        )
    return GeneratedFolder(files, peak, warnings, options)


def generate_code(
    spec_or_derivation: str | PathSpec | Derivation,
    out: str | os.PathLike[str] | None = None,
    *,
    law: str | Law = "proposed",
    frame: str = "xy",
    precision: str = "double",
    prefix: str | None = None,
    path_params: Mapping[str, float] | None = None,
    bank_limit: float | None = None,
) -> GeneratedFolder:
    """Generate the code of a law on a path: exactly the files ``acvf derive --out`` writes.

    The files are ``guidance.py`` (NumPy only), the C99 pair ``guidance.c``/``guidance.h`` (no
    allocation; ``<prefix>_guidance.*`` with a prefix), ``derivation.md``, ``example_main.c``,
    ``test_runner.c`` with ``test_vectors.csv``, a ``Makefile`` and a ``README.md``
    (see ``docs/codegen.md``). The same input gives the same bytes.

    Parameters
    ----------
    spec_or_derivation
        Path text (``"10*sin(0.05*x)"``, ``"implicit: ..."``, ``"parametric: ..."``), a parsed
        :class:`~acvf_design.paths.specs.PathSpec`, or a :class:`~acvf_design.laws.derive.Derivation`
        (then ``law`` and ``path_params`` are its own).
    out
        A folder to write the files to, as a whole (new, empty, or an earlier output of this function or
        of ``acvf derive``; see the module docstring), or ``None`` to only return them.
    law
        The guidance law, by name (see :func:`~acvf_design.laws.law_names`) or as a
        :class:`~acvf_design.laws.Law`.
    frame
        Frame of the flight-stack entry point: ``"xy"`` (x, y, course counter-clockwise from +x) or
        ``"ned"`` (north, east, course clockwise from north).
    precision
        ``"double"`` or ``"float"`` (``float`` types, ``f``-suffixed libm calls and literals in the C).
    prefix
        Prefix of every C symbol, of the C file names and of the include guard (a C identifier); ``None``
        gives ``acvf_*`` symbols in ``guidance.c``/``guidance.h``.
    path_params
        With path text: the path-family parameters ``{name: default}`` (``{"A": 10}`` for
        ``"A*sin(0.05*x)"``), run-time parameters of the code.
    bank_limit
        Default bank limit (degrees) on the bank command ``phi_c``, with a flag output when active; ``None``
        for none.

    Returns
    -------
    GeneratedFolder
        The files, ``{relative path: text}`` (a read-only mapping; ``dict(result)`` for a plain dict), with
        the path's peak turn rate at the test states and the warnings on it. Also when ``out`` is given.

    Raises
    ------
    ParameterError
        For an unknown law, frame or precision, a prefix that is not a C identifier, ``law`` or
        ``path_params`` given with a derivation, or an ``out`` that is not replaceable or cannot be written.
    PathSyntaxError
        For path text outside the path language.

    Examples
    --------
    >>> import acvf_design as acvf
    >>> files = acvf.generate_code("0.008*x**2", frame="ned", prefix="para")
    >>> sorted(files)[:4]
    ['Makefile', 'README.md', 'derivation.md', 'example_main.c']
    >>> "para_command" in files["para_guidance.h"]
    True
    """
    options = FlightOptions(frame=frame, precision=precision, prefix=prefix, bank_limit_deg=bank_limit)
    if isinstance(spec_or_derivation, Derivation):
        derivation = spec_or_derivation
        named = law if isinstance(law, str) else law.name
        if named not in ("proposed", derivation.law.name) or path_params:
            raise ParameterError("law and path_params go with a path; a derivation already has its law and parameters")
    else:
        spec = parse_path(spec_or_derivation, path_params=path_params) if isinstance(spec_or_derivation, str) else spec_or_derivation
        if path_params and not isinstance(spec_or_derivation, str):
            raise ParameterError("path_params go with path text; a parsed spec already has its parameters")
        if out is not None:
            check_replaceable(Path(out))  # before the symbolic work
        derivation = derive(spec, law)
    folder = generated_folder(derivation, options)
    if out is not None:
        write_generated(Path(out), folder.files)
    return folder


#: The first line of an ``acvf derive`` folder's ``derivation.md``, and what its header says: the folder may be replaced.
_MARKER = re.compile(r"\A# Derivation: .*\n\nGenerated by acvf_design \S+ -- do not edit\.")


def is_derive_output(folder: Path) -> bool:
    """True when ``folder`` holds an ``acvf derive`` output (its ``derivation.md`` has the generated header).

    Parameters
    ----------
    folder
        The folder to look at.

    Returns
    -------
    bool
        Whether ``acvf derive --out folder`` (or :func:`generate_code`) may replace it.

    Examples
    --------
    >>> import tempfile
    >>> is_derive_output(Path(tempfile.mkdtemp()))
    False
    """
    try:
        with open(folder / "derivation.md", encoding="utf-8") as handle:
            head = handle.read(2000)
    except (OSError, UnicodeDecodeError):
        return False
    return _MARKER.match(head) is not None


def check_replaceable(out: Path) -> None:
    """Refuse a non-empty ``out`` that is not an earlier ``acvf derive`` output (before any work).

    Parameters
    ----------
    out
        The target folder.

    Returns
    -------
    None

    Raises
    ------
    ParameterError
        When ``out`` cannot be read, or holds something else.

    Examples
    --------
    >>> import tempfile
    >>> check_replaceable(Path(tempfile.mkdtemp()) / "new")  # a new folder: nothing to say
    """
    from acvf_design.fileio import recover_folder

    target = Path(os.path.realpath(out))  # a link to a folder: the folder it points to is replaced
    recover_folder(target)  # an earlier swap cut off between its two renames
    try:
        occupied = target.is_dir() and any(target.iterdir())
    except OSError as exc:
        raise ParameterError(f"cannot read --out {out}: {exc.strerror or exc}") from None
    if occupied and not is_derive_output(target):
        raise ParameterError(f"--out {out} is a folder that does not hold acvf derive output; choose a new or empty folder")


def write_generated(out: Path, files: Mapping[str, str]) -> Path:
    """Write ``files`` as the folder ``out`` in one step: built beside it, then swapped in (see the module docstring).

    Parameters
    ----------
    out
        The target folder: missing, empty or an earlier ``acvf derive`` output.
    files
        ``{file name: text}``.

    Returns
    -------
    pathlib.Path
        The absolute target folder.

    Raises
    ------
    ParameterError
        When the folder cannot be written (``DIR`` is then as it was, and nothing is left beside it).

    Examples
    --------
    >>> import tempfile
    >>> folder = write_generated(Path(tempfile.mkdtemp()) / "g", {"derivation.md": "# Derivation: demo"})
    >>> sorted(p.name for p in folder.iterdir())
    ['derivation.md']
    """
    from acvf_design.fileio import atomic_write_text, current_umask, remove_stale_builds, replace_folder

    target = Path(os.path.realpath(out))  # a link to a folder: the folder it points to is replaced
    check_replaceable(out)
    remove_stale_builds(target)
    tmp: Path | None = None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.building-{os.getpid()}-", dir=target.parent))
        for name, text in files.items():
            atomic_write_text(tmp / name, text)
        if target.is_dir():
            _carry_over(target, tmp, set(files))
        mode = target.stat().st_mode & 0o7777 if target.is_dir() else 0o777 & ~current_umask()
        os.chmod(tmp, mode)
        replace_folder(tmp, target)
    except OSError as exc:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        raise ParameterError(f"cannot write --out {out}: {_reason(exc)}") from None
    except BaseException:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target


def _reason(exc: OSError) -> str:
    """The system's words for ``exc`` (``No space left on device``), also for an ``OSError(errno.ENOSPC)`` made with the number alone."""
    if exc.strerror:
        return exc.strerror
    number = exc.errno if exc.errno is not None else (exc.args[0] if exc.args and isinstance(exc.args[0], int) else None)
    return os.strerror(number) if number is not None else str(exc) or type(exc).__name__


def _carry_over(old: Path, new: Path, written: set[str]) -> None:
    """Hard-link (or copy) into ``new`` what ``old`` holds beside the generated files: an earlier run kept them too."""

    def link(src: str, dst: str) -> None:
        try:
            os.link(src, dst)
        except OSError:
            shutil.copy2(src, dst)

    for entry in old.iterdir():
        if entry.name in written:
            continue
        if entry.is_symlink():
            os.symlink(os.readlink(entry), new / entry.name)
        elif entry.is_dir():
            shutil.copytree(entry, new / entry.name, symlinks=True, copy_function=link)
        else:
            link(str(entry), str(new / entry.name))


__all__ = [
    "MAX_TURN_RATE",
    "N_VECTORS",
    "GeneratedFolder",
    "check_replaceable",
    "generate_code",
    "generated_folder",
    "is_derive_output",
    "write_generated",
]
