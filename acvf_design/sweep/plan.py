"""Planning a sweep: the design of a :class:`~acvf_design.sweep.schema.SweepConfig` expanded into keyed cases.

A case's key is the SHA-256 of its canonical spec (what is computed and how, never labels), so equal
cases merge and a store recognises the cases it already holds.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from acvf_design.errors import ConfigError, ParameterError
from acvf_design.sweep.schema import (
    CASE_DEFAULTS,
    MAX_PLANNED_CASES,
    MAX_PLANNED_CASES_ENV,
    MODEL_OPTIONS,
    PLAN_BYTES_PER_CASE,
    PLAN_SECONDS_PER_CASE,
    SCHEMA,
    SweepConfig,
    canonical_digest,
)
from acvf_design.workload import human_bytes


@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    Attributes
    ----------
    key
        SHA-256 (hex, 32 characters) of ``spec``: the case's identity in the store.
    spec
        Everything that determines the result: path, law, gains, wind, starts, what to compute and how.
    label
        Names that do not change the result (the initial-condition set's name).
    """

    key: str
    spec: dict[str, Any]
    label: dict[str, Any]


def case_key(spec: Mapping[str, Any]) -> str:
    """The key of a case spec: SHA-256 of its canonical JSON, 32 hex characters."""
    return canonical_digest(spec)[:32]


def design_size(cfg: SweepConfig) -> int:
    """Number of draws of the design before duplicates merge (the grid's product, or the random design's ``cases``), without expanding it."""
    if cfg.design != "grid":
        return int(cfg.cases or 0)
    size = 1
    for axis in cfg.parameters.values():
        size *= max(1, len(axis)) if isinstance(axis, list) else 1
    return size


def planned_cases_limit() -> int:
    """The most cases a plan may hold in memory: ``$ACVF_MAX_PLANNED_CASES``, else :data:`~acvf_design.sweep.schema.MAX_PLANNED_CASES`.

    Returns
    -------
    int
        The ceiling in force.

    Raises
    ------
    ConfigError
        When the environment variable is not a positive whole number.

    Examples
    --------
    >>> planned_cases_limit() >= 1
    True
    """
    text = os.environ.get(MAX_PLANNED_CASES_ENV)
    if not text:
        return MAX_PLANNED_CASES
    try:
        value = int(float(text))
    except (ValueError, OverflowError):
        value = 0
    if value < 1:
        raise ConfigError(f"{MAX_PLANNED_CASES_ENV} must be a positive whole number of cases, got {text!r}")
    return value


def plan_cost(cases: float) -> str:
    """The memory and time of planning ``cases`` cases, in words (the estimate of a refusal).

    Examples
    --------
    >>> plan_cost(1e9)
    '~1.1 TB of memory and ~42 h to plan'
    """
    seconds = float(cases) * PLAN_SECONDS_PER_CASE
    unit, size = next((u, n) for u, n in (("days", 86400.0), ("h", 3600.0), ("min", 60.0), ("s", 0.0)) if seconds >= n * 2 or n == 0.0)
    value = seconds / size if size else seconds
    time_text = f"{value:.2g} {unit}" if value < 10 else f"{value:,.0f} {unit}"
    return f"~{human_bytes(float(cases) * PLAN_BYTES_PER_CASE)} of memory and ~{time_text} to plan"


def check_max_cases(cfg: SweepConfig, key: Sequence[str] = ("sweep", "max_cases")) -> None:
    """Refuse ``cfg.max_cases`` above what planning can hold in memory (:func:`planned_cases_limit`), naming ``key``.

    Parameters
    ----------
    cfg
        The configuration (its ``max_cases`` already read).
    key
        Where the limit was given, for the message (``["sweep", "max_cases"]`` or ``["--max-cases"]``).

    Raises
    ------
    ConfigError
        Above the ceiling, with the memory and time a design that size would take to plan.
    """
    ceiling = planned_cases_limit()
    if cfg.max_cases > ceiling:
        raise cfg.fail(
            list(key),
            f"max_cases = {cfg.max_cases:,} is above the {ceiling:,} cases a plan can hold in memory (a design that size: "
            f"{plan_cost(cfg.max_cases)}); split the sweep into several configs or raise the ceiling with {MAX_PLANNED_CASES_ENV}=N",
        )


def check_size(cfg: SweepConfig) -> int:
    """The design's size (:func:`design_size`), refused before any case is built when it is too large.

    Parameters
    ----------
    cfg
        The configuration.

    Returns
    -------
    int
        The number of draws of the design.

    Raises
    ------
    ConfigError
        When the size is above ``cfg.max_cases`` or above the ceiling a plan can hold (:func:`planned_cases_limit`),
        with the memory and time planning it would take and how to raise the limit.
    """
    size = design_size(cfg)
    key = ["sweep", "cases"] if cfg.design == "random" else ["parameters"]
    ceiling = planned_cases_limit()
    limit = min(cfg.max_cases, ceiling)
    if size > limit:
        if size <= ceiling:
            advice = "split the sweep or raise [sweep] max_cases (acvf sweep --max-cases)"
        else:
            advice = (
                f"split the sweep into several configs ([sweep] max_cases goes up to {ceiling:,}, what a plan can hold in memory; "
                f"{MAX_PLANNED_CASES_ENV}=N raises that)"
            )
        raise cfg.fail(key, f"the design has {size:,} cases ({plan_cost(size)}), above the limit of {limit:,} cases; {advice}")
    return size


def _draws(cfg: SweepConfig) -> Iterable[dict[str, Any]]:
    names = sorted(cfg.parameters)
    if cfg.design == "grid":
        axes = [cfg.parameters[n] for n in names]
        for combo in itertools.product(*axes):
            yield dict(zip(names, combo, strict=True))
        return
    import numpy as np

    rng = np.random.default_rng(cfg.seed)
    for _ in range(int(cfg.cases or 0)):
        draw = {}
        for n in names:
            axis = cfg.parameters[n]
            if isinstance(axis, dict):
                draw[n] = float(rng.uniform(axis["min"], axis["max"]))
            else:
                draw[n] = axis[int(rng.integers(len(axis)))]
        yield draw


def _fly_spec(cfg: SweepConfig, spec: Mapping[str, Any], model: Mapping[str, Any]) -> dict[str, Any]:
    """The ``fly`` entry of a case (the ``[fly]`` options resolved for it), or a :class:`ConfigError` for a flight the airframe refuses."""
    from acvf_design.sweep.fly import case_options, flight_setup

    options = case_options(cfg.fly, spec["airspeed"], model)
    try:
        flight_setup({**spec, "fly": options})
    except ParameterError as exc:
        raise cfg.fail(["fly", "airspeed"], f"in some cases: {' '.join(str(exc).split())}") from None
    return options


def plan(cfg: SweepConfig) -> list[Case]:
    """Expand the design into cases (duplicates — e.g. a gain the law does not take — merged).

    Raises
    ------
    ConfigError
        For a design larger than ``cfg.max_cases`` (:func:`check_size`, before anything is expanded), an empty design or a case that cannot be flown (wind at or above airspeed, a law without
        the manifold that ``verify`` needs), naming the key.
    """
    from acvf_design.laws import SlidingModeLaw, get_law

    check_size(cfg)
    cases: dict[str, Case] = {}
    law_cache: dict[str, Any] = {}
    for draw in _draws(cfg):
        values = {**CASE_DEFAULTS, **draw}
        law_name = values["law"]
        law = law_cache.setdefault(law_name, get_law(law_name))
        if "verify" in cfg.compute and not isinstance(law, SlidingModeLaw):
            raise cfg.fail(["parameters", "law"], f"verify needs a sliding-mode law; {law_name!r} is not one")
        params = {}
        for p in law.params:
            value = values.get(p.name, p.default)
            try:
                params[p.name] = p.check(value)
            except ParameterError as exc:
                raise cfg.fail(["parameters", p.name], str(exc)) from None
        if values["wind_speed"] >= values["airspeed"]:
            raise cfg.fail(
                ["parameters", "wind_speed"],
                f"wind speed {values['wind_speed']:g} m/s is at or above the airspeed {values['airspeed']:g} m/s in some cases",
            )
        model = {name: float(values[name]) for name in MODEL_OPTIONS if values.get(name) is not None}
        ic_name = values["initial_conditions"]
        spec: dict[str, Any] = {
            "schema": SCHEMA,
            "path": values["path"],
            "law": law_name,
            "params": params,
            "airspeed": float(values["airspeed"]),
            "wind_speed": float(values["wind_speed"]),
            "wind_direction_deg": float(values["wind_direction_deg"]),
            "initial_conditions": cfg.initial_conditions[ic_name],
            "compute": list(cfg.compute),
            "simulation": dict(cfg.simulation),
        }
        if model:
            spec["model"] = model
        if "verify" in cfg.compute:
            spec["mu"] = float(values["mu"])
            spec["verify"] = dict(cfg.verify)
        if "ocp" in cfg.compute:
            spec["ocp"] = dict(cfg.ocp)
        if "fly" in cfg.compute:
            spec["fly"] = _fly_spec(cfg, spec, model)
        key = case_key(spec)
        if key not in cases:
            cases[key] = Case(key, spec, {"initial_conditions": ic_name})
    if not cases:
        raise cfg.fail(["parameters"], "empty design: no cases")
    return list(cases.values())


__all__ = ["Case", "case_key", "check_max_cases", "check_size", "design_size", "plan", "plan_cost", "planned_cases_limit"]
