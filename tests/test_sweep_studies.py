"""The paper's one-factor studies (Rone & Ben-Tzvi, IDETC 2014, DETC2014-34678) run as sweeps
give the numbers of direct ``tailload.base_loading`` calls and the closed forms of docs/conventions.md."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from tailload import Segment, Tail, WaypointTrajectory, base_loading
from tailload.sweeps.design import generate_design, load_sweep, parse_sweep, validate_design
from tailload.sweeps.execution import run_design

SWEEPS = Path(__file__).resolve().parents[1] / "examples" / "sweeps"
G, M, L = 9.81, 2.25, 0.5  # Table 1
SPANS = [2.5, 2.5]


def run(sweep, tmp_path):
    design = generate_design(sweep)
    validate_design(design)
    return run_design(design, parts_dir=tmp_path / "parts", workers=1)


def gravity_my(tail, beta_mid):
    """Direct call: gravitational m_y series of the 2.5 s out / 2.5 s back motion."""
    traj = WaypointTrajectory.from_beta(durations=SPANS, beta=[[0.0, b, 0.0] for b in beta_mid])
    t = np.linspace(0.0, 5.0, 501)
    return base_loading(tail, traj, t).gravity.moment[:, 1]


def test_tail_length_study(tmp_path):
    # Fig. 12(a): bent to pi/(2L), the gravitational moment drops by 1 - 8/pi^2 = 18.94 % for
    # every L (the centre of mass moves from L/2 to 4L/pi^2), moments scale with L.
    ds = run(load_sweep(SWEEPS / "tail-length.toml"), tmp_path)
    lengths = ds["tail.segments.0.length"].values
    np.testing.assert_allclose(lengths, [0.3, 0.4, 0.5, 0.6, 0.7], rtol=1e-15)
    np.testing.assert_allclose(ds["my_grv_range_pct"], 100 * (1 - 8 / np.pi**2), rtol=1e-12)
    np.testing.assert_allclose(ds["my_grv_min"] / lengths, -M * G / 2, rtol=1e-13)
    for length in lengths:
        direct = gravity_my(Tail.uniform(length=length, mass=M), [np.pi / (2 * length)])
        sel = ds.sel({"tail.segments.0.length": length})
        assert float(sel["my_grv_min"]) == pytest.approx(direct.min(), rel=1e-14)
        assert float(sel["my_grv_max"]) == pytest.approx(direct.max(), rel=1e-14)
        assert float(sel["my_grv_range"]) == pytest.approx(np.ptp(direct), rel=1e-13)


def test_two_segment_length_study(tmp_path):
    # Fig. 12(b): L1 = 0.15..0.35, L2 = 0.5 - L1, to pi/(4 L1) and pi/(2 L2)
    ds = run(load_sweep(SWEEPS / "segment-length.toml"), tmp_path)
    for l1 in ds["tail.segments.0.length"].values:
        l2 = 0.5 - l1
        tail = Tail(
            segments=(
                Segment(length=l1, mass=M * l1 / 0.5),
                Segment(length=l2, mass=M - M * l1 / 0.5),
            )
        )
        direct = gravity_my(tail, [np.pi / (4 * l1), np.pi / (2 * l2)])
        sel = ds.sel({"tail.segments.0.length": l1})
        assert float(sel["my_grv_max"]) == pytest.approx(direct.max(), rel=1e-13)
        assert float(sel["my_grv_range_pct"]) == pytest.approx(
            100 * np.ptp(direct) / abs(direct[0]), rel=1e-12
        )
    # the straight tail is the same for every split: the initial moment is -M g L / 2
    np.testing.assert_allclose(ds["my_grv_min"], -M * G * L / 2, rtol=1e-13)


def test_bending_magnitude_study(tmp_path):
    # Fig. 9: theta = beta L = pi/6 .. pi. A uniform arc bent to theta has its centroid at
    # z = L (1 - cos theta) / theta^2, so m_y,grv = -M g L (1 - cos theta) / theta^2 there and the
    # range is 100 (1 - 2 (1 - cos theta) / theta^2) % of the straight value.
    # theta is an auxiliary variable (no case key): both segments of the Table 1 tail get beta = theta / L
    sweep = parse_sweep(
        tomllib.loads(f"""
base = "{(SWEEPS.parent / "m4.toml").as_posix()}"
[parameters]
theta = {{start = {np.pi / 6!r}, stop = {np.pi!r}, num = 6}}
[derived]
"trajectory.segments.0.beta.1" = "theta / (tail.segments.0.length + tail.segments.1.length)"
"trajectory.segments.1.beta.1" = "trajectory.segments.0.beta.1"
""")
    )
    ds = run(sweep, tmp_path)
    theta = ds["theta"].values
    np.testing.assert_allclose(ds["trajectory.segments.0.beta.1"] * L, theta, rtol=1e-14)
    np.testing.assert_allclose(theta, np.arange(1, 7) * np.pi / 6, rtol=1e-14)
    np.testing.assert_allclose(
        ds["my_grv_max"], -M * G * L * (1 - np.cos(theta)) / theta**2, rtol=1e-12
    )
    np.testing.assert_allclose(
        ds["my_grv_range_pct"], 100 * (1 - 2 * (1 - np.cos(theta)) / theta**2), rtol=1e-11
    )
    direct = gravity_my(Tail.uniform(length=L, mass=M, segments=2), [theta[2] / L] * 2)
    assert float(ds["my_grv_max"][2]) == pytest.approx(direct.max(), rel=1e-14)
    # the example file: one segment, the same closed form
    one = run(load_sweep(SWEEPS / "bending-magnitude.toml"), tmp_path / "one")
    np.testing.assert_allclose(
        one["my_grv_max"], -M * G * L * (1 - np.cos(theta)) / theta**2, rtol=1e-12
    )


def test_bending_plane_and_speed_studies(tmp_path):
    # Figs. 10 and 8: phi = 0..pi, spans of 1.5..3.5 s. f_z does not depend on phi,
    # m_z(phi) = m_z(pi - phi); gravitational loads do not depend on the duration; inertial
    # loads scale as 1/T^2 (all rates scale as 1/T) and average to zero over rest-to-rest spans.
    ds = run(load_sweep(SWEEPS / "bending-plane-speed.toml"), tmp_path)
    phi, span = "trajectory.segments.0.plane", "trajectory.durations"
    T = ds[span].values
    assert ds["fz_peak"].dims == (phi, span)
    for name in ("fz_peak", "fz_range", "fz_inr_peak", "fx_grv_min"):
        v = ds[name].values
        np.testing.assert_allclose(v, np.broadcast_to(v[:1], v.shape), rtol=1e-9, err_msg=name)
    np.testing.assert_allclose(ds["mz_peak"], ds["mz_peak"].values[::-1], rtol=1e-9, atol=1e-12)
    for name in ("my_grv_min", "my_grv_max", "fx_grv_range", "mx_grv_peak", "mz_grv_min"):
        v = ds[name].values
        np.testing.assert_allclose(
            v, np.broadcast_to(v[:, :1], v.shape), rtol=1e-12, atol=1e-12, err_msg=name
        )
    for name in ("my_inr_peak", "fz_inr_peak", "fx_inr_rms"):
        v = ds[name].values * T**2
        np.testing.assert_allclose(v, np.broadcast_to(v[:, :1], v.shape), rtol=1e-9, err_msg=name)
    for name in ("fx_inr_impulse", "my_inr_impulse", "fz_inr_impulse"):
        peak = ds[name.replace("impulse", "peak")] * 2 * T
        assert np.all(np.abs(ds[name]) <= 1e-7 * peak + 1e-15), name
    # one case against a direct call: phi = pi/3, spans of 2 s
    k = np.pi / (2 * L)
    traj = WaypointTrajectory.from_curvature_plane(
        durations=[2.0, 2.0], curvature=[[0.0, k, 0.0]], plane=[[np.pi / 3] * 3]
    )
    b = base_loading(Tail.uniform(length=L, mass=M), traj, np.linspace(0, 4.0, 501))
    sel = ds.sel({phi: np.pi / 3, span: 2.0}, method="nearest")
    assert float(sel["mz_min"]) == pytest.approx(b.total.moment[:, 2].min(), rel=1e-12)
    assert float(sel["fy_inr_max"]) == pytest.approx(b.inertia.force[:, 1].max(), rel=1e-12)


def test_mass_distribution_study(tmp_path):
    # Fig. 13(a): one segment, Base%-to-Tip% 100-100 .. 100-0. Straight, a density a + (b - a) s/L
    # puts the centroid at z = L (a + 2 b) / (3 (a + b)): initial m_y = -M g z.
    sweep = parse_sweep(
        tomllib.loads(f"""
[base.tail]
[[base.tail.segments]]
length = {L}
mass = {M}
density = [1.0, 1.0]
[base.trajectory]
durations = {SPANS}
[[base.trajectory.segments]]
beta = [0.0, {np.pi / (2 * L)!r}, 0.0]
[parameters]
"tail.segments.0.density.1" = [1.0, 0.75, 0.5, 0.25, 0.0]
""")
    )
    ds = run(sweep, tmp_path)
    b = ds["tail.segments.0.density.1"].values
    np.testing.assert_allclose(
        ds["my_grv_min"], -M * G * L * (1 + 2 * b) / (3 * (1 + b)), rtol=1e-13
    )
    for tip in b:
        direct = gravity_my(
            Tail(segments=(Segment(length=L, mass=M, density=(1.0, tip)),)), [np.pi / (2 * L)]
        )
        sel = ds.sel({"tail.segments.0.density.1": tip})
        assert float(sel["my_grv_max"]) == pytest.approx(direct.max(), rel=1e-13)


def test_mass_split_study(tmp_path):
    # Fig. 13(b): 30..70 % of the mass in segment 1, M1-type motion, density blended at the joint
    ds = run(load_sweep(SWEEPS / "mass-split.toml"), tmp_path)
    np.testing.assert_allclose(ds["split"], [0.3, 0.4, 0.5, 0.6, 0.7], rtol=1e-14)
    np.testing.assert_allclose(
        ds["tail.segments.0.mass"] + ds["tail.segments.1.mass"], M, rtol=1e-15
    )
    ds = ds.swap_dims({"split": "tail.segments.0.mass"})
    masses = ds["tail.segments.0.mass"].values
    np.testing.assert_allclose(masses / M, [0.3, 0.4, 0.5, 0.6, 0.7], rtol=1e-14)
    for m1 in masses:
        tail = Tail(
            segments=(Segment(length=0.25, mass=m1), Segment(length=0.25, mass=M - m1)), blend=0.01
        )
        direct = gravity_my(tail, [np.pi, 2 * np.pi])
        sel = ds.sel({"tail.segments.0.mass": m1})
        assert float(sel["my_grv_min"]) == pytest.approx(direct.min(), rel=1e-13)
        assert float(sel["my_grv_max"]) == pytest.approx(direct.max(), rel=1e-13)
    # more mass near the base: smaller moment (monotone in the split)
    assert np.all(np.diff(ds["my_grv_peak"].values) < 0)
