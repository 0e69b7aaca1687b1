"""Animations of a run: frame count, the platform drawn where the pose says, formats."""

from __future__ import annotations

import shutil
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from etzd import StewartPlatform
from etzd.animation import PLATFORM_COLOR, animate, frame_count, plot_platform
from etzd.errors import EtzdError


@pytest.fixture(scope="module")
def platform() -> StewartPlatform:
    return StewartPlatform.default()


def constant_velocity_run(platform: StewartPlatform, duration: float = 1.0, tau: float = 0.01) -> SimpleNamespace:
    """x from -0.1 m at 0.2 m/s, updates every 10th sample; the actual pose lags by 5 mm."""
    t = np.arange(round(duration / tau)) * tau
    desired = np.zeros((len(t), 6))
    desired[:, 0] = -0.1 + 0.2 * t
    actual = desired.copy()
    actual[:, 0] -= 0.005
    updated = np.arange(len(t)) % 10 == 0
    return SimpleNamespace(
        t=t, pose_desired=desired, pose_actual=actual, leg_lengths=platform.leg_lengths(actual), updated=updated
    )


def _platform_centroid_column(frame: Image.Image) -> float:
    rgb = np.asarray(frame.convert("RGB"), dtype=float)
    alpha = 0.85  # the platform's face alpha, over the white background
    expected = 255 * (alpha * np.array(to_rgb(PLATFORM_COLOR)) + (1 - alpha))
    mask = np.linalg.norm(rgb - expected, axis=2) < 40
    assert mask.sum() > 200, "platform not found in the frame"
    return float(np.nonzero(mask)[1].mean())


def test_gif_frame_count_and_platform_position(tmp_path, platform):
    run = constant_velocity_run(platform)
    path = animate(run, tmp_path / "run.gif", platform, fps=10)
    assert path == tmp_path / "run.gif"
    with Image.open(path) as gif:
        assert gif.n_frames == frame_count(run.t, 10) == 10
        gif.seek(0)  # x = -0.105 m
        left = _platform_centroid_column(gif)
        gif.seek(9)  # t = 0.9 s, x = +0.075 m
        right = _platform_centroid_column(gif)
    # The view looks along -y from azimuth -60 deg: +x runs to the right of the image.
    assert right - left > 20


def test_speed_and_fps_set_the_frame_count(tmp_path, platform):
    run = constant_velocity_run(platform)
    path = animate(run, tmp_path / "fast.gif", platform, fps=8, speed=2.0)
    with Image.open(path) as gif:
        assert gif.n_frames == round(8 * 1.0 / 2.0) == 4


def test_bad_suffix_is_a_one_line_error(tmp_path, platform):
    with pytest.raises(EtzdError, match=r"use \.gif or \.mp4") as info:
        animate(constant_velocity_run(platform), tmp_path / "run.avi", platform)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "run.avi").exists()


@pytest.mark.skipif(shutil.which("ffmpeg") is not None, reason="ffmpeg is installed")
def test_mp4_without_ffmpeg_is_a_one_line_error(tmp_path, platform):
    with pytest.raises(EtzdError, match="ffmpeg") as info:
        animate(constant_velocity_run(platform), tmp_path / "run.mp4", platform)
    assert "\n" not in str(info.value)


def test_bad_result_is_rejected(tmp_path, platform):
    run = constant_velocity_run(platform)
    run.pose_actual = run.pose_actual[:, :5]
    with pytest.raises(EtzdError, match="pose_actual"):
        animate(run, tmp_path / "run.gif", platform)


def test_plot_platform_still(tmp_path, platform):
    run = constant_velocity_run(platform)
    fig = plot_platform(run, 0.5, platform)
    fig.savefig(tmp_path / "still.png")
    assert "t = 0.500 s" in fig.texts[-1].get_text()
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x (m)" and ax.get_zlabel() == "z (m)"
    from matplotlib.figure import Figure

    own = Figure()
    ax3d = own.add_subplot(projection="3d")
    assert plot_platform(run, 0.2, platform, ax=ax3d) is own
    with pytest.raises(EtzdError, match="3-D"):
        plot_platform(run, 0.2, platform, ax=own.add_subplot(2, 2, 4))


def test_result_methods_delegate_with_the_default_platform(tmp_path, platform):
    import etzd

    result = etzd.simulate(platform, "ellipse", etzd.ZD(lam=100.0), duration=0.6, tau=0.01)
    path = result.animate(tmp_path / "run.gif", fps=5)
    with Image.open(path) as gif:
        assert gif.n_frames == frame_count(result.t, 5) == 3
    same = animate(result, tmp_path / "same.gif", platform, fps=5)
    assert same.read_bytes() == path.read_bytes()  # platform=None is StewartPlatform.default()
    fig = result.plot_platform(0.3)
    assert "t = 0.300 s" in fig.texts[-1].get_text()
    other = StewartPlatform.symmetric(base_radius=0.6)
    assert result.plot_platform(0.3, other).axes[0].get_xlim() != fig.axes[0].get_xlim()


def test_cli_animate_re_runs_a_saved_run(tmp_path, capsys):
    import stat

    from PIL import Image

    from etzd.cli import main

    assert main(["run", "--task", "ellipse", "--controller", "zd", "--duration", "0.5", "--out", str(tmp_path)]) == 0
    run_json = tmp_path / "ellipse_zd.json"
    gif = tmp_path / "e.gif"
    assert main(["animate", str(run_json), "--out", str(gif), "--fps", "10"]) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 5
    assert stat.S_IMODE(gif.stat().st_mode) == 0o666 & ~_umask()
    capsys.readouterr()
    (tmp_path / "bare.json").write_text('{"params": {}}')
    assert main(["animate", str(tmp_path / "bare.json"), "--out", str(gif)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds no run configuration" in err[0]


def _umask() -> int:
    import os

    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@pytest.mark.skipif(shutil.which("ffmpeg") is None or shutil.which("ffprobe") is None, reason="needs ffmpeg")
def test_mp4_with_ffmpeg_has_the_frame_count(tmp_path, platform):
    import subprocess

    path = animate(constant_velocity_run(platform), tmp_path / "run.mp4", platform, fps=10)
    probe = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=nb_read_frames", "-of", "csv=p=0", str(path)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert int(probe.stdout.strip()) == frame_count(constant_velocity_run(platform).t, 10)
