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
    time_step = 0.005          # s; the duration must be a whole number of steps
    alpha = -0.2               # BDF-alpha parameter, -0.5 <= alpha <= 0
    control = "position"       # or "force"
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tailload._toml import CaseError, build, check_keys, integer, number, string, table
from tailload.actuation import Actuation, SegmentActuation, Servo
from tailload.case import Case, parse_case, read_case_table
from tailload.material import Material

__all__ = [
    "ActuatedCase",
    "SimulationSettings",
    "ACTUATED_TABLES",
    "split_tables",
    "validate_tables",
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
        Time step [s], > 0. Default 0.005. In an :class:`ActuatedCase` it must also
        fit the trajectory: at most its duration, the duration a whole number of
        steps (within 1e-9 relative: the BDF-alpha formula needs a constant step),
        and at most 10,000,000 steps (:func:`tailload.rod.time_grid`).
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
        # the forward model's time grid must fit the trajectory (checked here, so a
        # case file with a bad [simulation].time_step fails on loading)
        from tailload.rod import time_steps

        time_steps(
            self.case.trajectory.duration, self.simulation.time_step, key="simulation.time_step"
        )


# -- the tables ----------------------------------------------------------------------------
def _parse_material(raw: dict[str, Any]) -> Material:
    key = "material"
    check_keys(
        raw, key, {"youngs_modulus", "core_radius"}, {"shear_modulus", "poisson_ratio", "damping"}
    )
    kwargs = {name: number(value, f"{key}.{name}") for name, value in raw.items()}
    return build(key, Material, **kwargs)


def _parse_actuation(raw: dict[str, Any]) -> Actuation:
    check_keys(raw, "actuation", {"segments"}, set())
    tables = raw["segments"]
    if not isinstance(tables, list) or not all(isinstance(v, dict) for v in tables):
        raise CaseError("actuation.segments: must be an array of tables ([[actuation.segments]])")
    layouts = []
    for i, seg in enumerate(tables):
        key = f"actuation.segments[{i}]"
        check_keys(seg, key, {"type", "count", "radius"}, {"offset"})
        kwargs: dict[str, Any] = {
            "kind": string(seg["type"], f"{key}.type"),
            "count": integer(seg["count"], f"{key}.count"),
            "radius": number(seg["radius"], f"{key}.radius"),
        }
        if "offset" in seg:
            kwargs["offset"] = number(seg["offset"], f"{key}.offset")
        try:
            layouts.append(SegmentActuation(**kwargs))
        except ValueError as exc:
            raise CaseError(f"{key}.{exc}") from None
    if not layouts:
        raise CaseError("actuation.segments: need one layout per tail segment")
    return Actuation(segments=tuple(layouts))


def _parse_servo(raw: dict[str, Any]) -> Servo:
    key = "servo"
    check_keys(raw, key, set(), {"pulley_radius", "max_torque", "max_angle"})
    kwargs = {name: number(value, f"{key}.{name}") for name, value in raw.items()}
    return build(key, Servo, **kwargs)


def _parse_simulation(raw: dict[str, Any]) -> SimulationSettings:
    key = "simulation"
    check_keys(raw, key, set(), {"nodes", "time_step", "alpha", "control"})
    kwargs: dict[str, Any] = {}
    if "nodes" in raw:
        kwargs["nodes"] = integer(raw["nodes"], f"{key}.nodes")
    for name in ("time_step", "alpha"):
        if name in raw:
            kwargs[name] = number(raw[name], f"{key}.{name}")
    if "control" in raw:
        kwargs["control"] = string(raw["control"], f"{key}.control")
    return build(key, SimulationSettings, **kwargs)


def split_tables(raw: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split a case table into (the normal case table, the actuated tables)."""
    rest = dict(raw)
    mine = {name: rest.pop(name) for name in ACTUATED_TABLES if name in rest}
    return rest, mine


def validate_tables(mine: Mapping[str, Any]) -> None:
    """Check the actuated tables that are present (for commands that do not use them).

    Raises
    ------
    CaseError
        Naming the offending key and the rule it breaks.
    """
    parsers = {
        "material": _parse_material,
        "actuation": _parse_actuation,
        "servo": _parse_servo,
        "simulation": _parse_simulation,
    }
    for name, value in mine.items():
        parsers[name](table(value, name))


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
    material = _parse_material(table(mine["material"], "material"))
    actuation = _parse_actuation(table(mine["actuation"], "actuation"))
    servo = _parse_servo(table(mine.get("servo", {}), "servo"))
    simulation = _parse_simulation(table(mine.get("simulation", {}), "simulation"))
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
