"""``tailload animate``: frames in step with the loads, GIF written atomically, bad input named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tailload import base_loading, compute_kinematics
from tailload.cases.tail_case import load_case
from tailload.cli import main_cli
from tailload.paper.studies import case_path
from tailload.plotting.animation import animate_case, animation_data

M4 = case_path("modes-M4")
PLANE = case_path("bending-plane-2pi6")


def test_animation_data_in_step_with_the_engine():
    case = load_case(M4)
    data = animation_data(case, frames=11, points=21)
    np.testing.assert_allclose(data.frame_time, np.linspace(0, 5.0, 11))
    ref = base_loading(case.tail, case.trajectory, data.frame_time).total
    np.testing.assert_allclose(data.frame_loading.force, ref.force, atol=1e-12)
    np.testing.assert_allclose(data.frame_loading.moment, ref.moment, atol=1e-12)
    tip = compute_kinematics(
        case.tail, case.trajectory, data.frame_time, [case.tail.length]
    ).position[:, 0]
    np.testing.assert_allclose(data.shape[:, -1], tip, atol=1e-12)
    np.testing.assert_allclose(data.joints[:, -1], tip, atol=1e-12)
    assert data.shape.shape == (11, 21, 3) and data.planar
    assert data.loading.force.shape == (case.samples, 3)
    assert not animation_data(load_case(PLANE), frames=3).planar


@pytest.mark.parametrize("path", [M4, PLANE], ids=["planar", "3d"])
def test_gif_has_every_frame(tmp_path, path):
    out = tmp_path / "tail.gif"
    animate_case(load_case(path), out, frames=6, dpi=40)
    with Image.open(out) as im:
        assert im.format == "GIF"
        assert im.n_frames == 6
        assert im.size == (400, 192)  # 10 x 4.8 in at 40 dpi
        im.seek(3)
        assert len(im.convert("RGB").getcolors(1_000_000)) > 20  # drawn, not blank
    assert [p.name for p in tmp_path.iterdir()] == ["tail.gif"]


def test_frames_differ_as_the_tail_moves(tmp_path):
    out = tmp_path / "tail.gif"
    animate_case(load_case(M4), out, frames=3, dpi=30)
    with Image.open(out) as im:
        frames = []
        for k in range(3):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB"), dtype=int))
    assert np.abs(frames[0] - frames[1]).sum() > 0
    # out and back: the first and last frames show the same straight tail and differ only in
    # the cursors and the time; the middle frame shows the bent tail
    assert np.abs(frames[0] - frames[2]).sum() < np.abs(frames[0] - frames[1]).sum()


def test_cli_writes_gif(tmp_path, capsys):
    out = tmp_path / "m4.gif"
    assert main_cli(["animate", str(M4), "--out", str(out), "--frames", "4", "--dpi", "30"]) == 0
    assert out.stat().st_size > 0
    assert "4 frames" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--out", "tail.png"], "--out: suffix must be one of .gif, .mp4"),
        (["--out", "missing/tail.gif"], "--out: directory missing does not exist"),
        (["--out", "tail.gif", "--frames", "1"], "--frames: must be >= 2"),
        (["--out", "tail.gif", "--fps", "0"], "--fps: must be > 0"),
        (["--out", "tail.gif", "--dpi", "-3"], "--dpi: must be > 0"),
    ],
)
def test_bad_input_named(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    assert main_cli(["animate", str(M4), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tailload: error: {message}")
    assert list(tmp_path.iterdir()) == []


def test_mp4_without_ffmpeg_is_a_clear_error(tmp_path, monkeypatch):
    from matplotlib import animation

    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    with pytest.raises(ValueError, match="--out: writing .mp4 needs ffmpeg"):
        animate_case(load_case(M4), tmp_path / "tail.mp4", frames=3)
    assert list(tmp_path.iterdir()) == []


def test_failure_leaves_no_file(tmp_path, monkeypatch):
    import tailload.plotting.animation as anim

    real = anim._writer

    def broken(suffix, fps):
        writer = real(suffix, fps)

        def fail(**kwargs):
            raise RuntimeError("disk full")

        writer.grab_frame = fail
        return writer

    monkeypatch.setattr(anim, "_writer", broken)
    out = tmp_path / "tail.gif"
    with pytest.raises(RuntimeError, match="disk full"):
        animate_case(load_case(M4), out, frames=3, dpi=30)
    assert list(tmp_path.iterdir()) == []


def test_out_is_a_directory(tmp_path):
    (tmp_path / "x.gif").mkdir()
    with pytest.raises(ValueError, match="--out: must be a file name"):
        animate_case(load_case(M4), Path(tmp_path / "x.gif"), frames=3)
