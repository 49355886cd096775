"""A report section: its data (what goes into ``results.json``) and its blocks (what the page shows).

Section builders fill :attr:`Section.data` with JSON-ready values and add blocks that *refer* to those
values: :meth:`Section.cell` looks a value up by its path in the data and formats it with
:func:`~acvf_design.report.tables.fmt`, so a number is never typed twice. A part of a section that
fails is caught by :meth:`Section.part` and shown as "X failed: <one-line reason>" (or "X: not
available: <reason>" for a user error such as a path kind a check does not support), while the rest
of the section still renders.
"""

from __future__ import annotations

import io
import re
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acvf_design.errors import AcvfError
from acvf_design.fileio import atomic_write_bytes, jsonable
from acvf_design.report.tables import Cell, Table, fmt, pointer

#: Section statuses.
OK, PARTIAL, FAILED = "ok", "partial", "failed"
#: Keys of a section's entry in ``results.json`` that its data may not use.
RESERVED = ("title", "status", "failures", "elapsed_s")


def _one_line(exc: BaseException) -> str:
    """``exc`` as one line: its message (and its type, for an error that is not the user's)."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if isinstance(exc, AcvfError) else f"{type(exc).__name__}: {text}"


@dataclass
class Block:
    """One thing on the page.

    Attributes
    ----------
    kind
        h3, p, note, finding, warning, table, figure, code, failure, unavailable, links, details or end.
    content
        What it shows (text, fragments, a table, a figure's file name).
    extra
        Further fields of the kind (a caption, a code block's title).

    Examples
    --------
    >>> Block("h3", "Table I")
    Block(kind='h3', content='Table I', extra={})
    """

    kind: str
    content: Any = None
    extra: dict[str, Any] = field(default_factory=dict)


class Section:
    """Builder of one section (see the module docstring).

    Parameters
    ----------
    key
        The section's key in ``results.json`` and its HTML id.
    title
        Its heading.
    figures_dir
        Where :meth:`figure` writes PNG files (``<report>/figures``).

    Examples
    --------
    >>> sec = Section("demo", "Demo", Path("figures"))
    >>> sec.put(["effort"], 342.75)
    342.75
    >>> sec.cell(["effort"], "f1").text, sec.cell(["effort"], "f1").key
    ('342.8', '/demo/effort')
    """

    def __init__(self, key: str, title: str, figures_dir: Path) -> None:
        self.key = key
        self.title = title
        self.figures_dir = figures_dir
        self.data: dict[str, Any] = {}
        self.blocks: list[Block] = []
        self.files: list[str] = []
        self.failures: list[dict[str, str]] = []
        self.status = OK
        self.elapsed_s = 0.0
        self._started = time.perf_counter()

    # ---- values -------------------------------------------------------------------------------------
    def put(self, path: Sequence[str | int], value: Any) -> Any:
        """Store ``value`` (made JSON-ready) at ``path`` in the data, creating dicts on the way.

        Parameters
        ----------
        path
            Keys (and list indices) from the section's data down to the value.
        value
            The value.

        Returns
        -------
        object
            The value as stored (JSON-ready: NaN as None, tuples as lists).

        Examples
        --------
        >>> Section("demo", "Demo", Path("figures")).put(["a", "b"], (1.0, float("nan")))
        [1.0, None]
        """
        node: Any = self.data
        for part in path[:-1]:
            if isinstance(node, list):
                node = node[int(part)]
            else:
                node = node.setdefault(str(part), {})
        value = jsonable(value)
        if isinstance(node, list):
            node[int(path[-1])] = value
        else:
            node[str(path[-1])] = value
        return value

    def value(self, path: Sequence[str | int]) -> Any:
        """The stored value at ``path``.

        Parameters
        ----------
        path
            Keys (and list indices) from the section's data down to the value.

        Returns
        -------
        object
            The value.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> _ = sec.put(["rows"], [{"law": "proposed"}])
        >>> sec.value(["rows", 0, "law"])
        'proposed'
        """
        node: Any = self.data
        for part in path:
            node = node[int(part)] if isinstance(node, list) else node[str(part)]
        return node

    def has(self, path: Sequence[str | int]) -> bool:
        """True when a value (possibly None) is stored at ``path``.

        Parameters
        ----------
        path
            Keys (and list indices) from the section's data down to the value.

        Returns
        -------
        bool
            Whether the path exists.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> _ = sec.put(["bound"], None)
        >>> sec.has(["bound"]), sec.has(["front", 0])
        (True, False)
        """
        try:
            self.value(path)
        except (KeyError, IndexError, TypeError, ValueError):
            return False
        return True

    def cell_if(self, path: Sequence[str | int], spec: str = "g4", css: str = "", default: str = "—") -> Cell:
        """:meth:`cell` where ``path`` holds a value, else a plain ``default`` cell (for a check that does not report it).

        Parameters
        ----------
        path
            Where the value lives in the section's data.
        spec
            Format spec of :func:`~acvf_design.report.tables.fmt`.
        css
            CSS class of the cell.
        default
            Text of the cell where there is no value.

        Returns
        -------
        Cell
            The cell.

        Examples
        --------
        >>> Section("demo", "Demo", Path("figures")).cell_if(["missing"], "f2").text
        '—'
        """
        return self.cell(path, spec, css) if self.has(path) else Cell(default)

    def cell(self, path: Sequence[str | int], spec: str = "g4", css: str = "") -> Cell:
        """A cell showing the stored value at ``path`` formatted by ``spec``, pointing at it in ``results.json``.

        Parameters
        ----------
        path
            Where the value lives in the section's data.
        spec
            Format spec of :func:`~acvf_design.report.tables.fmt`.
        css
            CSS class of the cell (e.g. ``"good"``, ``"bad"``).

        Returns
        -------
        Cell
            Its text, its JSON pointer and its spec.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> _ = sec.put(["ratio"], 1.1372)
        >>> sec.cell(["ratio"], "x2").text
        '1.14×'
        """
        return Cell(fmt(self.value(path), spec), pointer([self.key, *path]), spec, css)

    # ---- blocks -------------------------------------------------------------------------------------
    def h3(self, text: str) -> None:
        """A sub-heading.

        Parameters
        ----------
        text
            The heading.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> sec.h3("Table I")
        >>> sec.blocks[-1].kind
        'h3'
        """
        self.blocks.append(Block("h3", text))

    def p(self, template: str = "", *cells: Cell, kind: str = "p") -> None:
        """A paragraph: ``template`` with ``{}`` placeholders filled by ``cells`` (values shown with their keys).

        Parameters
        ----------
        template
            The text, one ``{}`` per cell.
        *cells
            The cells, in order.
        kind
            ``"p"``, ``"note"`` (a reader's aside) or ``"finding"`` / ``"warning"`` (a result in a box).

        Raises
        ------
        ValueError
            When the placeholders and the cells do not match.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> _ = sec.put(["t"], 4.2479)
        >>> sec.p("settles in {} s", sec.cell(["t"], "f2"), kind="finding")
        >>> [getattr(f, "text", f) for f in sec.blocks[-1].content]
        ['settles in ', '4.25', ' s']
        """
        parts = re.split(r"\{\}", template)
        if len(parts) != len(cells) + 1:
            raise ValueError(f"{len(parts) - 1} placeholders for {len(cells)} cells in {template!r}")
        fragments: list[str | Cell] = []
        for i, text in enumerate(parts):
            if text:
                fragments.append(text)
            if i < len(cells):
                fragments.append(cells[i])
        self.blocks.append(Block(kind, fragments))

    def links(self, items: Sequence[tuple[str, str]]) -> None:
        """A list of links to files of the report folder.

        Parameters
        ----------
        items
            ``(relative file, label)`` pairs.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> sec.links([("code/proposed.c", "proposed.c")])
        >>> sec.blocks[-1].kind
        'links'
        """
        self.blocks.append(Block("links", list(items)))

    def table(self, table: Table) -> None:
        """A table.

        Parameters
        ----------
        table
            The table (its cells point into the data).

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> sec.table(Table(["law"]))
        >>> sec.blocks[-1].kind
        'table'
        """
        self.blocks.append(Block("table", table))

    def code(self, text: str, title: str = "", language: str = "") -> None:
        """A preformatted block.

        Parameters
        ----------
        text
            The code.
        title
            Its title.
        language
            Its language (for highlighting).

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> sec.code("double f(double x);", "proposed.h", "c")
        >>> sec.blocks[-1].extra
        {'title': 'proposed.h', 'language': 'c'}
        """
        self.blocks.append(Block("code", text, {"title": title, "language": language}))

    def details(self, summary: str) -> None:
        """Open a collapsed block (closed by :meth:`end`).

        Parameters
        ----------
        summary
            The line shown while it is collapsed.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> sec.details("Front points (table)")
        >>> sec.end()
        >>> [b.kind for b in sec.blocks]
        ['details', 'end']
        """
        self.blocks.append(Block("details", summary))

    def end(self) -> None:
        """Close the block opened by :meth:`details`.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> sec.end()
        >>> sec.blocks[-1].kind
        'end'
        """
        self.blocks.append(Block("end"))

    def figure(self, fig: Any, stem: str, caption: str, dpi: int = 100, close: bool = True) -> str:
        """Write ``fig`` as ``figures/<section>_<stem>.png`` and show it.

        Parameters
        ----------
        fig
            A matplotlib figure.
        stem
            The file's stem after the section's key.
        caption
            The caption shown under it.
        dpi
            Resolution of the PNG.
        close
            Close the figure once written.

        Returns
        -------
        str
            The file's name relative to the report folder.

        Examples
        --------
        >>> import tempfile
        >>> import matplotlib.pyplot as plt
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     Section("demo", "Demo", Path(folder)).figure(plt.figure(), "empty", "An empty figure.", dpi=10)
        'figures/demo_empty.png'
        """
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=dpi)
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)
        name = f"{self.key}_{stem}.png"
        atomic_write_bytes(self.figures_dir / name, buffer.getvalue())
        relative = f"figures/{name}"
        self.files.append(relative)
        self.blocks.append(Block("figure", relative, {"caption": caption}))
        return relative

    def image(self, data: bytes, stem: str, suffix: str, alt: str) -> str:
        """Write an image file (e.g. an SVG of an equation); it is not shown by itself.

        Parameters
        ----------
        data
            The file's bytes.
        stem
            The file's stem after the section's key.
        suffix
            The file's suffix (``"svg"``, ``"png"``).
        alt
            Its text alternative.

        Returns
        -------
        str
            The file's name relative to the report folder.

        Examples
        --------
        >>> import tempfile
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     Section("demo", "Demo", Path(folder)).image(b"<svg/>", "eq", "svg", "an equation")
        'figures/demo_eq.svg'
        """
        name = f"{self.key}_{stem}.{suffix}"
        atomic_write_bytes(self.figures_dir / name, data)
        relative = f"figures/{name}"
        self.files.append(relative)
        return relative

    # ---- failures -----------------------------------------------------------------------------------
    @contextmanager
    def part(self, name: str) -> Iterator[None]:
        """Run one part of the section; a failure inside is recorded and shown instead of raised.

        An :class:`~acvf_design.errors.AcvfError` (a check that does not apply to this input) is shown
        as "not available"; anything else as "failed" (a bug), which makes the report's exit status 1.

        Parameters
        ----------
        name
            The part's name, as the page and ``failures`` show it.

        Returns
        -------
        context manager
            The guard.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> with sec.part("division"):
        ...     1 / 0
        >>> sec.status, sec.failures[0]["reason"]
        ('partial', 'ZeroDivisionError: division by zero')
        """
        try:
            yield
        except (KeyboardInterrupt, SystemExit):
            raise
        except AcvfError as exc:
            self._fail(name, "not available", _one_line(exc))
        except Exception as exc:
            self._fail(name, "failed", _one_line(exc))

    def _fail(self, name: str, kind: str, reason: str) -> None:
        self.failures.append({"part": name, "kind": kind, "reason": reason})
        if kind == "failed":
            self.blocks.append(Block("failure", f"{name} failed: {reason}"))
        else:
            self.blocks.append(Block("unavailable", f"{name}: {kind}: {reason}"))
        if kind == "failed":
            self.status = PARTIAL if self.status == OK else self.status

    def fail_all(self, exc: BaseException) -> None:
        """The whole section failed: keep what was shown and say why.

        Parameters
        ----------
        exc
            What it failed with.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> sec.fail_all(RuntimeError("no compiler"))
        >>> sec.status, sec.blocks[-1].content
        ('failed', 'section Demo failed: RuntimeError: no compiler')
        """
        self.status = FAILED
        reason = _one_line(exc)
        self.failures.append({"part": self.title, "kind": "failed", "reason": reason})
        self.blocks.append(Block("failure", f"section {self.title} failed: {reason}"))

    def finish(self) -> dict[str, Any]:
        """The section's entry in ``results.json``: status, failures, time and the data.

        Returns
        -------
        dict
            The entry (JSON-ready).

        Raises
        ------
        ValueError
            When the data uses a key of :data:`RESERVED`.

        Examples
        --------
        >>> sec = Section("demo", "Demo", Path("figures"))
        >>> _ = sec.put(["n"], 3)
        >>> entry = sec.finish()
        >>> entry["status"], entry["n"]
        ('ok', 3)
        """
        self.elapsed_s = time.perf_counter() - self._started
        clash = sorted(set(self.data) & set(RESERVED))
        if clash:
            raise ValueError(f"section {self.key!r} data uses reserved keys {clash}")
        return jsonable(
            {
                "title": self.title,
                "status": self.status,
                "failures": self.failures,
                "elapsed_s": self.elapsed_s,
                **self.data,
            }
        )


__all__ = ["FAILED", "OK", "PARTIAL", "RESERVED", "Block", "Section"]
