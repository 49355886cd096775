"""Numbers on the page: one formatting function, and cells that point at their value in ``results.json``.

Every number the report shows is rendered by :func:`fmt` from a value stored in the results, and the
HTML element that shows it carries ``data-key`` (a JSON pointer into ``results.json``) and ``data-fmt``
(the format spec), so a reader -- or a test -- can check that the page and the data agree:
``fmt(resolve(results, key), spec) == element text``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

#: Shown where a value does not exist (``None`` in the results: never a NaN).
MISSING = "—"

#: Format specs understood by :func:`fmt`.
FORMATS = (
    "f0",
    "f1",
    "f2",
    "f3",
    "f4",
    "g3",
    "g4",
    "g6",
    "e3",
    "pct0",
    "pct1",
    "dpct1",
    "dpct2",
    "x2",
    "x3",
    "int",
    "yesno",
    "text",
    "deg2",
)


def fmt(value: Any, spec: str = "g4") -> str:
    """``value`` as shown on the page under ``spec``.

    Specs: ``fN`` fixed with N decimals; ``gN`` N significant digits; ``e3`` scientific; ``pctN`` a
    fraction as a percentage with N decimals, ``dpctN`` the same with a sign (a relative difference); ``xN`` a ratio with N
    decimals and "×"; ``int`` a whole number; ``yesno`` a boolean; ``text`` the value as text; ``deg2`` radians shown
    in degrees with 2 decimals. ``None`` (and a non-finite float) is :data:`MISSING`.

    Parameters
    ----------
    value
        The value (a number, a boolean, text or None).
    spec
        One of :data:`FORMATS`.

    Returns
    -------
    str
        The text shown.

    Raises
    ------
    ValueError
        For an unknown spec.
    TypeError
        For a boolean under a numeric spec.

    Examples
    --------
    >>> fmt(342.7488, "f1"), fmt(0.0007, "dpct2"), fmt(None, "f2"), fmt(True, "yesno")
    ('342.7', '+0.07 %', '—', 'yes')
    """
    if spec not in FORMATS:
        raise ValueError(f"unknown format spec {spec!r}")
    if value is None:
        return MISSING
    if spec == "text":
        return str(value)
    if spec == "yesno":
        return "yes" if bool(value) else "no"
    if isinstance(value, bool):
        raise TypeError(f"a boolean shown with numeric spec {spec!r}")
    number = float(value)
    if not math.isfinite(number):
        return MISSING
    if spec == "int":
        return f"{int(round(number)):d}"
    if spec.startswith("pct"):
        return f"{100.0 * number:.{int(spec[3:])}f} %"
    if spec.startswith("dpct"):
        return f"{100.0 * number:+.{int(spec[4:])}f} %"
    if spec.startswith("x"):
        return f"{number:.{int(spec[1:])}f}×"
    if spec == "deg2":
        return f"{math.degrees(number):.2f}"
    if spec[0] == "f":
        text = f"{number:.{int(spec[1:])}f}"
        return "0" + text[2:] if text.startswith("-0") and float(text) == 0 else text
    if spec[0] == "g":
        return f"{number:.{int(spec[1:])}g}"
    return f"{number:.3e}"


def pointer(parts: Sequence[str | int]) -> str:
    """The JSON pointer (RFC 6901) of ``parts``.

    Parameters
    ----------
    parts
        Keys and list indices from the document's root.

    Returns
    -------
    str
        The pointer.

    Examples
    --------
    >>> pointer(["reproduction", "table1", "laws", "a/b", 0])
    '/reproduction/table1/laws/a~1b/0'
    """
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in parts)


def resolve(document: Any, key: str) -> Any:
    """The value at JSON pointer ``key`` in ``document``.

    Parameters
    ----------
    document
        A JSON document (dicts and lists).
    key
        A JSON pointer (``""``: the document itself).

    Returns
    -------
    object
        The value.

    Raises
    ------
    KeyError, IndexError
        When the pointer does not lead to a value.

    Examples
    --------
    >>> resolve({"a": [{"b/c": 1.5}]}, "/a/0/b~1c")
    1.5
    """
    if key == "":
        return document
    if not key.startswith("/"):
        raise KeyError(f"not a JSON pointer: {key!r}")
    value = document
    for raw in key[1:].split("/"):
        part = raw.replace("~1", "/").replace("~0", "~")
        if isinstance(value, Mapping):
            value = value[part]
        elif isinstance(value, list):
            value = value[int(part)]
        else:
            raise KeyError(f"{key!r}: cannot index {type(value).__name__} with {part!r}")
    return value


@dataclass(frozen=True)
class Cell:
    """One shown value: its text, and (for numbers) where it lives in ``results.json`` and how it was formatted.

    Attributes
    ----------
    text
        What the page shows.
    key
        JSON pointer of the value in ``results.json`` (None: plain text).
    spec
        The format spec the text was made with.
    css
        CSS class of the cell.

    Examples
    --------
    >>> Cell("4.25", "/reproduction/t", "f2")
    Cell(text='4.25', key='/reproduction/t', spec='f2', css='')
    """

    text: str
    key: str | None = None
    spec: str | None = None
    css: str = ""


@dataclass
class Table:
    """A table of cells.

    Attributes
    ----------
    columns
        The column names.
    rows
        The rows of cells.
    caption
        The caption under the table.
    column_css
        CSS class per column (``"num"`` right-aligns).
    groups
        Optional header row above the column names: ``(label, number of columns spanned)``.

    Examples
    --------
    >>> table = Table(["law", "effort"], column_css=["", "num"])
    >>> table.add(["proposed", Cell("342.7", "/t/effort", "f1")])
    >>> len(table.rows)
    1
    """

    columns: list[str]
    rows: list[list[Cell]] = field(default_factory=list)
    caption: str = ""
    column_css: list[str] = field(default_factory=list)
    #: Optional header row above the column names: ``(label, number of columns spanned)``.
    groups: list[tuple[str, int]] = field(default_factory=list)

    def add(self, cells: Sequence[Cell | str]) -> None:
        """Append a row (plain strings become text cells).

        Parameters
        ----------
        cells
            One cell or string per column.

        Raises
        ------
        ValueError
            When the row has another number of cells than the table has columns.

        Examples
        --------
        >>> Table(["law"]).add(["proposed", "extra"])
        Traceback (most recent call last):
            ...
        ValueError: row of 2 cells in a table of 1 columns
        """
        row = [c if isinstance(c, Cell) else Cell(str(c)) for c in cells]
        if len(row) != len(self.columns):
            raise ValueError(f"row of {len(row)} cells in a table of {len(self.columns)} columns")
        self.rows.append(row)


__all__ = ["FORMATS", "MISSING", "Cell", "Table", "fmt", "pointer", "resolve"]
