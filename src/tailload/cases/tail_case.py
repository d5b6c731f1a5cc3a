"""Case files: a tail, a waypoint trajectory and a time grid, in TOML.

The format (every key, its unit, its default) is documented in
``docs/case-format.md``. Parsing is strict: unknown keys, wrong types, non-finite
values and every rule of the data types are errors that name the key, raised as
:class:`CaseError` (a ``ValueError``) before any work starts.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tailload.cases.fields import (
    CaseError,
    build,
    check_keys,
    check_name,
    number,
    numbers,
    read_toml,
    shown,
    shown_key,
    table,
    tables,
    type_name,
)
from tailload.cases.limits import Kinematics, check_case_estimate, check_resolution
from tailload.model import pickling
from tailload.model.loading import check_bend_angles
from tailload.model.tail import Body, Segment, Tail
from tailload.model.trajectory import WaypointTrajectory

__all__ = [
    "Case",
    "load_case",
    "parse_case",
    "read_case_table",
]

DEFAULT_SAMPLES = 501
#: Most time samples a case may ask for (about 150 MB of results per million samples).
MAX_SAMPLES = 20_000_000
#: Most tail segments, rigid bodies and trajectory spans a case may have.
MAX_SEGMENTS = 100
MAX_BODIES = 1_000
MAX_SPANS = 10_000

_TAIL_DEFAULTS = {f.name: f.default for f in fields(Tail) if isinstance(f.default, float)}


@dataclass(frozen=True, slots=True, kw_only=True)
class Case:
    """A complete computation: tail, trajectory and time samples.

    Parameters
    ----------
    tail : Tail
        The tail.
    trajectory : WaypointTrajectory
        Its motion.
    samples : int
        Number of time samples, >= 2, on ``linspace(0, duration, samples)``.
    name : str
        A label for the case (used in files and plots).
    """

    __getstate__ = pickling.getstate
    __setstate__ = pickling.setstate

    tail: Tail
    trajectory: WaypointTrajectory
    samples: int = DEFAULT_SAMPLES
    name: str = "case"

    def __post_init__(self) -> None:
        if not isinstance(self.samples, int) or isinstance(self.samples, bool) or self.samples < 2:
            raise ValueError(f"samples: must be an integer >= 2, got {self.samples!r}")
        if self.samples > MAX_SAMPLES:
            raise ValueError(
                f"samples: must be <= {MAX_SAMPLES:,} (about 150 MB of results per million "
                f"samples), got {self.samples:,}"
            )
        if self.trajectory.n_segments != len(self.tail.segments):
            raise ValueError(
                f"trajectory.segments: need one per tail segment ({len(self.tail.segments)}), "
                f"got {self.trajectory.n_segments}"
            )

    def times(self) -> NDArray[np.float64]:
        """The time samples ``linspace(0, total duration, samples)`` [s]."""
        return np.linspace(0.0, self.trajectory.duration, self.samples)


# -- the schema ------------------------------------------------------------------------
def _parse_tail(raw: dict[str, Any]) -> tuple[list[Segment], list[Body], dict[str, Any]]:
    """The segments, bodies and scalar settings of ``[tail]`` (the Tail not yet built)."""
    check_keys(raw, "tail", {"segments"}, {"gravity", "radius", "blend", "bodies"})
    segments = []
    seg_tables = tables(raw["segments"], "tail.segments", MAX_SEGMENTS)
    if not seg_tables:
        raise CaseError("tail.segments: a tail needs at least one segment")
    for i, seg in enumerate(seg_tables):
        key = f"tail.segments[{i}]"
        check_keys(seg, key, {"length", "mass"}, {"density"})
        kwargs: dict[str, Any] = {
            "length": number(seg["length"], f"{key}.length"),
            "mass": number(seg["mass"], f"{key}.mass"),
        }
        if "density" in seg:
            kwargs["density"] = tuple(numbers(seg["density"], f"{key}.density", 2))
        segments.append(build(key, Segment, **kwargs))
    bodies = []
    for i, body in enumerate(tables(raw.get("bodies", []), "tail.bodies", MAX_BODIES)):
        key = f"tail.bodies[{i}]"
        check_keys(body, key, {"s", "mass"}, {"inertia"})
        kwargs = {"s": number(body["s"], f"{key}.s"), "mass": number(body["mass"], f"{key}.mass")}
        if "inertia" in body:
            kwargs["inertia"] = tuple(numbers(body["inertia"], f"{key}.inertia", 3))
        bodies.append(build(key, Body, **kwargs))
    settings: dict[str, Any] = {}
    for name in ("gravity", "radius", "blend"):
        if name in raw:
            settings[name] = number(raw[name], f"tail.{name}")
    return segments, bodies, settings


def _parse_trajectory(
    raw: dict[str, Any], n_segments: int
) -> tuple[tuple[float, ...], NDArray[np.float64], list[str], int]:
    """Durations, waypoints (and each segment's waypoint key) and samples of ``[trajectory]``."""
    check_keys(raw, "trajectory", {"durations", "segments"}, {"samples"})
    if isinstance(raw["durations"], list) and len(raw["durations"]) > MAX_SPANS:
        raise CaseError(
            f"trajectory.durations: at most {MAX_SPANS:,} spans, got {len(raw['durations']):,}"
        )
    durations = numbers(raw["durations"], "trajectory.durations")
    if not durations:
        raise CaseError("trajectory.durations: need at least one span")
    for i, d in enumerate(durations):
        if not d > 0:
            raise CaseError(f"trajectory.durations[{i}]: must be > 0, got {d:g}")
    samples = raw.get("samples", DEFAULT_SAMPLES)
    if isinstance(samples, bool) or not isinstance(samples, int):
        raise CaseError(f"trajectory.samples: must be an integer, got {type_name(samples)}")
    if samples < 2:
        raise CaseError(f"trajectory.samples: must be >= 2, got {shown(samples)}")
    if samples > MAX_SAMPLES:
        raise CaseError(
            f"trajectory.samples: must be <= {MAX_SAMPLES:,} (about 150 MB of results per "
            f"million samples), got {shown(samples)}"
        )
    seg_tables = tables(raw["segments"], "trajectory.segments")
    if len(seg_tables) != n_segments:
        raise CaseError(
            f"trajectory.segments: need one per tail segment ({n_segments}), got {len(seg_tables)}"
        )
    n_points = len(durations) + 1
    waypoints = np.zeros((n_segments, n_points, 2))
    waypoint_keys = []
    for i, seg in enumerate(seg_tables):
        key = f"trajectory.segments[{i}]"
        if "beta" in seg and "curvature" in seg:
            raise CaseError(
                f"{key}: give either beta (with gamma) or curvature (with plane), not both"
            )
        if "curvature" in seg:
            check_keys(seg, key, {"curvature"}, {"plane"})
            k = np.array(_points(seg["curvature"], f"{key}.curvature", n_points))
            plane = seg.get("plane", 0.0)
            if isinstance(plane, list):
                phi = np.array(_points(plane, f"{key}.plane", n_points))
            else:
                phi = np.full(n_points, number(plane, f"{key}.plane"))
            if np.any(k < 0):
                raise CaseError(
                    f"{key}.curvature: bending magnitudes must be >= 0 (use plane to turn)"
                )
            waypoints[i, :, 0] = k * np.cos(phi)
            waypoints[i, :, 1] = k * np.sin(phi)
            waypoint_keys.append(f"{key}.curvature")
        else:
            check_keys(seg, key, {"beta"}, {"gamma"})
            waypoints[i, :, 0] = _points(seg["beta"], f"{key}.beta", n_points)
            if "gamma" in seg:
                waypoints[i, :, 1] = _points(seg["gamma"], f"{key}.gamma", n_points)
            waypoint_keys.append(f"{key}.beta")
    return tuple(durations), waypoints, waypoint_keys, samples


def _points(value: Any, key: str, n_points: int) -> list[float]:
    values = numbers(value, key)
    if len(values) != n_points:
        raise CaseError(
            f"{key}: need one value per span boundary ({n_points} for {n_points - 1} spans), "
            f"got {len(values)}"
        )
    return values


def parse_case(raw: Mapping[str, Any], *, default_name: str = "case") -> Case:
    """Build a :class:`Case` from a parsed TOML table.

    Parameters
    ----------
    raw : mapping
        The table, shaped as documented in ``docs/case-format.md``.
    default_name : str
        Name used when the table has no ``name``.

    Raises
    ------
    CaseError
        Naming the offending key and the rule it breaks.
    """
    return parse_case_estimated(raw, default_name=default_name)[0]


def parse_case_estimated(
    raw: Mapping[str, Any], *, default_name: str = "case"
) -> tuple[Case, Kinematics]:
    """:func:`parse_case`, and the load estimate of the case (:mod:`tailload.cases.limits`)."""
    raw = dict(table(dict(raw), "case"))
    # the actuated-tail tables (docs/actuation.md) are checked here and used elsewhere
    from tailload.cases.actuated_tables import ACTUATED_TABLES, validate_tables

    validate_tables({name: raw.pop(name) for name in ACTUATED_TABLES if name in raw})
    # so is the robot table (docs/robot.md), without reading the files it names
    if "robot" in raw:
        from tailload.cases.robot_tables import validate_robot_table

        validate_robot_table(raw.pop("robot"))
    check_keys(raw, "", {"trajectory"}, {"name", "tail"})
    name = check_name(raw.get("name", default_name), "name")
    if "tail" not in raw:
        raise CaseError(
            "tail.segments: required key is missing (a tail needs at least one segment)"
        )
    segments, bodies, settings = _parse_tail(table(raw["tail"], "tail"))
    durations, waypoints, waypoint_keys, samples = _parse_trajectory(
        table(raw["trajectory"], "trajectory"), len(segments)
    )
    # the load estimate before any object computes with the values (docs/guarantees.md)
    kinematics = check_case_estimate(
        lengths=[seg.length for seg in segments],
        masses=[seg.mass for seg in segments],
        densities=[seg.density for seg in segments],
        body_masses=[body.mass for body in bodies],
        body_inertias=[body.inertia for body in bodies],
        gravity=settings.get("gravity", _TAIL_DEFAULTS["gravity"]),
        radius=settings.get("radius", _TAIL_DEFAULTS["radius"]),
        durations=durations,
        waypoints=waypoints,
        waypoint_keys=waypoint_keys,
    )
    check_resolution(
        [seg.length for seg in segments], settings.get("blend", _TAIL_DEFAULTS["blend"])
    )
    tail = build("tail", Tail, segments=tuple(segments), bodies=tuple(bodies), **settings)
    trajectory = build("trajectory", WaypointTrajectory, durations=durations, waypoints=waypoints)
    check_bend_angles_named(tail, trajectory)
    case = build("", Case, tail=tail, trajectory=trajectory, samples=samples, name=name)
    return case, kinematics


def check_bend_angles_named(tail: Tail, trajectory: WaypointTrajectory) -> None:
    """The engine's bend-angle limit, as a CaseError naming the trajectory segment."""
    try:
        check_bend_angles(tail, trajectory.max_curvature())
    except ValueError as exc:
        raise CaseError(str(exc)) from None


def read_case_table(path: str | Path, what: str = "case file") -> dict[str, Any]:
    """Read a TOML file into a table, with a :class:`CaseError` naming the problem.

    The limits of :func:`tailload.cases.fields.read_toml` apply: a regular file of at most
    10 MB, UTF-8 (with or without a byte-order mark), nested at most 32 levels.
    """
    return read_toml(path, what)


def load_case(path: str | Path) -> Case:
    """Read and validate a case file.

    Parameters
    ----------
    path : str or Path
        A TOML case file.

    Returns
    -------
    Case
        Named after the file's ``name`` key, or its stem.

    Raises
    ------
    CaseError
        Missing or unreadable file, invalid TOML, or any broken rule, naming the key.
    """
    p = Path(path)
    raw = read_case_table(p)
    try:
        return parse_case(raw, default_name=p.stem)
    except CaseError as exc:
        raise CaseError(f"{shown_key(p.name)}: {exc}") from None


def case_table(case: Case) -> dict[str, Any]:
    """The TOML table of a case (inverse of :func:`parse_case`), beta/gamma form."""
    tail = case.tail
    table: dict[str, Any] = {
        "name": case.name,
        "tail": {
            "gravity": tail.gravity,
            "radius": tail.radius,
            "blend": tail.blend,
            "segments": [
                {"length": s.length, "mass": s.mass, "density": list(s.density)}
                for s in tail.segments
            ],
        },
        "trajectory": {
            "durations": list(case.trajectory.durations),
            "samples": case.samples,
            "segments": [
                {"beta": wp[:, 0].tolist(), "gamma": wp[:, 1].tolist()}
                for wp in case.trajectory.waypoints
            ],
        },
    }
    if tail.bodies:
        table["tail"]["bodies"] = [
            {"s": b.s, "mass": b.mass, "inertia": list(b.inertia)} for b in tail.bodies
        ]
    return table


def dump_toml(table: Mapping[str, Any]) -> str:
    """Write a case table as TOML text (the subset the case format uses)."""
    lines: list[str] = []

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v) if isinstance(v, int) else repr(float(v))
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        raise TypeError(f"cannot write {type(v).__name__} to TOML")

    def emit(tbl: Mapping[str, Any], prefix: str) -> None:
        scalars = {k: v for k, v in tbl.items() if not isinstance(v, dict) and not _is_aot(v)}
        for k, v in scalars.items():
            lines.append(f"{k} = {value(v)}")
        for k, v in tbl.items():
            name = f"{prefix}.{k}" if prefix else k
            if isinstance(v, dict):
                lines.append("")
                lines.append(f"[{name}]")
                emit(v, name)
            elif _is_aot(v):
                for item in v:
                    lines.append("")
                    lines.append(f"[[{name}]]")
                    emit(item, name)

    emit(table, "")
    return "\n".join(lines).strip() + "\n"


def _is_aot(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)
