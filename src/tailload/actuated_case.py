"""Case files of actuated tails: the optional ``[material]``, ``[actuation]``,
``[servo]`` and ``[simulation]`` tables beside a normal case.

Parsing is as strict as :mod:`tailload.case`: unknown keys, wrong types and
non-finite values raise :class:`~tailload.case.CaseError` naming the key. The
rest of the file is handed to :func:`tailload.case.parse_case` unchanged.

Example (``examples/actuated_m1.toml``)::

    [material]
    youngs_modulus = 200e9     # Pa
    poisson_ratio = 0.3        # or shear_modulus (Pa)
    damping = 0.002            # s, Kelvin-Voigt retardation time
    core_radius = 0.002        # m

    [[actuation.segments]]
    type = "rod"               # push-pull
    count = 3
    radius = 0.008             # m, routing radius
    offset = 0.0               # rad

    [[actuation.segments]]
    type = "cable"             # tension only
    count = 3
    radius = 0.008
    offset = 1.0471975511965976

    [servo]
    pulley_radius = 0.01       # m
    max_torque = 20.0          # N m
    max_angle = 3.0            # rad

    [simulation]
    nodes = 51
    time_step = 0.005          # s
    alpha = -0.2               # BDF-alpha parameter, -0.5 <= alpha <= 0
    control = "position"       # or "force"
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tailload.actuation import Actuation, SegmentActuation, Servo
from tailload.case import Case, CaseError, parse_case, read_case_table
from tailload.material import Material

__all__ = [
    "ActuatedCase",
    "SimulationSettings",
    "ACTUATED_TABLES",
    "split_tables",
    "parse_actuated_case",
    "load_actuated_case",
]

#: Top-level tables this module owns.
ACTUATED_TABLES = ("material", "actuation", "servo", "simulation")

#: Control modes of the forward simulation.
CONTROL_MODES = ("position", "force")


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationSettings:
    """Numerical settings of the forward simulation (``[simulation]``).

    Parameters
    ----------
    nodes : int
        Arc-length nodes of the rod, >= 3 (joints and bodies are added). Default 51.
    time_step : float
        Time step [s], > 0. Default 0.005.
    alpha : float
        BDF-alpha parameter, ``-0.5 <= alpha <= 0`` (0: BDF2, -0.5: trapezoidal,
        energy-conserving). Default -0.2.
    control : str
        ``"position"`` (servos impose the displacements) or ``"force"`` (servos
        impose the forces). Default ``"position"``.
    """

    nodes: int = 51
    time_step: float = 0.005
    alpha: float = -0.2
    control: str = "position"

    def __post_init__(self) -> None:
        if isinstance(self.nodes, bool) or not isinstance(self.nodes, int) or self.nodes < 3:
            raise ValueError(f"nodes: must be an integer >= 3, got {self.nodes!r}")
        if not (math.isfinite(self.time_step) and self.time_step > 0):
            raise ValueError(f"time_step: must be > 0, got {self.time_step}")
        if not -0.5 <= self.alpha <= 0.0:
            raise ValueError(f"alpha: must satisfy -0.5 <= alpha <= 0, got {self.alpha}")
        if self.control not in CONTROL_MODES:
            raise ValueError(
                f"control: must be one of {', '.join(CONTROL_MODES)}, got {self.control!r}"
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class ActuatedCase:
    """A case with its core material, actuator layout, servo and simulation settings.

    Parameters
    ----------
    case : Case
        Tail, prescribed trajectory, samples.
    material : Material
        The elastic core.
    actuation : Actuation
        One layout per segment; each routing radius exceeds the core radius.
    servo : Servo
        Pulley and limits.
    simulation : SimulationSettings
        Forward-model settings.
    """

    case: Case
    material: Material
    actuation: Actuation
    servo: Servo = Servo()
    simulation: SimulationSettings = SimulationSettings()

    def __post_init__(self) -> None:
        n_seg = len(self.case.tail.segments)
        if len(self.actuation.segments) != n_seg:
            raise ValueError(
                f"actuation.segments: need one per tail segment ({n_seg}), "
                f"got {len(self.actuation.segments)}"
            )
        for i, layout in enumerate(self.actuation.segments):
            if not layout.radius > self.material.core_radius:
                raise ValueError(
                    f"actuation.segments[{i}].radius: must exceed material.core_radius "
                    f"({self.material.core_radius:g} m), got {layout.radius:g} m"
                )


# -- helpers (same rules and messages as tailload.case) ---------------------------------
def _type_name(value: Any) -> str:
    return {bool: "boolean", str: "string", list: "array", dict: "table"}.get(
        type(value), type(value).__name__
    )


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CaseError(f"{key}: must be a number, got {_type_name(value)}")
    out = float(value)
    if not math.isfinite(out):
        raise CaseError(f"{key}: must be finite, got {value}")
    return out


def _integer(value: Any, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise CaseError(f"{key}: must be an integer, got {_type_name(value)}")
    return value


def _string(value: Any, key: str) -> str:
    if not isinstance(value, str):
        raise CaseError(f"{key}: must be a string, got {_type_name(value)}")
    return value


def _table(value: Any, key: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise CaseError(f"{key}: must be a table, got {_type_name(value)}")
    return value


def _check_keys(table: Mapping[str, Any], key: str, required: set[str], optional: set[str]) -> None:
    allowed = required | optional
    for name in table:
        if name not in allowed:
            raise CaseError(f"{key}.{name}: unknown key; allowed: {', '.join(sorted(allowed))}")
    for name in sorted(required):
        if name not in table:
            raise CaseError(f"{key}.{name}: required key is missing")


def _build(key: str, factory: Any, **kwargs: Any) -> Any:
    try:
        return factory(**kwargs)
    except CaseError:
        raise
    except ValueError as exc:
        raise CaseError(f"{key}.{exc}") from None


# -- the tables ----------------------------------------------------------------------------
def _parse_material(raw: dict[str, Any]) -> Material:
    key = "material"
    _check_keys(
        raw, key, {"youngs_modulus", "core_radius"}, {"shear_modulus", "poisson_ratio", "damping"}
    )
    kwargs = {name: _number(value, f"{key}.{name}") for name, value in raw.items()}
    return _build(key, Material, **kwargs)


def _parse_actuation(raw: dict[str, Any]) -> Actuation:
    _check_keys(raw, "actuation", {"segments"}, set())
    tables = raw["segments"]
    if not isinstance(tables, list) or not all(isinstance(v, dict) for v in tables):
        raise CaseError("actuation.segments: must be an array of tables ([[actuation.segments]])")
    layouts = []
    for i, seg in enumerate(tables):
        key = f"actuation.segments[{i}]"
        _check_keys(seg, key, {"type", "count", "radius"}, {"offset"})
        kwargs: dict[str, Any] = {
            "kind": _string(seg["type"], f"{key}.type"),
            "count": _integer(seg["count"], f"{key}.count"),
            "radius": _number(seg["radius"], f"{key}.radius"),
        }
        if "offset" in seg:
            kwargs["offset"] = _number(seg["offset"], f"{key}.offset")
        try:
            layouts.append(SegmentActuation(**kwargs))
        except ValueError as exc:
            raise CaseError(f"{key}.{exc}") from None
    if not layouts:
        raise CaseError("actuation.segments: need one layout per tail segment")
    return Actuation(segments=tuple(layouts))


def _parse_servo(raw: dict[str, Any]) -> Servo:
    key = "servo"
    _check_keys(raw, key, set(), {"pulley_radius", "max_torque", "max_angle"})
    kwargs = {name: _number(value, f"{key}.{name}") for name, value in raw.items()}
    return _build(key, Servo, **kwargs)


def _parse_simulation(raw: dict[str, Any]) -> SimulationSettings:
    key = "simulation"
    _check_keys(raw, key, set(), {"nodes", "time_step", "alpha", "control"})
    kwargs: dict[str, Any] = {}
    if "nodes" in raw:
        kwargs["nodes"] = _integer(raw["nodes"], f"{key}.nodes")
    for name in ("time_step", "alpha"):
        if name in raw:
            kwargs[name] = _number(raw[name], f"{key}.{name}")
    if "control" in raw:
        kwargs["control"] = _string(raw["control"], f"{key}.control")
    return _build(key, SimulationSettings, **kwargs)


def split_tables(raw: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split a case table into (the normal case table, the actuated tables)."""
    rest = dict(raw)
    mine = {name: rest.pop(name) for name in ACTUATED_TABLES if name in rest}
    return rest, mine


def parse_actuated_case(raw: Mapping[str, Any], *, default_name: str = "case") -> ActuatedCase:
    """Build an :class:`ActuatedCase` from a parsed TOML table.

    ``[material]`` and ``[actuation]`` are required, ``[servo]`` and
    ``[simulation]`` optional; everything else goes to :func:`tailload.case.parse_case`.

    Raises
    ------
    CaseError
        Naming the offending key and the rule it breaks.
    """
    rest, mine = split_tables(raw)
    for name in ("material", "actuation"):
        if name not in mine:
            raise CaseError(f"{name}: required table is missing for an actuated tail")
    material = _parse_material(_table(mine["material"], "material"))
    actuation = _parse_actuation(_table(mine["actuation"], "actuation"))
    servo = _parse_servo(_table(mine.get("servo", {}), "servo"))
    simulation = _parse_simulation(_table(mine.get("simulation", {}), "simulation"))
    case = parse_case(rest, default_name=default_name)
    try:
        return ActuatedCase(
            case=case, material=material, actuation=actuation, servo=servo, simulation=simulation
        )
    except ValueError as exc:
        raise CaseError(str(exc)) from None


def load_actuated_case(path: str | Path) -> ActuatedCase:
    """Read and validate an actuated case file (messages prefixed by the file name)."""
    p = Path(path)
    raw = read_case_table(p)
    try:
        return parse_actuated_case(raw, default_name=p.stem)
    except CaseError as exc:
        raise CaseError(f"{p.name}: {exc}") from None
