"""Sweep plots: quantities constant to round-off drawn flat, parameters as colours."""

import numpy as np
import pytest
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from tailload.cli import main_cli
from tailload.results.files import netcdf_engine
from tailload.sweeps.plots import (
    FLAT_RTOL,
    design_array,
    flat_value,
    heatmap_figure,
    line_figure,
    pareto_figure,
)

LENGTH, SPAN = "tail.segments.0.length", "trajectory.durations"
DROP = 100.0 * (1.0 - 8.0 / np.pi**2)  # the gravity-moment drop of a quarter circle [%]


def grid_results() -> xr.Dataset:
    """A two-dimensional grid laid out like ``tailload sweep`` writes it."""
    lengths = np.array([0.3, 0.4, 0.5, 0.6, 0.7])
    spans = np.array([1.0, 2.0, 2.5])
    rng = np.random.default_rng(7)
    noise = 1.0 + 1e-11 * rng.standard_normal((5, 3))  # round-off of a constant metric

    def metric(values, unit):
        return (
            (LENGTH, SPAN),
            values,
            {"units": unit, "long_name": "a metric", "role": "metric"},
        )

    return xr.Dataset(
        {
            "my_grv_range_pct": metric(DROP * noise, "%"),
            "my_peak": metric(np.outer(lengths, spans), "N m"),
            "my_inr_peak": metric(1.0 / np.outer(lengths, spans), "N m"),
            "tail.segments.1.length": (
                (LENGTH,),
                0.8 - lengths,
                {"units": "m", "long_name": "derived length", "role": "derived"},
            ),
        },
        coords={
            LENGTH: (LENGTH, lengths, {"units": "m", "role": "parameter"}),
            SPAN: (SPAN, spans, {"units": "s", "role": "parameter"}),
        },
        attrs={"sweep": "synthetic"},
    )


def drawn(fig: Figure) -> Figure:
    FigureCanvasAgg(fig).draw()
    return fig


def test_flat_value():
    assert flat_value(DROP * (1.0 + 1e-11 * np.array([1.0, -2.0, 0.5]))) == pytest.approx(DROP)
    assert flat_value([DROP, DROP * (1.0 + 10 * FLAT_RTOL)]) is None
    assert flat_value([0.0, 0.0]) == 0.0
    assert flat_value([1.0, np.nan, 1.0]) == 1.0
    assert flat_value([np.nan]) is None
    assert flat_value([0.0, 1e-300]) is None  # tiny is not flat unless exactly zero


def test_constant_metric_is_a_flat_line_without_offset():
    ds = grid_results()
    values = ds["my_grv_range_pct"].values
    # plain matplotlib shows this as an offset axis of round-off noise ...
    plain = Figure()
    ax = plain.add_subplot()
    ax.plot(values[:, 0], marker="o")
    drawn(plain)
    assert ax.yaxis.get_offset_text().get_text() != ""
    # ... the sweep plot draws it flat at the value, with limits around it
    for fig in (
        line_figure(ds, "my_grv_range_pct", LENGTH),
        line_figure(ds.sel({SPAN: 2.5}), "my_grv_range_pct", LENGTH),
    ):
        ax = drawn(fig).axes[0]
        assert ax.yaxis.get_offset_text().get_text() == ""
        low, high = ax.get_ylim()
        assert low == pytest.approx(0.95 * DROP) and high == pytest.approx(1.05 * DROP)
        labels = [float(t.get_text().replace("\u2212", "-")) for t in ax.get_yticklabels()]
        # the tick labels are the values themselves, a readable step apart
        assert np.all(np.abs(np.array(labels) - DROP) < 0.1 * DROP)
        assert np.min(np.diff(labels)) > 0.01 * DROP
        assert any("constant: 18.9431" in t.get_text() for t in ax.texts)


def test_varying_metric_keeps_its_own_limits():
    ds = grid_results()
    ax = drawn(line_figure(ds, "my_peak", LENGTH)).axes[0]
    low, high = ax.get_ylim()
    assert low < ds["my_peak"].min() and high > ds["my_peak"].max()
    assert high - low < 2.0 * float(ds["my_peak"].max() - ds["my_peak"].min())
    assert not ax.texts


def test_constant_colour_range_is_around_the_value():
    ds = grid_results()
    fig = drawn(heatmap_figure(ds, "my_grv_range_pct", LENGTH, SPAN))
    mesh = fig.axes[0].collections[0]
    assert mesh.norm.vmin == pytest.approx(0.95 * DROP) and mesh.norm.vmax == pytest.approx(
        1.05 * DROP
    )
    assert fig.axes[1].yaxis.get_offset_text().get_text() == ""


@pytest.mark.parametrize("colour", [LENGTH, SPAN, "tail.segments.1.length", "my_peak"])
def test_pareto_coloured_by_a_parameter_or_derived_value(colour):
    ds = grid_results()
    fig = pareto_figure(ds, "my_inr_peak", "my_peak", color=colour)
    points = fig.axes[0].collections[0]
    expected = ds[colour].broadcast_like(ds["my_peak"]).values.ravel()
    np.testing.assert_array_equal(points.get_array(), expected)
    assert fig.axes[1].get_ylabel().startswith(colour)


def test_design_array_broadcasts_parameters_like_metrics():
    ds = grid_results()
    da = design_array(ds, LENGTH)
    assert da.dims == ds["my_peak"].dims
    np.testing.assert_array_equal(da.values[:, 1], ds[LENGTH].values)


def test_cli_accepts_parameters_as_the_quantity(tmp_path, capsys):
    path = tmp_path / "grid.nc"
    grid_results().to_netcdf(path, engine=netcdf_engine())
    for extra in (
        ["--pareto", "my_inr_peak", "my_peak", "--metric", LENGTH],
        ["--pareto", "my_inr_peak", "my_peak", "--metric", "tail.segments.1.length"],
        ["--metric", "my_grv_range_pct", "--x", LENGTH],
        ["--metric", "tail.segments.1.length", "--x", LENGTH, "--at", f"{SPAN}=2.5"],
        ["--metric", "my_peak"],  # heat map over the grid's two dimensions
    ):
        out = tmp_path / "f.png"
        assert main_cli(["plot", str(path), *extra, "--out", str(out)]) == 0, extra
        assert out.read_bytes()[:4] == b"\x89PNG"
        out.unlink()
    capsys.readouterr()
    assert main_cli(["plot", str(path), "--metric", "nope", "--out", str(tmp_path / "g.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: --metric: unknown metric 'nope'")
    assert f"parameter: {LENGTH}, {SPAN}" in err and "derived: tail.segments.1.length" in err
    assert err.count("\n") == 1 and not (tmp_path / "g.png").exists()
    # --pareto still takes metrics only
    bad = ["--pareto", LENGTH, "my_peak", "--out", str(tmp_path / "h.png")]
    assert main_cli(["plot", str(path), *bad]) == 2
    assert "--pareto: unknown metric" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e400", "x", ""])
def test_cli_at_value_must_be_a_finite_number(tmp_path, capsys, value):
    """``plot --at PATH=nan`` (and other non-numbers) is one named error, exit 2, no file."""
    path = tmp_path / "grid.nc"
    grid_results().to_netcdf(path, engine=netcdf_engine())
    out = tmp_path / "f.png"
    argv = ["plot", str(path), "--metric", "my_peak", "--x", LENGTH, "--at", f"{SPAN}={value}"]
    assert main_cli([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: --at: ") and err.count("\n") == 1
    assert not out.exists()
