"""The study registry: what a study returns (:class:`StudyResult`) and the table of the studies imported so far.

A study is a function returning a :class:`StudyResult`; its module records it here with
``@register("name")`` when it is imported. The registry imports no study module itself (the study modules
import it); :mod:`acvf_design.studies.catalog` names every study and its module, and imports a module when
one of its studies is asked for.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from acvf_design.fileio import atomic_write_bytes, atomic_write_text, jsonable


@dataclass
class StudyResult:
    """What one study produced.

    Attributes
    ----------
    name
        File stem of the data files (``NAME.json``, ``NAME.csv``).
    data
        JSON-ready results (no NaN: ``None`` where a value does not exist).
    rows
        Flat rows for the CSV table (may be empty).
    figures
        ``{file stem: matplotlib Figure}``, written as PNG.

    Examples
    --------
    >>> StudyResult("x", {"study": "x"}, [{"a": 1.0}])
    StudyResult('x': 1 data keys, 1 rows, figures: none)
    """

    name: str
    data: dict[str, Any]
    rows: list[dict[str, Any]] = field(default_factory=list)
    figures: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        figures = ", ".join(self.figures) or "none"
        return f"StudyResult({self.name!r}: {len(self.data)} data keys, {len(self.rows)} rows, figures: {figures})"

    def to_dict(self) -> dict[str, Any]:
        """The data as strict JSON (what ``NAME.json`` holds).

        Returns
        -------
        dict
            The data, NaN and infinities as None.

        Examples
        --------
        >>> StudyResult("x", {"v": float("nan")}).to_dict()
        {'v': None}
        """
        return jsonable(self.data)

    def write(self, out: str | Path, dpi: int = 120) -> list[Path]:
        """Write ``NAME.json``, ``NAME.csv`` (when there are rows) and one PNG per figure into ``out``, atomically.

        Parameters
        ----------
        out
            The folder (created if missing).
        dpi
            Resolution of the PNG files.

        Returns
        -------
        list of Path
            The files written.

        Examples
        --------
        >>> import tempfile
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     [p.name for p in StudyResult("x", {"v": 1}, [{"a": 1.0}]).write(folder)]
        ['x.json', 'x.csv']
        """
        folder = Path(out)
        written = [atomic_write_text(folder / f"{self.name}.json", json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n")]
        if self.rows:
            buffer = io.StringIO()
            keys = list(dict.fromkeys(key for row in self.rows for key in row))
            writer = csv.DictWriter(buffer, fieldnames=keys, lineterminator="\n")
            writer.writeheader()
            for row in self.rows:
                writer.writerow({key: _csv_value(row.get(key)) for key in keys})
            written.append(atomic_write_text(folder / f"{self.name}.csv", buffer.getvalue()))
        for stem, fig in self.figures.items():
            png = io.BytesIO()
            fig.savefig(png, format="png", dpi=dpi)
            written.append(atomic_write_bytes(folder / f"{stem}.png", png.getvalue()))
        return written

    def close(self) -> None:
        """Release the figures' memory.

        Examples
        --------
        >>> StudyResult("x", {}).close()
        """
        import matplotlib.pyplot as plt

        for fig in self.figures.values():
            plt.close(fig)


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return value


#: Every registered study: ``{name: function returning a StudyResult}``, in registration order.
STUDIES: dict[str, Callable[..., StudyResult]] = {}

_Study = TypeVar("_Study", bound=Callable[..., StudyResult])


def register(name: str) -> Callable[[_Study], _Study]:
    """Decorator: record the decorated function as study ``name`` (a second study of that name is an error).

    Parameters
    ----------
    name
        The study's name (its ``acvf study`` NAME and its files' stem).

    Returns
    -------
    callable
        The decorator, which returns the function unchanged.

    Examples
    --------
    >>> @register("example_study")
    ... def example_study() -> StudyResult:
    ...     return StudyResult("example_study", {})
    >>> STUDIES["example_study"] is example_study
    True
    >>> del STUDIES["example_study"]
    """

    def record(function: _Study) -> _Study:
        if name in STUDIES and STUDIES[name] is not function:
            raise ValueError(f"study {name!r} is registered twice ({STUDIES[name].__module__} and {function.__module__})")
        STUDIES[name] = function
        return function

    return record


__all__ = ["STUDIES", "StudyResult", "register"]
