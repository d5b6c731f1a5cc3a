"""``tailload simulate``: convergence errors, time grid, run's layout, --inputs."""

from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from tailload import Body, Segment, Tail
from tailload.actuated.actuation import Actuation, SegmentActuation
from tailload.actuated.material import Material
from tailload.actuated.rod import MAX_STEPS, ConvergenceError, RodModel, time_grid
from tailload.cli import main_cli
from tailload.results.solution import CSV_COLUMNS

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "actuated_m1.toml"
STEEL = dict(youngs_modulus=200e9, poisson_ratio=0.3)
ONE_CABLE = Actuation(segments=(SegmentActuation(kind="cable", count=3, radius=0.008),))


def _case(tmp_path, *, material=None, durations=(0.4, 0.4), **simulation):
    from tailload.cases.tail_case import dump_toml, read_case_table

    raw = read_case_table(EXAMPLE)
    raw["trajectory"]["durations"] = list(durations)
    raw["simulation"].update({"nodes": 21, "time_step": 0.01, **simulation})
    raw["material"].update(material or {})
    path = tmp_path / "case.toml"
    path.write_text(dump_toml(raw))
    return path


# -- 1. non-convergence is a ConvergenceError, one line, no output ------------------------
def test_convergence_error_is_a_runtime_error_and_exported():
    import tailload.actuated.rod

    assert issubclass(ConvergenceError, RuntimeError)
    assert "ConvergenceError" in tailload.actuated.rod.__all__


def test_too_soft_core_raises_convergence_error_in_statics():
    # A 2.25 kg, 0.5 m tail on a 2 mm core of E = 1 MPa (EI = 1.3e-11 N m^2) cannot
    # hold its own weight: the statics must say so instead of returning a bad state.
    tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    rod = RodModel(tail=tail, material=Material(youngs_modulus=1e6, core_radius=0.002), nodes=21)
    with pytest.raises(ConvergenceError, match=r"t = 0 s.*residual.*material\.youngs_modulus"):
        rod.statics()


def test_dynamics_non_convergence_names_time_and_remedies():
    # No Newton iteration allowed: the first step after a large tension jump cannot
    # converge, and the error names the step's time and what to try.
    mat = Material(core_radius=0.0025, **STEEL)
    tail = Tail(segments=(Segment(length=0.5, mass=2.25),), gravity=9.81, radius=0.0025)
    rod = RodModel(tail=tail, material=mat, actuation=ONE_CABLE, nodes=11)
    with pytest.raises(ConvergenceError) as info:
        rod.simulate(
            duration=0.02,
            time_step=0.01,
            forces=lambda t: np.array([50.0 * (t > 0), 0.0, 0.0]),
            max_iterations=0,
        )
    message = str(info.value)
    assert "t = 0.01 s" in message and "residual" in message
    for hint in ("material.youngs_modulus", "simulation.time_step", "simulation.nodes", "alpha"):
        assert hint in message


def test_simulate_command_soft_core_one_line_error_and_no_output(tmp_path, capsys):
    case = _case(tmp_path, material={"youngs_modulus": 1e6})
    out = tmp_path / "s.nc"
    assert main_cli(["simulate", str(case), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("tailload: error: rod:") and "did not converge" in err
    assert "Traceback" not in err and len(err.splitlines()) == 1
    assert not out.exists() and list(tmp_path.glob("s.nc*")) == []


@pytest.mark.parametrize("start", ["zero", "required"])
def test_simulate_command_inputs_beyond_the_core_one_line_error(tmp_path, capsys, start):
    # Servo displacements ramping by 1 m (the tail is 0.5 m long) cannot be followed:
    # from zero (the reviewer's repro) and from the required actuation's start.
    from tailload.actuated.actuation import required_actuation
    from tailload.cases.actuated_case import load_actuated_case

    case = _case(tmp_path)
    actuated = load_actuated_case(case)
    req = required_actuation(
        actuated.case.tail,
        actuated.case.trajectory,
        np.array([0.0]),
        material=actuated.material,
        actuation=actuated.actuation,
        servo=actuated.servo,
    )
    d0 = np.zeros(req.force.shape[1]) if start == "zero" else req.displacement[0]
    inputs = tmp_path / "big.csv"
    inputs.write_text(
        "t," + ",".join(f"displacement_{n}" for n in req.actuators.names) + "\n"
        "0," + ",".join(repr(float(v)) for v in d0) + "\n"
        "0.8," + ",".join(repr(float(v) + 1.0) for v in d0) + "\n"
    )
    out = tmp_path / "big.nc"
    assert main_cli(["simulate", str(case), "--out", str(out), "--inputs", str(inputs)]) == 1
    err = capsys.readouterr().err.strip()
    assert "did not converge" in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


# -- 3. the time grid ----------------------------------------------------------------------
def test_time_grid_ends_at_the_duration():
    t = time_grid(5.0, 0.005)
    assert t.size == 1001 and t[0] == 0.0 and t[-1] == 5.0
    np.testing.assert_allclose(np.diff(t), 0.005, rtol=1e-9)
    assert time_grid(0.3, 0.1)[-1] == 0.3  # 0.3 / 0.1 = 2.9999999999999996
    assert time_grid(5.0, 5.0).tolist() == [0.0, 5.0]


@pytest.mark.parametrize(
    ("time_step", "match"),
    [
        (10.0, r"simulation\.time_step: must be <= the duration \(5 s\)"),
        (3.0, r"simulation\.time_step: the duration \(5 s\) must be a whole number of steps"),
        (1e-12, r"simulation\.time_step: .* more than 10,000,000"),
    ],
)
def test_case_time_step_must_fit_the_trajectory(tmp_path, time_step, match):
    from tailload.cases.actuated_case import load_actuated_case
    from tailload.cases.tail_case import CaseError

    text = EXAMPLE.read_text().replace("time_step = 0.005 ", f"time_step = {time_step!r} ")
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(CaseError, match=match):
        load_actuated_case(path)


def test_simulate_command_time_step_errors_name_the_key(tmp_path, capsys):
    case = _case(tmp_path)  # 0.8 s
    out = tmp_path / "x.nc"
    for step in ("3.0", "0.3", "1e-12"):
        assert main_cli(["simulate", str(case), "--out", str(out), "--time-step", step]) == 2
        err = capsys.readouterr().err
        assert "simulation.time_step" in err and "--time-step" in err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    assert MAX_STEPS == 10_000_000


def test_rod_simulate_rejects_a_step_that_does_not_fit():
    tail = Tail.uniform(length=0.5, mass=2.25, segments=1)
    rod = RodModel(tail=tail, material=Material(core_radius=0.0025, **STEEL), nodes=5)
    with pytest.raises(ValueError, match="time_step: must be <= the duration"):
        rod.simulate(duration=1.0, time_step=2.0)
    with pytest.raises(ValueError, match="whole number of steps"):
        rod.simulate(duration=1.0, time_step=0.3)


def test_reading_an_actuated_case_loads_no_compiled_model():
    """The time-scheme bounds live below numba: parsing and checking a case (its alpha,
    its time step against the trajectory) imports neither numba nor the rod model."""
    import subprocess
    import sys

    import tailload.actuated.rod as rod
    import tailload.actuated.time_scheme as scheme

    for name in ("ALPHA_MIN", "MAX_STEPS", "TRAPEZOIDAL_REFUSED", "time_grid", "time_steps"):
        assert getattr(rod, name) is getattr(scheme, name)  # one definition, re-exported
    code = (
        "import sys; import tailload.cases; "
        "from tailload.cases.actuated_case import load_actuated_case; "
        f"c = load_actuated_case({str(EXAMPLE)!r}); assert c.simulation.alpha == -0.2; "
        "print(sorted(m for m in sys.modules if m == 'numba' or m.startswith('tailload.actuated.rod')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("suffix", [".csv", ".nc"])
def test_simulate_command_loads_only_what_its_output_needs(tmp_path, suffix):
    """The command as its own process: neither output loads xarray, matplotlib, dask or
    distributed (the NetCDF file is written with h5netcdf directly). The file is written
    either way."""
    import subprocess
    import sys

    case, out = _case(tmp_path), tmp_path / f"x{suffix}"
    code = f"""
import os, sys
names = ("xarray", "matplotlib", "dask", "distributed")
end = os._exit
def report(status):  # the command ends its own process: list the modules just before
    print(status, *[m for m in names if sys.modules.get(m) is not None], flush=True)
    end(status)
os._exit = report
sys.argv = ["tailload", "simulate", {str(case)!r}, "--out", {str(out)!r}]
from tailload.cli import main_cli
main_cli()
print("not reached")
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.split() == ["0"]
    assert out.stat().st_size > 0


# -- 4. --inputs ---------------------------------------------------------------------------
@pytest.mark.parametrize("text", ["", "\n\n", "t,displacement_s1_rod0\n", "t\n0\n"])
def test_empty_inputs_one_line_error_without_warning(tmp_path, capsys, text, recwarn):
    case = _case(tmp_path)
    bad = tmp_path / "empty.csv"
    bad.write_text(text)
    out = tmp_path / "x.nc"
    assert main_cli(["simulate", str(case), "--out", str(out), "--inputs", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("tailload: error: --inputs: empty.csv:") and len(err.splitlines()) == 1
    assert not [w for w in recwarn if issubclass(w.category, UserWarning)]
    assert not out.exists()


# -- 2. tailload run's layout, the weight of the forward shape -------------------------------
def test_weight_is_exact_for_the_statics_and_matches_an_independent_quadrature():
    # Static equilibrium: the base (and every internal) force is exactly the weight of
    # the distal part in the rod's mass discretisation, and the moment is that weight's
    # moment to second order in the node spacing. Independently: a cubic spline of the
    # shape integrated against the tail's density on a fine grid, plus the bodies.
    base = Tail.uniform(length=0.5, mass=2.25, segments=2)
    tail = Tail(
        segments=base.segments,
        radius=0.01,
        gravity=9.81,
        bodies=(
            Body(s=0.3, mass=0.2, inertia=(1e-4, 1e-4, 2e-4)),
            Body(s=0.5, mass=0.1, inertia=(1e-4, 1e-4, 2e-4)),
        ),
    )
    rod = RodModel(tail=tail, material=Material(youngs_modulus=2e10, core_radius=0.004), nodes=41)
    st = rod.statics().state  # tip sags about 0.1 m
    assert st.position[-1, 0] < -0.05
    f, m = rod.weight(st.position[None])
    np.testing.assert_allclose(f[0], st.internal_force, atol=1e-12 * tail.mass * tail.gravity)
    # measured 3.3e-6 (Simpson-lumped node masses; 2e-5 with the earlier trapezoid lumping)
    np.testing.assert_allclose(m[0], st.internal_moment, atol=1e-5 * abs(st.base_moment[1]))
    # independent quadrature of -int p x (rhoA g e_x) ds - sum_b p_b x (m_b g e_x)
    s_fine = np.linspace(0.0, tail.length, 20001)
    p_fine = CubicSpline(rod.s, st.position)(s_fine)
    rho = tail.linear_density(s_fine)
    g = tail.gravity
    dm = rho[:, None] * np.gradient(s_fine)[:, None]
    w_pts = np.concatenate([p_fine, CubicSpline(rod.s, st.position)([b.s for b in tail.bodies])])
    w_mass = np.concatenate([dm[:, 0], [b.mass for b in tail.bodies]])
    expected = np.cross(w_pts, -g * np.array([1.0, 0.0, 0.0])[None, :]) * w_mass[:, None]
    np.testing.assert_allclose(m[0, 0], expected.sum(axis=0), atol=1e-4 * abs(m[0, 0, 1]))
    assert tail.mass == pytest.approx(2.55)  # core and bodies
    assert f[0, 0, 0] == pytest.approx(-tail.mass * g, rel=1e-12)


@pytest.fixture(scope="module")
def slow_run(tmp_path_factory):
    # M1 out and back over 2 x 4 s (quasi-static for a tail whose first mode is ~10 Hz)
    tmp = tmp_path_factory.mktemp("slow")
    case = _case(tmp, durations=(4.0, 4.0), time_step=0.04)
    out = tmp / "slow.nc"
    assert main_cli(["simulate", str(case), "--out", str(out)]) == 0
    import xarray as xr

    with xr.open_dataset(out) as ds:
        return ds.load()


def test_simulate_netcdf_has_run_layout(slow_run):
    ds = slow_run
    for name in CSV_COLUMNS[1:]:
        assert ds[name].dims == ("time",)
        assert ds[name].attrs["units"] == ("N" if name.startswith("f") else "N m")
        assert ds[name].attrs["long_name"]
    for stem in ("base", "prescribed_base"):
        for kind, unit in (("force", "N"), ("moment", "N m")):
            for part in ("", "_gravity", "_inertia"):
                var = ds[f"{stem}_{kind}{part}"]
                assert var.dims == ("time", "component") and var.attrs["units"] == unit
    for kind in ("force", "moment"):
        for part in ("", "_gravity", "_inertia"):
            assert ds[f"internal_{kind}{part}"].dims == ("time", "s", "component")
    assert ds["time"].values[-1] == 8.0
    # the flat series are the (time, component) arrays
    for j, c in enumerate("xyz"):
        np.testing.assert_array_equal(ds[f"f{c}"], ds["base_force"][:, j])
        np.testing.assert_array_equal(ds[f"m{c}_grv"], ds["base_moment_gravity"][:, j])
        np.testing.assert_array_equal(ds[f"f{c}_inr"], ds["base_force_inertia"][:, j])


def test_total_is_gravity_plus_inertia(slow_run):
    ds = slow_run
    for prefix in ("base", "prescribed_base", "internal"):
        for kind in ("force", "moment"):
            total = ds[f"{prefix}_{kind}"].values
            parts = ds[f"{prefix}_{kind}_gravity"].values + ds[f"{prefix}_{kind}_inertia"].values
            np.testing.assert_allclose(parts, total, rtol=0, atol=1e-12 * np.abs(total).max())


def test_slow_ramp_gravity_part_matches_statics_and_prescribed(slow_run):
    ds = slow_run
    # Quasi-static: the base wrench is the weight of the forward shape, the inertial
    # part is small (the slow motion and the little vibration the servos excite:
    # measured 0.12 N of 22 N and 0.046 N m of 5.5 N m).
    weight = 2.25 * 9.81
    fg, mg = ds["base_force_gravity"].values, ds["base_moment_gravity"].values
    np.testing.assert_allclose(fg[:, 0], -weight, rtol=1e-12)
    assert np.abs(ds["base_force_inertia"].values).max() < 0.01 * weight
    assert np.abs(ds["base_moment_inertia"].values).max() < 0.01 * np.abs(mg).max()
    # and, as the forward shape follows the prescribed one to about 1 cm, its weight's
    # moment is the prescribed gravitational part (Eq. 4) to within that shape error
    # (1 cm on half the weight: up to 0.1 N m; measured 0.034 N m of 5.5 N m)
    pg = ds["prescribed_base_moment_gravity"].values
    assert np.abs(mg - pg).max() < 0.02 * np.abs(pg).max()
    np.testing.assert_allclose(ds["prescribed_base_force_gravity"][:, 0], -weight, rtol=1e-9)


def test_simulate_csv_uses_run_columns(tmp_path):
    from tailload.results.closed_loop import SIMULATE_CSV_COLUMNS

    case = _case(tmp_path, control="force")
    out = tmp_path / "sim.csv"
    assert main_cli(["simulate", str(case), "--out", str(out)]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header == SIMULATE_CSV_COLUMNS and header[:19] == CSV_COLUMNS
    assert header[19:] == [f"{c}_prescribed" for c in CSV_COLUMNS[1:7]] + [
        "tip_x",
        "tip_y",
        "tip_z",
    ]
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (81, 28)
    np.testing.assert_allclose(data[:, 1:7], data[:, 7:13] + data[:, 13:19], atol=1e-9)


def test_results_larger_than_memory_are_refused_naming_the_time_step(tmp_path, capsys, monkeypatch):
    # 81 steps of a 21-node rod store about 0.7 MB of results; on a "machine" of 1 MB
    # (half of it allowed) the run is refused before it starts.
    import os

    real = os.sysconf
    fake = {"SC_PAGE_SIZE": 4096, "SC_PHYS_PAGES": 256}
    monkeypatch.setattr(os, "sysconf", lambda name: fake.get(name) or real(name))
    out = tmp_path / "x.nc"
    assert main_cli(["simulate", str(_case(tmp_path)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "simulation.time_step" in err and "GB" in err and not out.exists()
