"""SymPy expressions to plain JSON data and back, rebuilt node by node without evaluating anything again.

Pickling a SymPy tree calls each class's constructor on load, which re-evaluates it (a ``Min`` or
``Max`` with symbolic arguments re-runs its pairwise comparisons, seconds for a long program). Here
each node is stored as its class and arguments and rebuilt the way the constructor would have
left it after evaluation (``Add``/``Mul`` from their ordered arguments, ``Min``/``Max`` with their
argument set, functions with ``evaluate=False``), so a loaded tree is equal, argument for argument,
to the one stored. Only classes defined in ``sympy`` modules are loaded.
"""

from __future__ import annotations

import hashlib
import importlib
import json
from collections.abc import Iterable
from typing import Any

import sympy as sp
from sympy.core.function import Application
from sympy.core.operations import AssocOp, LatticeOp
from sympy.core.relational import Relational
from sympy.core.singleton import Singleton
from sympy.functions.elementary.piecewise import ExprCondPair, Piecewise


class StoreError(ValueError):
    """An expression that cannot be stored, or stored data that does not describe one.

    Parameters
    ----------
    *args
        The message, as for :class:`Exception`.

    Examples
    --------
    >>> try:
    ...     decode({"classes": ["os:system"], "nodes": []})
    ... except StoreError as error:
    ...     print(isinstance(error, ValueError), error)
    True not a SymPy class: 'os:system'
    """


def _class_name(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _load_class(name: str) -> type:
    module, _, qualname = name.partition(":")
    if not (module == "sympy" or module.startswith("sympy.")) or not qualname or "." in qualname:
        raise StoreError(f"not a SymPy class: {name!r}")
    try:
        cls = getattr(importlib.import_module(module), qualname)
    except (ImportError, AttributeError) as exc:
        raise StoreError(f"unknown class {name!r}") from exc
    if not (isinstance(cls, type) and issubclass(cls, sp.Basic)):
        raise StoreError(f"not a SymPy class: {name!r}")
    return cls


class Encoder:
    """Collects expressions into one shared node table (equal subtrees are stored once).

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> encoder = Encoder()
    >>> roots = [encoder.add(sp.Max(x, 0) + sp.sin(x))]
    >>> encoder.data()["nodes"][roots[0]][1]
    'node'
    """

    def __init__(self) -> None:
        self.classes: list[str] = []
        self.nodes: list[list[Any]] = []
        self._class_index: dict[type, int] = {}
        self._node_index: dict[sp.Basic, int] = {}

    def _cls(self, cls: type) -> int:
        index = self._class_index.get(cls)
        if index is None:
            index = self._class_index[cls] = len(self.classes)
            self.classes.append(_class_name(cls))
        return index

    def add(self, expr: sp.Basic) -> int:
        """The index of ``expr`` in the node table (its subtrees first).

        Parameters
        ----------
        expr
            A SymPy expression of classes defined in ``sympy``.

        Returns
        -------
        int
            The node's index.

        Raises
        ------
        StoreError
            For a ``Dummy``, a ``Wild``, a symbol subclass or another atom that cannot be stored.

        Examples
        --------
        >>> import sympy as sp
        >>> x = sp.Symbol("x", real=True)
        >>> encoder = Encoder()
        >>> roots = [encoder.add(sp.Max(x, 0) + sp.sin(x))]
        >>> encoder.add(x) < roots[0]
        True
        """
        index = self._node_index.get(expr)
        if index is not None:
            return index
        cls = type(expr)
        if isinstance(cls, Singleton):
            node = [self._cls(cls), "S"]
        elif isinstance(expr, sp.Dummy) or isinstance(expr, sp.Wild):
            raise StoreError(f"cannot store {cls.__name__} {expr}")
        elif isinstance(expr, sp.Symbol):
            if cls is not sp.Symbol:
                raise StoreError(f"cannot store symbol class {cls.__name__}")
            given = getattr(expr, "_assumptions_orig", None)
            node = [self._cls(cls), "sym", expr.name, sorted((given if given is not None else expr.assumptions0).items())]
        elif isinstance(expr, sp.Integer):
            node = [self._cls(sp.Integer), "int", str(int(expr))]
        elif isinstance(expr, sp.Rational):
            node = [self._cls(sp.Rational), "rat", str(int(expr.p)), str(int(expr.q))]
        elif isinstance(expr, sp.Float):
            sign, man, exp, bc = expr._mpf_
            node = [self._cls(sp.Float), "flt", [int(sign), hex(int(man)), int(exp), int(bc)], int(expr._prec)]
        elif expr.is_Atom:
            raise StoreError(f"cannot store atom {cls.__name__} {expr}")
        else:
            node = [self._cls(cls), "node", [self.add(arg) for arg in expr.args]]
        index = self._node_index[expr] = len(self.nodes)
        self.nodes.append(node)
        return index

    def data(self) -> dict[str, Any]:
        """The class and node tables (JSON-ready).

        Returns
        -------
        dict
            ``{"classes": [...], "nodes": [...]}``, the input of :func:`decode`.

        Examples
        --------
        >>> import sympy as sp
        >>> x = sp.Symbol("x", real=True)
        >>> encoder = Encoder()
        >>> roots = [encoder.add(sp.Max(x, 0) + sp.sin(x))]
        >>> sorted(encoder.data())
        ['classes', 'nodes']
        """
        return {"classes": self.classes, "nodes": self.nodes}


def rebuilds_exactly(encoder: Encoder, roots: list[int]) -> bool:
    """Whether ``encoder``'s data decodes into trees that encode to the same data again (checked before storing).

    The encoding records every node's class and arguments, each symbol's name and assumptions and each
    number exactly, so equal data means the rebuilt trees are the encoded ones, node for node (a class
    whose constructor evaluates its arguments into another tree is caught), without printing both trees
    with ``srepr``, which orders the terms of every sum again and costs as much as deriving a law.

    Parameters
    ----------
    encoder
        The encoder holding the trees.
    roots
        Node indices of the trees to check.

    Returns
    -------
    bool
        True when the data may be stored.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> encoder = Encoder()
    >>> roots = [encoder.add(sp.Max(x, 0) + sp.sin(x))]
    >>> rebuilds_exactly(encoder, roots)
    True
    """
    data = encoder.data()
    try:
        nodes = decode(data)
        again = Encoder()
        rebuilt = [again.add(nodes[i]) for i in roots]
    except (StoreError, IndexError):
        return False
    return rebuilt == roots and again.data() == data


def round_trips(encoder: Encoder, exprs: list[sp.Basic], roots: list[int]) -> bool:
    """Whether ``encoder``'s data rebuilds ``exprs`` (at node indices ``roots``) exactly (:func:`rebuilds_exactly`).

    Parameters
    ----------
    encoder
        The encoder holding the trees.
    exprs
        The expressions that were added.
    roots
        Their node indices.

    Returns
    -------
    bool
        True when the data may be stored.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> encoder = Encoder()
    >>> roots = [encoder.add(sp.Max(x, 0) + sp.sin(x))]
    >>> round_trips(encoder, [sp.Max(x, 0) + sp.sin(x)], roots)
    True
    """
    return len(exprs) == len(roots) and rebuilds_exactly(encoder, roots)


def digest(exprs: Iterable[sp.Basic]) -> str:
    """A SHA-256 of ``exprs`` in order: their classes, symbols with their assumptions and exact numbers (cheaper than ``srepr``).

    Parameters
    ----------
    exprs
        The expressions.

    Returns
    -------
    str
        The digest in hex.

    Raises
    ------
    StoreError
        For an expression that cannot be stored.

    Examples
    --------
    >>> import sympy as sp
    >>> digest([sp.Symbol("x", real=True)]) == digest([sp.Symbol("x", positive=True)])
    False
    """
    encoder = Encoder()
    roots = [encoder.add(expr) for expr in exprs]
    return hashlib.sha256(json.dumps([roots, encoder.data()], separators=(",", ":")).encode("utf-8")).hexdigest()


def _build(cls: type, args: tuple[sp.Basic, ...]) -> sp.Basic:
    if issubclass(cls, LatticeOp):
        obj = sp.Basic.__new__(cls, *args)
        obj._argset = frozenset(args)
        return obj
    if issubclass(cls, AssocOp):
        return cls._from_args(args)
    if issubclass(cls, (Piecewise, ExprCondPair)):
        return sp.Basic.__new__(cls, *args)
    if issubclass(cls, (Application, sp.Pow, Relational)):
        return cls(*args, evaluate=False)
    return sp.Basic.__new__(cls, *args)


def decode(data: dict[str, Any]) -> list[sp.Basic]:
    """Every node of ``data`` (from :meth:`Encoder.data`), rebuilt without evaluating anything again.

    Parameters
    ----------
    data
        The class and node tables.

    Returns
    -------
    list
        The rebuilt node of each index, equal argument for argument to the one stored.

    Raises
    ------
    StoreError
        On malformed data or a class outside ``sympy``.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> encoder = Encoder()
    >>> roots = [encoder.add(sp.Max(x, 0) + sp.sin(x))]
    >>> decode(encoder.data())[roots[0]] == sp.Max(x, 0) + sp.sin(x)
    True
    """
    try:
        classes = [_load_class(name) for name in data["classes"]]
        built: list[sp.Basic] = []
        for node in data["nodes"]:
            cls, tag = classes[node[0]], node[1]
            if tag == "S":
                if not isinstance(cls, Singleton):
                    raise StoreError(f"{cls.__name__} is not a singleton")
                value = getattr(sp.S, cls.__name__)
            elif tag == "sym":
                value = sp.Symbol(str(node[2]), **{str(k): v for k, v in node[3]})
            elif tag == "int":
                value = sp.Integer(int(node[2]))
            elif tag == "rat":
                value = sp.Rational(int(node[2]), int(node[3]))
            elif tag == "flt":
                sign, man, exp, bc = node[2]
                value = sp.Float._new((int(sign), int(man, 16), int(exp), int(bc)), int(node[3]), zero=False)
            elif tag == "node":
                if not all(isinstance(i, int) and 0 <= i < len(built) for i in node[2]):
                    raise StoreError("a node refers to one not yet built")
                value = _build(cls, tuple(built[i] for i in node[2]))
            else:
                raise StoreError(f"unknown node tag {tag!r}")
            if type(value) is not cls:
                raise StoreError(f"{cls.__name__} rebuilt as {type(value).__name__}")
            built.append(value)
        return built
    except StoreError:
        raise
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as exc:
        raise StoreError(f"malformed expression data: {exc}") from exc


__all__ = ["Encoder", "StoreError", "decode", "digest", "rebuilds_exactly", "round_trips"]
