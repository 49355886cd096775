"""Planning a sweep: the design of a :class:`~acvf_design.sweep.schema.SweepConfig` expanded into keyed cases.

A case's key is the SHA-256 of its canonical spec (what is computed and how, never labels), so equal
cases merge and a store recognises the cases it already holds.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from acvf_design.errors import ParameterError
from acvf_design.sweep.schema import CASE_DEFAULTS, MODEL_OPTIONS, SCHEMA, SweepConfig, canonical_digest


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


def check_size(cfg: SweepConfig) -> int:
    """:func:`design_size`, or a :class:`ConfigError` when it exceeds ``cfg.max_cases`` (before any case is built)."""
    size = design_size(cfg)
    if size > cfg.max_cases:
        key = ["sweep", "cases"] if cfg.design == "random" else ["parameters"]
        raise cfg.fail(
            key,
            f"the design has {size:,} cases, above the limit of {cfg.max_cases:,} (about 2 kB of memory each while planning); "
            "split the sweep or raise [sweep] max_cases (acvf sweep --max-cases)",
        )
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


__all__ = ["Case", "case_key", "check_size", "design_size", "plan"]
