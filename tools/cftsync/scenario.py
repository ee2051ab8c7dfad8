"""The one reader (and writer) of the scenario files: scenarios/*.toml, the format of
crates/cft-cosim/src/scenario.rs, with the same fields and defaults.

A scenario is a base setup (start values per instance: plant1, plant2, controller1,
controller2), optional variants (overrides of the base, one run each), a duration, a step,
a record interval, the joint of the error indices and their windows (eq. 4.7).

Sweeps (tools.tuning) override start values by name:

* ``"Kp[1]"`` (no instance): both controllers;
* ``"controller1.Kp[1]"``, ``"plant2.noise_std[1]"``: one instance;
* ``"plant.X"`` / ``"controller.X"``: both plants / both controllers;
* ``"k"``: the weight k of eqs. 3.2/4.6 on both controllers — a number is a constant k
  (``k_schedule_n = 0``), a list of ``[t, k]`` pairs a schedule (``k_schedule_t/k``).
"""

from __future__ import annotations

import math
import os
import pathlib
import tomllib
from dataclasses import dataclass, field
from typing import Any

from .paths import SCENARIOS

INSTANCES = ("plant1", "plant2", "controller1", "controller2")
GROUPS = {"plant": ("plant1", "plant2"), "controller": ("controller1", "controller2")}
K_SCHEDULE_MAX = 16  # breakpoints the controller FMU holds (k_schedule_t[1..16])
H = 5e-4  # the report's 2 kHz sample time; the scenario files' default step
KEYS = {"name", "description", "duration", "step", "record_every", "index_joint", "window", "variant"}


@dataclass
class Scenario:
    """A scenario file, as the Rust master reads it (the same fields and defaults)."""

    name: str
    description: str
    duration: float
    step: float
    record_every: int
    index_joint: int
    windows: list[tuple[float, float]]
    setup: dict[str, dict[str, Any]]
    #: variant name -> {instance: overrides}, in file order.
    variants: dict[str, dict[str, dict[str, Any]]] = field(default_factory=dict)

    def variant(self, name: str | None = None) -> dict[str, dict[str, Any]]:
        """The start values of a variant (base + its overrides); the base alone for None."""
        if name is None:
            return merge(self.setup)
        if name not in self.variants:
            raise KeyError(f"scenario {self.name} has no variant {name!r} (it has {list(self.variants)})")
        return merge(self.setup, self.variants[name])

    def runs(self) -> list[tuple[str, dict[str, dict[str, Any]]]]:
        """As the Rust master: one run per variant, or the base alone (named after the scenario)."""
        if not self.variants:
            return [(self.name, self.variant())]
        return [(v, self.variant(v)) for v in self.variants]


def merge(setup: dict[str, dict[str, Any]], *overrides: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """A copy of `setup` with every value of each override put on top, per instance."""
    out = {inst: dict(setup.get(inst, {})) for inst in INSTANCES}
    for over in overrides:
        for inst, values in over.items():
            if inst not in INSTANCES:
                raise KeyError(f"unknown instance {inst!r} (expected one of {INSTANCES})")
            out[inst].update(values)
    return out


def resolve(path: str | os.PathLike) -> pathlib.Path:
    """A scenario path: a bare name means <root>/scenarios/<name>.toml."""
    path = pathlib.Path(path)
    return SCENARIOS / f"{path}.toml" if not path.suffix and len(path.parts) == 1 else path


def parse(doc: dict[str, Any], origin: str = "scenario") -> Scenario:
    """A Scenario from a parsed TOML document; unknown top-level keys are an error."""
    unknown = set(doc) - KEYS - set(INSTANCES)
    if unknown:
        raise ValueError(f"{origin}: unknown keys {sorted(unknown)}")
    return Scenario(
        name=doc["name"],
        description=doc.get("description", ""),
        duration=float(doc["duration"]),
        step=float(doc.get("step", H)),
        record_every=int(doc.get("record_every", 20)),
        index_joint=int(doc.get("index_joint", 1)),
        windows=[(float(w["from"]), float(w["to"])) for w in doc.get("window", [])],
        setup={inst: dict(doc.get(inst, {})) for inst in INSTANCES},
        variants={v["name"]: {i: dict(v[i]) for i in INSTANCES if i in v} for v in doc.get("variant", [])},
    )


def load(path: str | os.PathLike) -> Scenario:
    """Read a scenario file (a bare name means <root>/scenarios/<name>.toml)."""
    path = resolve(path)
    with open(path, "rb") as f:
        return parse(tomllib.load(f), str(path))


def loads(text: str) -> Scenario:
    return parse(tomllib.loads(text))


def targets(name: str) -> tuple[tuple[str, ...], str]:
    """(instances, variable) that an override name addresses."""
    inst, dot, var = name.partition(".")
    if not dot:
        return GROUPS["controller"], name
    if inst in GROUPS:
        return GROUPS[inst], var
    if inst in INSTANCES:
        return (inst,), var
    raise ValueError(f"override {name!r}: unknown instance {inst!r} "
                     f"(expected one of {INSTANCES} or {tuple(GROUPS)})")


def apply_overrides(values: dict[str, dict[str, Any]], overrides: dict[str, Any]) -> None:
    """Put `overrides` (names as in the module doc) on top of per-instance start values."""
    for name, value in overrides.items():
        if name == "k":
            for inst in GROUPS["controller"]:
                set_k(values[inst], value)
            continue
        insts, var = targets(name)
        for inst in insts:
            values[inst][var] = value


def set_k(values: dict[str, Any], k: Any) -> None:
    """A constant k (number) or a schedule (list of [t, k] pairs, t strictly increasing)."""
    for key in [key for key in values if key.startswith(("k_schedule_t[", "k_schedule_k["))]:
        del values[key]
    if isinstance(k, (int, float)):
        values["k_schedule_n"] = 0
        values["k"] = float(k)
        return
    pairs = [(float(t), float(v)) for t, v in k]
    if not 1 <= len(pairs) <= K_SCHEDULE_MAX:
        raise ValueError(f"a k schedule has 1..{K_SCHEDULE_MAX} breakpoints, got {len(pairs)}")
    if any(b[0] <= a[0] for a, b in zip(pairs, pairs[1:])):
        raise ValueError(f"k schedule times must increase strictly: {pairs}")
    values["k_schedule_n"] = len(pairs)
    for i, (t, v) in enumerate(pairs, start=1):
        values[f"k_schedule_t[{i}]"] = t
        values[f"k_schedule_k[{i}]"] = v


# ------------------------------------------------------------------------------ writing


def _key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else '"' + key.replace('"', '\\"') + '"'


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        text = repr(v)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise TypeError(f"cannot write {v!r} ({type(v).__name__}) to a scenario file")


def to_toml(name: str, description: str, duration: float, step: float, record_every: int,
            index_joint: int, windows: list[tuple[float, float]],
            values: dict[str, dict[str, Any]]) -> str:
    """A scenario file with no variant (one run)."""
    lines = [f"name = {_value(name)}", f"description = {_value(description)}",
             f"duration = {_value(float(duration))}", f"step = {_value(float(step))}",
             f"record_every = {int(record_every)}", f"index_joint = {int(index_joint)}", ""]
    for a, b in windows:
        lines += ["[[window]]", f"from = {_value(float(a))}", f"to = {_value(float(b))}", ""]
    for inst in INSTANCES:
        lines.append(f"[{inst}]")
        lines += [f"{_key(k)} = {_value(v)}" for k, v in sorted(values.get(inst, {}).items())]
        lines.append("")
    return "\n".join(lines)
