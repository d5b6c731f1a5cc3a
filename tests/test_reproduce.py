"""``tailload reproduce``: every file written, the data consistent, every claim in the report.

One full reproduction runs once per module (about 10 s) into a temporary directory.
"""

from __future__ import annotations

import csv
import os
import re

import numpy as np
import pytest

from tailload.case import load_case
from tailload.cli import main_cli
from tailload.io import netcdf_engine
from tailload.report import QUARTER_CIRCLE_DROP
from tailload.reproduce import NETCDF_NAME, prepare_out_dir, reproduce
from tailload.studies import case_files, case_path

FIGURES = (
    "fig05_mode_shapes", "fig06_m4_time_lapse", "fig07_mode_loading", "fig08_gravity_inertia",
    "fig09_bending_angle", "fig10_bending_plane", "fig11_length_shapes", "fig12_length_moment",
    "fig13_mass_moment", "fig_3d_bending_plane",
)
LOADING_COLUMNS = ["study", "case", "part", "t", "t_normalised", "fx", "fy", "fz", "mx", "my", "mz"]


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro") / "results"
    return reproduce(out)


def test_runs_in_under_60_seconds(result):
    assert result.elapsed < 60.0


def test_every_figure_written_as_png_and_svg(result):
    assert [f.stem for f in result.figures] == list(FIGURES)
    for stem in FIGURES:
        png = result.out / f"{stem}.png"
        svg = result.out / f"{stem}.svg"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 20_000  # a real figure, not an empty canvas
        text = svg.read_text(encoding="utf-8")
        assert "<svg" in text[:2000] and text.rstrip().endswith("</svg>")
    from PIL import Image

    with Image.open(result.out / "fig10_bending_plane.png") as im:
        assert im.size[0] > 1000 and im.size[1] > 600  # 150 dpi
        # non-empty: many distinct colours (lines of seven cases)
        assert len(im.convert("RGB").getcolors(1_000_000)) > 100


def test_no_temporary_files_left_and_files_readable(result):
    names = [p.name for p in result.out.rglob("*")]
    assert not [n for n in names if n.endswith(".tmp") or n.startswith(".")]
    for p in result.files:
        assert p.exists() and p.stat().st_size > 0
        assert os.stat(p).st_mode & 0o444 == 0o444 & ~_umask()


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_loading_csvs_are_tidy_and_match_the_runs(result):
    per_figure = {
        "fig07_mode_loading.csv": ["modes"],
        "fig08_gravity_inertia.csv": ["speed"],
        "fig09_bending_angle.csv": ["bending-angle"],
        "fig10_bending_plane.csv": ["bending-plane"],
        "fig12_length_moment.csv": ["length", "segment-length"],
        "fig13_mass_moment.csv": ["density", "mass-split"],
    }
    for fname, studies in per_figure.items():
        rows = read_csv(result.out / fname)
        assert list(rows[0].keys()) == LOADING_COLUMNS
        runs = [r for s in studies for r in result.runs[s].runs]
        assert len(rows) == sum(3 * r.time.size for r in runs)  # one row per sample, case, part
        assert {row["study"] for row in rows} == set(studies)
        assert {row["case"] for row in rows} == {r.name for r in runs}
        assert {row["part"] for row in rows} == {"total", "gravity", "inertia"}
    rows = read_csv(result.out / "fig08_gravity_inertia.csv")
    run = result.runs["speed"].runs[2]
    grav = [r for r in rows if r["case"] == run.name and r["part"] == "gravity"]
    np.testing.assert_allclose([float(r["my"]) for r in grav], run.gravity.moment[:, 1], rtol=1e-9)
    np.testing.assert_allclose([float(r["t_normalised"]) for r in grav], run.time / run.duration, rtol=1e-9)


def test_shape_csvs(result):
    rows = read_csv(result.out / "fig05_mode_shapes.csv")
    assert list(rows[0].keys()) == ["study", "case", "t", "s", "x", "y", "z"]
    assert {r["case"] for r in rows} == {"S1", "M1", "M2", "M3", "M4"}
    rows = read_csv(result.out / "fig06_m4_curvature.csv")
    assert max(float(r["beta_1"]) for r in rows) == pytest.approx(np.pi / (2 * 0.25))
    assert min(float(r["beta_2"]) for r in rows) == pytest.approx(-np.pi / (4 * 0.25))
    for name in ("fig06_m4_time_lapse.csv", "fig11_length_shapes.csv", "fig_3d_bending_plane.csv"):
        assert len(read_csv(result.out / name)) > 100


def test_netcdf_holds_everything(result):
    import xarray as xr

    with xr.open_dataset(result.out / NETCDF_NAME, engine=netcdf_engine()) as ds:
        assert ds.sizes["case"] == 45 and ds.sizes["part"] == 3 and ds.sizes["component"] == 3
        assert sorted(ds["case"].values.tolist()) == case_files()
        assert ds["base_force"].attrs["units"] == "N" and ds["base_moment"].attrs["units"] == "N m"
        run = result.runs["bending-plane"].runs[3]
        sel = ds.sel(case=run.study.file)
        np.testing.assert_array_equal(sel["base_moment"].sel(part="total").values, run.total.moment)
        np.testing.assert_array_equal(sel["time"].values, run.time)
        assert str(sel["case_toml"].values) == case_path(run.study.file).read_text(encoding="utf-8")
        assert int(ds["claim_holds"].sum()) == len(result.claims)


def test_case_files_copied_and_loadable(result):
    copied = sorted(p.stem for p in (result.out / "cases").glob("*.toml"))
    assert copied == case_files()
    case = load_case(result.out / "cases" / "modes-M4.toml")
    assert case.name == "M4" and case.samples == 501


def test_every_claim_holds_and_is_in_the_report(result):
    md = (result.out / "report.md").read_text(encoding="utf-8")
    page = (result.out / "report.html").read_text(encoding="utf-8")
    assert len(result.claims) >= 15
    for claim in result.claims:
        assert claim.holds, f"{claim.id}: {claim.measured}"
        assert f"`{claim.id}`" in md and f"<code>{claim.id}</code>" in page
    ids = [c.id for c in result.claims]
    assert len(set(ids)) == len(ids)
    for needed in ("fig8-gravity-duration", "fig8-sum", "fig8-mean-inertia", "fig10-fz", "fig10-mz-supplementary",
                   "fig10-mz-odd", "fig12a-range-constant", "fig12b-shorter-l1", "fig13a-tip-mass",
                   "fig13b-segment2-mass", "fig7-in-plane", "fig12a-linear"):
        assert needed in ids
    assert f"{len(result.claims)} of {len(result.claims)} claims hold" in md
    assert md.count("| holds |") == len(result.claims)
    # the erratum of MODEL.md is stated
    assert "1 - 8/pi^2" in md and "1 - 4/pi^2" in md


def test_report_numbers_are_the_paper_values(result):
    by_id = {c.id: c for c in result.claims}
    rng = by_id["fig12a-range-constant"].values
    for L in ("0.3", "0.4", "0.5", "0.6", "0.7"):
        assert rng[f"range_pct_L={L} m"] == pytest.approx(18.94, abs=0.005)  # paper p. 6
    assert QUARTER_CIRCLE_DROP == pytest.approx(1 - 8 / np.pi**2)
    split = by_id["fig13b-segment2-mass"].values
    assert split["range_pct_30_70"] > split["range_pct_70_30"]
    assert by_id["fig8-mean-inertia"].values["max_mean_force_N"] < 1e-9
    assert by_id["fig8-mean-inertia"].values["simpson_error"] < 1e-8


def test_html_is_self_contained(result):
    page = (result.out / "report.html").read_text(encoding="utf-8")
    assert page.count('src="data:image/png;base64,') == len(FIGURES)
    sources = re.findall(r'src="([^"]+)"', page)
    assert all(s.startswith("data:") for s in sources)
    assert "<link" not in page and "<script" not in page


# -- bad input -------------------------------------------------------------------------------
def test_out_is_a_file(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(ValueError, match=r"^--out: must be a directory"):
        prepare_out_dir(target)
    with pytest.raises(ValueError, match=r"^--out: .*is a file"):
        prepare_out_dir(target / "sub")
    assert target.read_text() == "x"


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root can write anywhere")
def test_out_not_writable(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(ValueError, match="^--out: "):
            prepare_out_dir(locked / "results")
        with pytest.raises(ValueError, match="^--out: .*not writable"):
            prepare_out_dir(locked)
    finally:
        locked.chmod(0o700)


def test_cli_reports_bad_out(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main_cli(["reproduce", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: --out: must be a directory")
