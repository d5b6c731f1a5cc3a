"""``tailload reproduce``: every file written, the data consistent, every claim in the report.

One full reproduction runs once per module (PNG and PDF figures, closing the loop for
M1 and M4; 5 s more when numba compiles the forward kernel) into a temporary directory.
"""

from __future__ import annotations

import csv
import os
import re

import numpy as np
import pytest

from tailload.cases.tail_case import load_case
from tailload.cli import main_cli
from tailload.paper.claims import QUARTER_CIRCLE_DROP
from tailload.paper.reproduce import (
    FORWARD_MODES,
    NETCDF_NAME,
    parse_formats,
    prepare_out_dir,
    reproduce,
)
from tailload.paper.studies import case_files, case_path
from tailload.results.files import netcdf_engine

FIGURES = (
    "fig05_mode_shapes",
    "fig06_m4_time_lapse",
    "fig07_mode_loading",
    "fig08_gravity_inertia",
    "fig09_bending_angle",
    "fig10_bending_plane",
    "fig11_length_shapes",
    "fig12_length_moment",
    "fig13_mass_moment",
    "fig_3d_bending_plane",
    "fig_closed_loop",
)
LOADING_COLUMNS = [
    "study",
    "case",
    "part",
    "t [s]",
    "t_normalised [-]",
    "fx [N]",
    "fy [N]",
    "fz [N]",
    "mx [N m]",
    "my [N m]",
    "mz [N m]",
]
#: The claims the reproduction finds not to hold (the report says so).
NOT_HOLDING = {"concl-b-actuation"}


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro") / "results"
    return reproduce(out, formats=("png", "pdf"))


def test_every_figure_written_as_png_and_pdf(result):
    from PIL import Image

    assert [f.stem for f in result.figures] == list(FIGURES)
    for stem in FIGURES:
        png = result.out / f"{stem}.png"
        pdf = result.out / f"{stem}.pdf"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 20_000  # a real figure, not an empty canvas
        with Image.open(png) as im:
            assert im.info["dpi"] == pytest.approx((300, 300), abs=0.01)
            # drawn at print size: a 3.5 in column or a 7 in page at 300 dpi
            assert im.size[0] in (1050, 2100), (stem, im.size)
        data = pdf.read_bytes()
        assert data[:5] == b"%PDF-" and data.rstrip().endswith(b"%%EOF")
        assert b"/FontFile2" in data and b"/Type3" not in data  # TrueType text, editable
        assert not (result.out / f"{stem}.svg").exists()  # only the formats asked for
    with Image.open(result.out / "fig10_bending_plane.png") as im:
        # non-empty: many distinct colours (lines of seven cases)
        assert len(im.convert("RGB").getcolors(1_000_000)) > 100
    assert {e.formats for e in result.figures} == {("png", "pdf")}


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
    np.testing.assert_allclose(
        [float(r["my [N m]"]) for r in grav], run.gravity.moment[:, 1], rtol=1e-9
    )
    np.testing.assert_allclose(
        [float(r["t_normalised [-]"]) for r in grav], run.time / run.duration, rtol=1e-9
    )


UNIT = re.compile(r"^\w+ \[(-|s|m|N|N m|1/m)\]$")


def test_every_figure_csv_column_says_its_unit(result):
    labels = {"study", "case", "part", "kind"}  # categorical columns, no unit
    names = [f for e in result.figures for f in e.csv]
    assert len(names) == 12
    for name in names:
        with open(result.out / name, newline="", encoding="utf-8") as fh:
            header = next(csv.reader(fh))
        for col in header:
            assert col in labels or UNIT.match(col), (name, col)


def test_shape_csvs(result):
    rows = read_csv(result.out / "fig05_mode_shapes.csv")
    assert list(rows[0].keys()) == ["study", "case", "t [s]", "s [m]", "x [m]", "y [m]", "z [m]"]
    assert {r["case"] for r in rows} == {"S1", "M1", "M2", "M3", "M4"}
    rows = read_csv(result.out / "fig06_m4_curvature.csv")
    assert max(float(r["beta_1 [1/m]"]) for r in rows) == pytest.approx(np.pi / (2 * 0.25))
    assert min(float(r["beta_2 [1/m]"]) for r in rows) == pytest.approx(-np.pi / (4 * 0.25))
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
        assert int(ds["claim_holds"].sum()) == sum(c.holds for c in result.claims)
        assert ds["claim"].values.tolist() == [c.id for c in result.claims]
        assert ds["claim_by_construction"].values.tolist() == [
            int(c.by_construction) for c in result.claims
        ]
        assert ds["claim_criterion"].values.tolist() == [c.criterion for c in result.claims]


def test_case_files_copied_and_loadable(result):
    copied = sorted(p.stem for p in (result.out / "cases").glob("*.toml"))
    assert copied == case_files()
    case = load_case(result.out / "cases" / "modes-M4.toml")
    assert case.name == "M4" and case.samples == 501


def test_every_claim_is_in_the_report_once_with_its_verdict(result):
    md = (result.out / "report.md").read_text(encoding="utf-8")
    page = (result.out / "report.html").read_text(encoding="utf-8")
    assert len(result.claims) >= 23
    for claim in result.claims:
        assert claim.holds == (claim.id not in NOT_HOLDING), f"{claim.id}: {claim.measured}"
        assert f"`{claim.id}`" in md and f"<code>{claim.id}</code>" in page
    ids = [c.id for c in result.claims]
    assert len(set(ids)) == len(ids)
    for needed in (
        "fig7-in-plane",
        "fig7-similar-shapes",
        "fig7-segment1-dominates",
        "fig8-gravity-duration",
        "fig8-sum",
        "fig8-mean-inertia",
        "concl-a-straight-largest",
        "fig10-fz",
        "fig10-mz-supplementary",
        "fig10-mz-odd",
        "fig10-mz-out-of-plane",
        "fig12a-range-constant",
        "fig12a-linear",
        "fig12b-shorter-l1",
        "concl-b-tip-range",
        "concl-b-actuation",
        "fig13a-tip-mass",
        "fig13b-segment2-mass",
    ):
        assert needed in ids
    held = sum(c.holds for c in result.claims)
    assert f"{held} of {len(result.claims)} claims hold" in md
    assert "Does not hold: concl-b-actuation." in md
    assert md.count("| holds |") == held + len(result.checks)  # claims and loop tables
    assert md.count("| **does not hold** |") == len(result.claims) - held
    # the '1 - 4/pi^2' slip is named and corrected
    assert "1 - 8/pi^2" in md and "1 - 4/pi^2" in md
    # the readings the reproduction makes of the paper
    for reading in ("total duration", "quintic", "six coefficients", "uniform"):
        assert reading in md and reading in page
    # no raw Markdown in the HTML page
    assert "`" not in page and "**" not in page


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


# -- closing the loop --------------------------------------------------------
LOOP_COLUMNS = [
    "case",
    "kind",
    "t [s]",
    "tip_x [m]",
    "tip_y [m]",
    "tip_z [m]",
    *LOADING_COLUMNS[5:],
]


def test_closed_loop_figure_is_a_real_figure(result):
    from PIL import Image

    assert FORWARD_MODES == ("M1", "M4")
    assert result.out / "fig_closed_loop.png" in result.files
    with Image.open(result.out / "fig_closed_loop.png") as im:
        assert im.size[0] == 2100 and im.size[1] > 1200  # eight panels, 7 in at 300 dpi
        assert len(im.convert("RGB").getcolors(1_000_000)) > 100


def test_closed_loop_csv_is_tidy_and_matches_the_runs(result):
    rows = read_csv(result.out / "fig_closed_loop.csv")
    assert list(rows[0].keys()) == LOOP_COLUMNS
    loops = result.loops
    assert list(loops) == ["M1", "M4"]
    assert len(rows) == sum(
        2 * loop.time.size for loop in loops.values()
    )  # one row per step, mode, kind
    assert {r["case"] for r in rows} == {"M1", "M4"} and {r["kind"] for r in rows} == {
        "prescribed",
        "forward",
    }
    m4 = loops["M4"]
    fw = [r for r in rows if r["case"] == "M4" and r["kind"] == "forward"]
    np.testing.assert_allclose(
        [float(r["my [N m]"]) for r in fw], m4.forward.base_moment[:, 1], rtol=1e-9
    )
    np.testing.assert_allclose(
        [float(r["tip_x [m]"]) for r in fw], m4.forward.tip_position[:, 0], rtol=1e-9, atol=1e-12
    )
    # the prescribed side is the paper's M1 of Figs. 5-7 (the modes study), on the common 0.01 s grid
    m1 = [r for r in rows if r["case"] == "M1" and r["kind"] == "prescribed"]
    study = next(r for r in result.runs["modes"].runs if r.name == "M1")
    t = np.array([float(r["t [s]"]) for r in m1])
    on_grid = np.isin(np.round(t / 0.01, 6) % 1.0, [0.0])
    assert on_grid.sum() == study.time.size
    for col, series in (
        ("fx [N]", study.total.force[:, 0]),
        ("fz [N]", study.total.force[:, 2]),
        ("my [N m]", study.total.moment[:, 1]),
    ):
        np.testing.assert_allclose(
            np.array([float(r[col]) for r in m1])[on_grid], series, rtol=1e-8, atol=1e-10
        )


def test_closed_loop_in_the_netcdf(result):
    import xarray as xr

    with xr.open_dataset(result.out / NETCDF_NAME, engine=netcdf_engine()) as ds:
        assert ds.sizes["loop_case"] == 2 and ds.sizes["loop_kind"] == 2
        assert (
            ds["loop_base_moment"].attrs["units"] == "N m" and ds["loop_tip"].attrs["units"] == "m"
        )
        loop = result.loops["M1"]
        sel = ds.sel(loop_case="M1")
        np.testing.assert_array_equal(sel["loop_time"].values, loop.time)
        np.testing.assert_array_equal(
            sel["loop_base_force"].sel(loop_kind="forward").values, loop.forward.base_force
        )
        np.testing.assert_array_equal(
            sel["loop_tip"].sel(loop_kind="prescribed").values, loop.prescribed_tip
        )
        assert float(sel["loop_moment_rms"]) == loop.summary()["moment_rms"]
        assert ds["loop_holds"].values.tolist() == [1, 1]


def test_closed_loop_section_numbers_match_a_direct_call(result, tmp_path):
    """The report's numbers are those of tailload.paper.closed_loop.paper_closed_loop_figure."""
    from tailload.paper.claims import LOOP_TOLERANCE
    from tailload.paper.closed_loop import paper_closed_loop_figure

    direct = paper_closed_loop_figure(tmp_path / "m1.png", mode="M1", control="position", span=2.5)
    assert (tmp_path / "m1.png").stat().st_size > 10_000
    check = next(c for c in result.checks if c.id == "loop-M1")
    for key, name in (
        ("tip_rms", "tip_rms_m"),
        ("tip_max", "tip_max_m"),
        ("force_rms", "force_rms_N"),
        ("force_max", "force_max_N"),
        ("moment_rms", "moment_rms_Nm"),
        ("moment_max", "moment_max_Nm"),
    ):
        assert check.values[name] == pytest.approx(direct[key], rel=1e-9), key
    # the swing by brute force over all sample pairs (independent of scipy's pdist)
    tip = result.loops["M1"].prescribed_tip
    brute = max(float(np.max(np.linalg.norm(tip[i] - tip, axis=1))) for i in range(0, tip.shape[0]))
    assert check.values["tip_swing_m"] == pytest.approx(brute, rel=1e-12)
    my = result.loops["M1"].prescribed_base_moment[:, 1]
    assert check.values["moment_swing_Nm"] == pytest.approx(
        float(np.ptp(my)), rel=1e-9
    )  # in-plane: m_y only
    assert check.values["moment_pct"] == pytest.approx(
        100 * direct["moment_rms"] / float(np.ptp(my)), rel=1e-9
    )
    # criterion as stated, and the verdict
    pct = [check.values[k] for k in ("tip_pct", "force_pct", "moment_pct")]
    assert check.holds == all(p < 100 * LOOP_TOLERANCE for p in pct)
    assert all(c.holds for c in result.checks), [c.measured for c in result.checks]
    # the numbers as printed in both reports
    md = (result.out / "report.md").read_text(encoding="utf-8")
    page = (result.out / "report.html").read_text(encoding="utf-8")
    for text in (
        f"tip {1e3 * direct['tip_rms']:.2f} mm",
        f"base force {direct['force_rms']:.4f} N",
        f"base moment {direct['moment_rms']:.4f} N m",
    ):
        assert text in md and text in page, text


def test_closed_loop_section_in_the_report(result):
    md = (result.out / "report.md").read_text(encoding="utf-8")
    page = (result.out / "report.html").read_text(encoding="utf-8")
    assert "## Closing the loop: required actuation fed to the forward Cosserat model" in md
    assert "![required actuation fed to the forward Cosserat model](fig_closed_loop.png)" in md
    assert "Closing the loop (tailload's own check, not a claim of the paper): 2 of 2 hold." in md
    assert (
        "higher fidelity mechanics model is required" in md
        and "higher fidelity mechanics model" in page
    )
    for mode in ("M1", "M4"):
        assert f"`loop-{mode}`" in md and f"<code>loop-{mode}</code>" in page
    # the paper's claims keep their own count; the loop checks are not among them
    assert not [c for c in result.claims if c.id.startswith("loop-")]
    assert result.loop_elapsed > 0.0


def test_no_forward_leaves_the_loop_out(result, monkeypatch, capsys):
    import tailload.cli.reproduce as cli_reproduce
    import tailload.paper.reproduce as rp
    from tailload.paper.report import render_markdown

    seen = {}

    def fake(out, **kwargs):
        seen.update(kwargs)
        return rp.Reproduction(
            out=result.out, files=(), claims=result.claims, figures=(), runs={}, elapsed=0.0
        )

    monkeypatch.setattr(cli_reproduce, "reproduce", fake)
    assert main_cli(["reproduce", "--out", str(result.out), "--no-forward"]) == 0
    assert seen["forward"] == ()
    assert "closing the loop" not in capsys.readouterr().err
    assert main_cli(["reproduce", "--out", str(result.out)]) == 0
    assert seen["forward"] == FORWARD_MODES
    assert seen["formats"] == ("png",)
    assert main_cli(["reproduce", "--out", str(result.out), "--formats", "svg,pdf"]) == 0
    assert seen["formats"] == ("png", "svg", "pdf")
    assert (
        main_cli(["reproduce", "--out", str(result.out), "--formats", "png,svg", "--no-svg"]) == 0
    )
    assert seen["formats"] == ("png",)
    md = render_markdown(result.figures[:-1], result.claims, {})
    assert "Closing the loop" not in md and "loop-M1" not in md
    ds = rp.build_dataset(result.runs, result.claims)
    assert not [v for v in ds.variables if str(v).startswith("loop")]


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


def test_cli_reports_bad_formats(tmp_path, capsys):
    out = tmp_path / "results"
    assert main_cli(["reproduce", "--out", str(out), "--formats", "png,gif"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(
        "tailload: error: --formats: must be a comma-separated list of png, pdf, svg"
    )
    assert "gif" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    with pytest.raises(ValueError, match="^--formats: .*got nothing"):
        parse_formats(" , ")
    with pytest.raises(ValueError, match="^workers: must be >= 1"):
        reproduce(out, workers=0)
    assert not out.exists()


def test_cli_reports_bad_out(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main_cli(["reproduce", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: --out: must be a directory")


def test_one_process_writes_the_same_files(result, tmp_path):
    """workers=1 (everything in this process) writes the files of the parallel run: the
    same names, the same CSV bytes, the same report but for its lines on the run itself."""
    one = reproduce(tmp_path / "one", formats=("png", "pdf"), workers=1)
    run_lines = ("- run time", "- closing the loop", "- figures:")

    def contents(root):
        found = {}
        for path in sorted(root.rglob("*")):
            if path.is_file():
                data = None
                if path.suffix == ".csv":
                    data = path.read_bytes()
                elif path.suffix == ".md":
                    lines = path.read_text().splitlines()
                    data = [x for x in lines if not x.startswith(run_lines)]
                found[str(path.relative_to(root))] = data
        return found

    parallel, serial = contents(result.out), contents(one.out)
    assert parallel.keys() == serial.keys()
    assert [k for k in parallel if parallel[k] != serial[k]] == []
    report = (one.out / "report.md").read_text()
    assert "in this process, before the studies" in report and "drawn in 1 process\n" in report
    parallel_report = (result.out / "report.md").read_text()
    if (os.cpu_count() or 1) > 1:
        assert "in a worker process beside the studies and figures" in parallel_report
