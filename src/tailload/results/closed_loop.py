"""``tailload simulate`` and closing the paper's loop.

The paper prescribes the tail's motion and computes the loading; it ends by
asking for a model "that accounts for the specific actuation mechanism used,
with inputs specifying cable or rod displacements" (Rone & Ben-Tzvi 2014,
"Trajectory - Inertial effects"). This module closes that loop:

1. the required actuation of the prescribed motion (``tailload.actuated.actuation``),
2. fed open-loop to the forward Cosserat model (``tailload.actuated.rod``) as servo
   displacements (position control) or forces,
3. compared with the prescribed motion and its base loading
   (``tailload.base_loading``).

:func:`close_loop` returns both sides; :func:`plot_closed_loop` draws them
(tip path, f_x, f_z, m_y); :func:`closed_loop_dataset` is the NetCDF layout that
``tailload simulate`` writes. :func:`paper_actuated_case` builds the paper's
two-segment tail (Table 1) with a mode of Table 2 on a stated core and layout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from tailload.actuated.actuation import RequiredActuation, required_actuation
from tailload.actuated.rod import DynamicSolution, RodModel, time_grid
from tailload.cases.actuated_case import ActuatedCase, SimulationSettings

if TYPE_CHECKING:
    import xarray

__all__ = [
    "ClosedLoop",
    "close_loop",
    "closed_loop_dataset",
    "closed_loop_netcdf",
    "closed_loop_variables",
    "forward_table",
    "read_inputs",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class ClosedLoop:
    """Prescribed motion versus the forward model driven by its required actuation.

    Attributes
    ----------
    actuated : ActuatedCase
        The case.
    control : str
        ``"position"`` or ``"force"``.
    required : RequiredActuation
        Required actuation on the simulation's time steps.
    forward : DynamicSolution
        The forward simulation (time steps ``time``).
    prescribed_base_force, prescribed_base_moment : ndarray, shape (n_t, 3)
        ``tailload.base_loading`` of the prescribed motion [N], [N m], base frame.
    prescribed_base_force_gravity, prescribed_base_moment_gravity : ndarray, shape (n_t, 3)
        Its gravitational part (Eq. 4) [N], [N m].
    prescribed_base_force_inertia, prescribed_base_moment_inertia : ndarray, shape (n_t, 3)
        Its inertial part (Eq. 5) [N], [N m].
    prescribed_tip : ndarray, shape (n_t, 3)
        Prescribed tip path [m], base frame.
    """

    actuated: ActuatedCase
    control: str
    required: RequiredActuation
    forward: DynamicSolution
    prescribed_base_force: Array
    prescribed_base_moment: Array
    prescribed_tip: Array
    prescribed_base_force_gravity: Array
    prescribed_base_moment_gravity: Array
    prescribed_base_force_inertia: Array
    prescribed_base_moment_inertia: Array

    @property
    def time(self) -> Array:
        """Times [s], shape (n_t,)."""
        return self.forward.time

    def summary(self) -> dict[str, float]:
        """RMS and peak differences forward - prescribed: tip [m], force [N], moment [N m]."""
        tip = np.linalg.norm(self.forward.tip_position - self.prescribed_tip, axis=1)
        df = np.linalg.norm(self.forward.base_force - self.prescribed_base_force, axis=1)
        dm = np.linalg.norm(self.forward.base_moment - self.prescribed_base_moment, axis=1)
        return {
            "tip_rms": float(np.sqrt(np.mean(tip**2))),
            "tip_max": float(tip.max()),
            "force_rms": float(np.sqrt(np.mean(df**2))),
            "force_max": float(df.max()),
            "moment_rms": float(np.sqrt(np.mean(dm**2))),
            "moment_max": float(dm.max()),
        }


def close_loop(
    actuated: ActuatedCase,
    *,
    settings: SimulationSettings | None = None,
    inputs: tuple[Array, Array] | None = None,
    progress: Any = None,
) -> ClosedLoop:
    """Drive the forward model with the required actuation of the prescribed motion.

    Parameters
    ----------
    actuated : ActuatedCase
        Tail, prescribed trajectory, material, actuation, servo.
    settings : SimulationSettings, optional
        Nodes, time step, alpha, control; default ``actuated.simulation``.
    inputs : (ndarray, ndarray), optional
        Times ``(n,)`` [s] and actuator displacements [m] (position control) or
        forces [N] (force control) ``(n, n_a)`` to drive the model with instead of
        the required actuation (linear in between, held after the last time).
    progress : callable, optional
        ``progress(step, steps)`` during the simulation.

    Returns
    -------
    ClosedLoop
        The forward run (from static rest at the trajectory's start) beside the
        prescribed loading and tip path on the same time steps.

    Raises
    ------
    ValueError
        ``simulation.time_step`` that does not fit the trajectory (see
        :func:`tailload.actuated.rod.time_grid`) or whose results would not fit in memory;
        ``inputs`` of the wrong shape, or whose times are not finite and strictly
        increasing.
    tailload.actuated.rod.ConvergenceError
        When the forward model finds no solution of a step.
    """
    from tailload import base_loading, compute_kinematics

    settings = settings or actuated.simulation
    case = actuated.case
    tail, traj = case.tail, case.trajectory
    t = time_grid(traj.duration, settings.time_step, key="simulation.time_step")
    req = required_actuation(
        tail,
        traj,
        t,
        material=actuated.material,
        actuation=actuated.actuation,
        servo=actuated.servo,
    )
    rod = RodModel(
        tail=tail, material=actuated.material, actuation=actuated.actuation, nodes=settings.nodes
    )
    _check_memory(rod, t.size - 1)
    t_in, table = (t, req.displacement if settings.control == "position" else req.force)
    if inputs is not None:
        t_in, table = np.asarray(inputs[0], dtype=float), np.asarray(inputs[1], dtype=float)
        if table.shape != (t_in.size, rod.n_actuators):
            raise ValueError(
                f"inputs: need values of shape ({t_in.size}, {rod.n_actuators}), got {table.shape}"
            )
        if t_in.ndim != 1 or t_in.size < 2 or not np.all(np.isfinite(t_in)):
            raise ValueError("inputs: the times must be a finite one-dimensional array (>= 2)")
        if not np.all(np.diff(t_in) > 0):
            raise ValueError("inputs: the times must be strictly increasing")

    rows = {v: j for j, v in enumerate(t_in.tolist())}  # the table's times (increasing)

    def drive(tt: float) -> Array:
        j = rows.get(tt)
        if j is not None:  # a time of the table: its row, as np.interp gives it
            return table[j].copy()
        return np.array([np.interp(tt, t_in, table[:, k]) for k in range(table.shape[1])])

    position = settings.control == "position"
    forward = rod.simulate(
        duration=float(t[-1]),
        time_step=settings.time_step,
        alpha=settings.alpha,
        progress=progress,
        displacements=drive if position else None,
        forces=None if position else drive,
    )
    n = forward.time.size
    base = base_loading(tail, traj, forward.time)
    tip = compute_kinematics(tail, traj, forward.time, [tail.length]).position[:, 0]
    return ClosedLoop(
        actuated=actuated,
        control=settings.control,
        required=_take(req, n),
        forward=forward,
        prescribed_base_force=base.total.force,
        prescribed_base_moment=base.total.moment,
        prescribed_tip=tip,
        prescribed_base_force_gravity=base.gravity.force,
        prescribed_base_moment_gravity=base.gravity.moment,
        prescribed_base_force_inertia=base.inertia.force,
        prescribed_base_moment_inertia=base.inertia.moment,
    )


def _check_memory(rod: RodModel, steps: int) -> None:
    """Refuse a run whose stored results would exceed this machine's memory."""
    import os

    n_nodes = rod.s.size
    n_e = rod.point_s.size  # four evaluation points per interval
    # per step: position, velocity, rotation (9), angular velocity, n, m and their
    # gravity parts (node arrays), four evaluation-point arrays, two actuator arrays
    per_step = 8 * (n_nodes * (3 * 7 + 9) + 4 * 3 * n_e + 2 * rod.n_actuators)
    need = per_step * (steps + 1)
    try:
        have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return
    if need > 0.5 * have:
        raise ValueError(
            f"simulation.time_step: {steps:,} steps of a {n_nodes}-node rod need about "
            f"{need / 1e9:.3g} GB for the results, more than half this machine's memory "
            f"({have / 1e9:.3g} GB); use a larger simulation.time_step or fewer simulation.nodes"
        )


def _take(req: RequiredActuation, n: int) -> RequiredActuation:
    from dataclasses import replace

    return replace(
        req,
        time=req.time[:n],
        force=req.force[:n],
        displacement=req.displacement[:n],
        stretch=req.stretch[:n],
        servo_angle=req.servo_angle[:n],
        servo_torque=req.servo_torque[:n],
        servo_speed=req.servo_speed[:n],
        residual=req.residual[:n],
        core_strain=req.core_strain[:n],
        torque_ok=req.torque_ok[:n],
        angle_ok=req.angle_ok[:n],
        speed_ok=req.speed_ok[:n],
        envelope=req.envelope[:n],
        envelope_ok=req.envelope_ok[:n],
        strain_ok=req.strain_ok[:n],
        feasible=req.feasible[:n],
    )


def forward_table(result: ClosedLoop) -> Array:
    """The forward base series in the order of ``tailload.results.solution.CSV_COLUMNS``, (n_t, 19).

    ``t``, the total base force and moment, their gravitational part (the weight of
    the forward shape) and their inertial part (total minus gravity); N, N m, s.
    """
    fw = result.forward
    return np.column_stack(
        [
            fw.time,
            fw.base_force,
            fw.base_moment,
            fw.base_force_gravity,
            fw.base_moment_gravity,
            fw.base_force_inertia,
            fw.base_moment_inertia,
        ]
    )


def closed_loop_dataset(result: ClosedLoop) -> xarray.Dataset:
    """The NetCDF layout of ``tailload simulate``: that of ``tailload run`` plus more.

    Dimensions ``time``, ``s`` (node arc length), ``component`` (x, y, z) and
    ``actuator``. As in ``tailload run`` (``tailload.results.solution.Solution.to_dataset``),
    for the forward model: ``base_force``, ``base_moment`` and their parts
    ``base_force_gravity``, ``base_moment_gravity`` (the weight of the forward
    shape, ``tailload.actuated.rod.RodModel.weight``), ``base_force_inertia``,
    ``base_moment_inertia`` (total minus gravity), all (time, component), the wrench
    the tail exerts on the robot, base frame; the 18 series of the CSV
    (``fx`` ... ``mz_inr``, (time,)); ``internal_force``, ``internal_moment`` and
    their ``_gravity`` and ``_inertia`` parts (time, s, component). The prescribed
    motion's (``tailload.base_loading``): ``prescribed_base_force``,
    ``prescribed_base_moment`` and their ``_gravity`` and ``_inertia`` parts. Further:
    ``position`` (time, s, component), ``tip_position`` and
    ``prescribed_tip_position`` (time, component); ``actuator_force``,
    ``actuator_displacement`` (time, actuator, forward run) and
    ``required_actuator_force``, ``required_actuator_displacement``,
    ``servo_torque``, ``servo_angle``, ``servo_speed``, ``required_actuator_stretch``
    (required actuation), ``feasible``, ``core_strain``, ``strain_ok`` (time); the
    attributes ``core_strain_peak``, ``core_strain_limit`` (when the material has one)
    and ``limits_exceeded`` (the limits broken: ``none``, or some of ``core strain``,
    ``servo torque``, ``servo angle``, ``servo speed``, ``servo torque-speed line``).
    """
    import xarray as xr

    coords, data, attrs = closed_loop_variables(result)
    ds = xr.Dataset(data_vars=data, coords=coords)
    ds.attrs.update(attrs)
    return ds


def closed_loop_variables(
    result: ClosedLoop,
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """The content of :func:`closed_loop_dataset` without xarray: its coordinates and
    data variables, each ``name: (dims, values, attrs)``, and its attributes."""
    import tailload
    from tailload.results.solution import csv_series_variables, wrench_variables

    fw = result.forward
    req = result.required
    comp = ("time", "component")
    field3 = ("time", "s", "component")
    coords = {
        "time": ("time", fw.time, {"units": "s", "long_name": "time"}),
        "s": ("s", fw.s, {"units": "m", "long_name": "arc length of the rod nodes (reference)"}),
        "component": ("component", np.array(["x", "y", "z"]), {"long_name": "base-frame axis"}),
        "actuator": ("actuator", np.array(req.actuators.names), {"long_name": "actuator"}),
    }
    what = {
        "": "total",
        "_gravity": "gravitational part (weight of the forward shape)",
        "_inertia": "inertial part (total - gravitational)",
    }
    on_robot = "the tail exerts on the robot (forward model)"
    data: dict[str, Any] = {}
    base = {
        "": (fw.base_force, fw.base_moment),
        "_gravity": (fw.base_force_gravity, fw.base_moment_gravity),
        "_inertia": (fw.base_force_inertia, fw.base_moment_inertia),
    }
    data.update(
        wrench_variables(
            "base_",
            comp,
            base,
            what,
            force_name=f"force {on_robot}, {{part}}",
            moment_name=f"moment about the base point {on_robot}, {{part}}",
        )
    )
    internal = {
        "": (fw.internal_force, fw.internal_moment),
        "_gravity": (fw.internal_force_gravity, fw.internal_moment_gravity),
        "_inertia": (fw.internal_force_inertia, fw.internal_moment_inertia),
    }
    data.update(
        wrench_variables(
            "internal_",
            field3,
            internal,
            what,
            force_name="internal force n(s, t), proximal side, {part}",
            moment_name="internal moment m(s, t), proximal side, {part}",
        )
    )
    data.update(csv_series_variables(forward_table(result), " (forward model)"))
    prescribed = {
        "": (result.prescribed_base_force, result.prescribed_base_moment),
        "_gravity": (result.prescribed_base_force_gravity, result.prescribed_base_moment_gravity),
        "_inertia": (result.prescribed_base_force_inertia, result.prescribed_base_moment_inertia),
    }
    data.update(
        wrench_variables(
            "prescribed_base_",
            comp,
            prescribed,
            {
                "": "total",
                "_gravity": "gravitational part (Eq. 4)",
                "_inertia": "inertial part (Eq. 5)",
            },
            force_name="base force of the prescribed motion, {part}",
            moment_name="base moment of the prescribed motion, {part}",
        )
    )
    data.update(
        {
            "position": (field3, fw.position, {"units": "m", "long_name": "centre line p(s, t)"}),
            "tip_position": (comp, fw.tip_position, {"units": "m", "long_name": "tip path"}),
            "prescribed_tip_position": (
                comp,
                result.prescribed_tip,
                {"units": "m", "long_name": "prescribed tip path"},
            ),
            "actuator_force": (
                ("time", "actuator"),
                fw.actuator_force,
                {"units": "N", "long_name": "actuator tension in the forward run"},
            ),
            "actuator_displacement": (
                ("time", "actuator"),
                fw.actuator_displacement,
                {
                    "units": "m",
                    "long_name": "actuator displacement in the forward run (pulled > 0)",
                },
            ),
            "required_actuator_force": (
                ("time", "actuator"),
                req.force,
                {"units": "N", "long_name": "required actuator tension"},
            ),
            "required_actuator_displacement": (
                ("time", "actuator"),
                req.displacement,
                {"units": "m", "long_name": "required actuator displacement"},
            ),
            "servo_torque": (
                ("time", "actuator"),
                req.servo_torque,
                {"units": "N m", "long_name": "required servo torque"},
            ),
            "servo_angle": (
                ("time", "actuator"),
                req.servo_angle,
                {"units": "rad", "long_name": "required servo angle"},
            ),
            "feasible": (
                ("time",),
                req.feasible.astype(np.int8),
                {
                    "long_name": "1 where the required actuation is within the servo limits "
                    "and the core within its strain limit"
                },
            ),
            "required_actuator_stretch": (
                ("time", "actuator"),
                req.stretch,
                {"units": "m", "long_name": "required actuator stretch, force / stiffness"},
            ),
            "servo_speed": (
                ("time", "actuator"),
                req.servo_speed,
                {"units": "rad/s", "long_name": "required servo speed"},
            ),
            "core_strain": (
                ("time",),
                req.core_strain,
                {
                    "units": "1",
                    "long_name": "peak core strain of the prescribed motion, "
                    "|kappa| r_core + |axial strain|",
                },
            ),
            "strain_ok": (
                ("time",),
                req.strain_ok.astype(np.int8),
                {"long_name": "1 where the core strain is within the material's limit"},
            ),
        }
    )
    settings = result.actuated.simulation
    attrs: dict[str, Any] = {}
    attrs.update(
        {
            "title": f"tailload forward simulation of case {result.actuated.case.name}",
            "case": result.actuated.case.name,
            "frame": "base frame B: x up (gravity along -x), straight tail along +z",
            "control": result.control,
            "time_step": settings.time_step,
            "alpha": settings.alpha,
            "source": f"tailload {tailload.__version__}",
            "references": "Rone & Ben-Tzvi, DETC2014-34678; Rucker & Webster, IEEE T-RO 27(6) 2011; "
            "Till, Aloi & Rucker, IJRR 38(6) 2019",
        }
    )
    peak = float(np.max(req.core_strain)) if req.core_strain.size else 0.0
    attrs["core_strain_peak"] = peak
    if math.isfinite(req.strain_limit):
        attrs["core_strain_limit"] = req.strain_limit
    attrs["limits_exceeded"] = ", ".join(req.limits_exceeded()) or "none"
    return coords, data, attrs


def closed_loop_netcdf(result: ClosedLoop) -> memoryview:
    """The NetCDF file of :func:`closed_loop_dataset`, made in memory.

    With h5netcdf installed (NetCDF-4) the file is the one
    ``closed_loop_dataset(result).to_netcdf(engine="h5netcdf")`` gives, made by
    :func:`tailload.results.netcdf4_writer.arrays_bytes` with h5py alone: no xarray, and
    without h5netcdf's Python layer (about 8 ms per variable here, 0.45 s for the 58 of
    this file); ``tests/test_netcdf4_writer.py`` compares the two files object by object.
    Otherwise (or should that writer refuse them) :func:`tailload.results.files.dataset_bytes`
    of the dataset (scipy's NetCDF-3 without h5netcdf); both through
    :func:`tailload.results.files.variables_bytes`. Signals are deferred while the file is
    made.
    """
    from tailload.results.files import plain_variables, variables_bytes

    coords, data, attrs = closed_loop_variables(result)
    return variables_bytes(
        plain_variables(data, coords), attrs, lambda: closed_loop_dataset(result)
    )


def read_inputs(path: str | Path, names: tuple[str, ...], control: str) -> tuple[Array, Array]:
    """Actuator inputs from a CSV with a header: ``t`` and, per actuator ``name``,
    ``displacement_<name>`` [m] (position control) or ``force_<name>`` [N] (force
    control); the CSV of ``tailload actuation`` qualifies.

    Returns
    -------
    (ndarray, ndarray)
        Times ``(n,)`` [s], strictly increasing, and values ``(n, n_a)``.
    """
    p = Path(path)
    try:
        lines = [line for line in p.read_text().splitlines() if line.strip()]
    except FileNotFoundError:
        raise ValueError(f"--inputs: {p}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"--inputs: {p}: cannot read ({exc})") from None
    if not lines:
        raise ValueError(f"--inputs: {p.name}: empty file (need a header and >= 2 rows)")
    header = [c.strip() for c in lines[0].split(",")]
    if len(lines) < 3:
        raise ValueError(
            f"--inputs: {p.name}: need a header and >= 2 data rows, got {len(lines) - 1} rows"
        )
    try:
        data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    except ValueError as exc:
        raise ValueError(f"--inputs: {p.name}: not a numeric CSV ({exc})") from None
    prefix = "displacement_" if control == "position" else "force_"
    wanted = ["t"] + [prefix + name for name in names]
    missing = [c for c in wanted if c not in header]
    if missing:
        raise ValueError(
            f"--inputs: {p.name}: missing columns {', '.join(missing)} ({control} control)"
        )
    if data.shape[1] != len(header):
        raise ValueError(f"--inputs: {p.name}: rows must have {len(header)} values")
    cols = [header.index(c) for c in wanted]
    table = data[:, cols]
    if not np.all(np.isfinite(table)):
        raise ValueError(f"--inputs: {p.name}: values must be finite")
    t = table[:, 0]
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError(f"--inputs: {p.name}: t must be strictly increasing (>= 2 rows)")
    if control == "force" and np.any(table[:, 1:] < 0):
        cables = [i for i, name in enumerate(names) if "cable" in name]
        if np.any(table[:, 1:][:, cables] < 0):
            raise ValueError(f"--inputs: {p.name}: cables cannot push (force >= 0)")
    return t, table[:, 1:]


def _csv_columns() -> list[str]:
    from tailload.results.solution import CSV_COLUMNS

    prescribed = [f"{c}_prescribed" for c in CSV_COLUMNS[1:7]]
    return list(CSV_COLUMNS) + prescribed + ["tip_x", "tip_y", "tip_z"]


#: CSV columns of ``tailload simulate --out X.csv``: those of ``tailload run``
#: (``tailload.results.solution.CSV_COLUMNS``, the forward model's series), then the
#: prescribed motion's total base wrench and the forward tip path.
SIMULATE_CSV_COLUMNS = _csv_columns()
