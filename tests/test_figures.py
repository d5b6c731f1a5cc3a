"""The figure registry and figures fit for a paper.

Print sizes (3.5 in column, 7 in page) with no text under 8 pt, legends below the
plots, no suptitles, no pale line colours, Fig. 10's mirror pairs in one colour,
Fig. 5's coinciding segments distinguishable, the ranges marked on Figs. 12a and
13b; PNG at 300 dpi, PDF with TrueType text, SVG with text elements, byte-identical
across processes.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from tailload.paper.claims import moment_range
from tailload.paper.figures import FIGURES, FigureData, render_figure
from tailload.paper.studies import STUDY_NAMES, load_study, run_study
from tailload.plotting.style import (
    COLUMN,
    MAX_LUMINANCE,
    MIN_FONT,
    PAGE,
    case_colors,
    luminance,
    save_figure,
)

STUDY_FIGURES = [stem for stem, spec in FIGURES.items() if not spec.loops]


@pytest.fixture(scope="module")
def runs():
    return {name: run_study(load_study(name)) for name in STUDY_NAMES}


def _data(stem, runs):
    return FigureData(runs={k: runs[k] for k in FIGURES[stem].studies})


@pytest.fixture(scope="module")
def drawn(runs):
    """Every study figure drawn and laid out (not saved)."""
    out = {}
    for stem in STUDY_FIGURES:
        d = FIGURES[stem].draw(_data(stem, runs))
        d.figure.draw_without_rendering()
        out[stem] = d
    yield out
    import matplotlib.pyplot as plt

    for d in out.values():
        plt.close(d.figure)


def test_registry_entries_are_complete():
    assert list(FIGURES)[0] == "fig05_mode_shapes" and list(FIGURES)[-1] == "fig_closed_loop"
    assert len(FIGURES) == 11
    for stem, spec in FIGURES.items():
        assert spec.stem == stem and spec.title and spec.caption and spec.csv
        assert all(name.endswith(".csv") for name in spec.csv)
        assert set(spec.studies) <= set(STUDY_NAMES)
        assert spec.loops == (stem == "fig_closed_loop")


def test_print_sizes_and_no_text_under_8_pt(drawn):
    from matplotlib.text import Text

    for stem, d in drawn.items():
        width = d.figure.get_size_inches()[0]
        assert width in (COLUMN, PAGE), (stem, width)
        texts = [t for t in d.figure.findobj(Text) if t.get_visible() and t.get_text().strip()]
        assert len(texts) > 10, stem
        small = [(t.get_text(), t.get_fontsize()) for t in texts if t.get_fontsize() < MIN_FONT]
        assert not small, (stem, small)


def test_no_suptitle_conclusions_go_to_captions(drawn):
    for stem, d in drawn.items():
        assert d.figure._suptitle is None, stem  # noqa: SLF001


def test_every_legend_sits_below_its_plot(drawn):
    """Figure legends under all panels, panel legends under their panel (not Fig. 6's inset)."""
    for stem, d in drawn.items():
        fig = d.figure
        renderer = fig.canvas.get_renderer()
        main = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.get_subplotspec()]
        legends = [(leg, None) for leg in fig.legends]
        legends += [(ax.get_legend(), ax) for ax in main if ax.get_legend() is not None]
        if stem == "fig06_m4_time_lapse":  # a colorbar, and a legend of its inset (below)
            assert not legends
            continue
        assert legends, stem
        for legend, ax in legends:
            top = legend.get_window_extent(renderer).y1
            below = [ax] if ax is not None else main
            bottom = min(a.get_window_extent(renderer).y0 for a in below)
            assert top <= bottom + 1.0, (stem, top, bottom)


def _chromatic_lines(fig):
    from matplotlib.colors import to_rgba

    for line in fig.findobj(lambda a: hasattr(a, "get_color") and hasattr(a, "get_xydata")):
        rgba = to_rgba(line.get_color())
        if not (rgba[0] == rgba[1] == rgba[2]):  # greys and black are references
            yield line, rgba


def test_line_colours_have_no_pale_end(drawn):
    for n in range(2, 9):
        assert max(luminance(c) for c in case_colors(n)) <= MAX_LUMINANCE
        assert max(luminance(c) for c in case_colors(n, ordered=False)) <= MAX_LUMINANCE
    for stem, d in drawn.items():
        for line, rgba in _chromatic_lines(d.figure):
            assert luminance(rgba) <= MAX_LUMINANCE, (stem, line.get_label(), rgba)


def test_fig10_mirror_pairs_share_a_colour_and_differ_in_style(drawn, runs):
    fig = drawn["fig10_bending_plane"].figure
    ax = fig.axes[0]
    lines = [ln for ln in ax.get_lines() if ln.get_label().startswith("$\\phi$")]
    plane = runs["bending-plane"].runs
    assert [ln.get_label() for ln in lines] == [r.label for r in plane]
    n = len(lines)
    for i in range(n):
        j = n - 1 - i
        assert lines[i].get_color() == lines[j].get_color()
        if i < j:
            assert lines[i].get_linestyle() == "-" and lines[j].get_linestyle() != "-"
    assert len({tuple(np.round(ln.get_color(), 6)) for ln in lines}) == math.ceil(n / 2)


def test_fig5_coinciding_segments_stay_visible(drawn):
    ax = drawn["fig05_mode_shapes"].figure.axes[0]
    by = {ln.get_label(): ln for ln in ax.get_lines()}
    for wide, thin in (("M1", "M3"), ("M2", "M4")):  # share segment 1
        assert by[wide].get_linewidth() > 2 * by[thin].get_linewidth()
        assert by[thin].get_linestyle() != "-"
        assert by[wide].get_color() != by[thin].get_color()


def test_ranges_marked_on_fig12a_and_fig13b(drawn, runs):
    def texts(stem, panel):
        return [t.get_text() for t in drawn[stem].figure.axes[panel].texts]

    pct = moment_range(runs["length"].runs[-1])[1]
    assert pct == pytest.approx(18.94, abs=0.005)
    assert any(f"{pct:.2f} %" in t for t in texts("fig12_length_moment", 0))
    split = runs["mass-split"].runs
    marks = texts("fig13_mass_moment", 1)
    for r, paper_value in ((split[0], 28.44), (split[-1], 20.08)):
        p = moment_range(r)[1]
        assert p == pytest.approx(paper_value, abs=0.005)
        assert f"{p:.2f} %" in marks


def test_fig6_colorbar_is_attached_and_inset_legend_off_the_curves(drawn):
    fig = drawn["fig06_m4_time_lapse"].figure
    renderer = fig.canvas.get_renderer()
    (main,) = fig.axes
    bar, inset = main.child_axes  # the colorbar's axes and the inset, both tied to the axes
    assert bar.get_ylabel() == "snapshot time $t$ [s]"
    m, b = main.get_window_extent(renderer), bar.get_window_extent(renderer)
    assert b.y0 == pytest.approx(m.y0, abs=1.0) and b.y1 == pytest.approx(m.y1, abs=1.0)
    assert 0.0 < b.x0 - m.x1 < 0.1 * m.width  # beside the axes, full height
    legend = inset.get_legend()
    assert legend.get_window_extent(renderer).y0 >= inset.get_window_extent(renderer).y1 - 1.0


def test_formats_png_300_dpi_pdf_truetype_svg_text(runs, tmp_path):
    from PIL import Image

    entry, files = render_figure(
        "fig09_bending_angle", _data("fig09_bending_angle", runs), tmp_path, ("png", "pdf", "svg")
    )
    assert entry.formats == ("png", "pdf", "svg")
    names = sorted(p.name for p in files)
    assert names == sorted(
        ["fig09_bending_angle.png", "fig09_bending_angle.pdf", "fig09_bending_angle.svg"]
        + list(entry.csv)
    )
    with Image.open(tmp_path / "fig09_bending_angle.png") as im:
        assert im.info["dpi"] == pytest.approx((300, 300), abs=0.01)
        assert im.size == (round(COLUMN * 300), round(3.0 * 300))
    pdf = (tmp_path / "fig09_bending_angle.pdf").read_bytes()
    assert b"/FontFile2" in pdf and b"/Type3" not in pdf
    svg = (tmp_path / "fig09_bending_angle.svg").read_text(encoding="utf-8")
    assert "<text" in svg and "time" in svg
    assert 'id="DejaVuSans-' not in svg  # no glyphs drawn as paths
    with pytest.raises(ValueError, match="^formats: must be among png, pdf, svg, got 'gif'"):
        save_figure(None, tmp_path / "x", ("gif",))  # type: ignore[arg-type]
    assert not list(tmp_path.glob("x*"))


_RENDER = """
import pickle, sys
from tailload.paper.figures import render_figure
data = pickle.load(open(sys.argv[1], "rb"))
render_figure("fig09_bending_angle", data, sys.argv[2], ("png", "pdf", "svg"))
"""


def test_rerun_in_another_process_gives_identical_bytes(runs, tmp_path):
    import pickle

    data = tmp_path / "data.pkl"
    data.write_bytes(pickle.dumps(_data("fig09_bending_angle", runs)))
    outs = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        out.mkdir()
        subprocess.run(
            [sys.executable, "-c", _RENDER, str(data), str(out)], check=True, env=dict(os.environ)
        )
        outs.append(out)
    for suffix in ("png", "pdf", "svg", "csv"):
        a = (outs[0] / f"fig09_bending_angle.{suffix}").read_bytes()
        b = (outs[1] / f"fig09_bending_angle.{suffix}").read_bytes()
        assert a == b, suffix
