"""Tests of etzd.plotting: files exist, are valid images, are written atomically, figures are returned."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from etzd.errors import EtzdError
from etzd.plotting import plot_run, plot_sweep, save_figure

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
N_SAMPLES = 2000
TAU = 5e-4


def _fake_result(controller: str = "ETZD", n: int = N_SAMPLES, seed: int = 0) -> SimpleNamespace:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * TAU
    s = 2.0 * np.pi * t / (n * TAU)
    desired = np.column_stack(
        [
            0.12 * (np.cos(s) - 1),
            0.08 * np.sin(s),
            0.02 * np.sin(s),
            0.05 * np.sin(s),
            0.03 * (1 - np.cos(s)),
            0.08 * np.sin(s),
        ]
    )
    error = 2e-6 * np.sin(np.outer(s, np.arange(1, 7))) + 1e-7 * rng.standard_normal((n, 6))
    updated = rng.random(n) < (0.8 if controller == "ETZD" else 1.0)
    updated[0] = True
    metrics = {
        "update_count": int(updated.sum()),
        "MAPE": float(np.abs(error[:, :3]).max()),
        "AAPE": float(np.abs(error[:, :3]).mean()),
        "MAOE": float(np.abs(error[:, 3:]).max()),
        "AAOE": float(np.abs(error[:, 3:]).mean()),
    }
    label = "ETZD (λ=50, γ=15)" if controller == "ETZD" else "ZD (λ=50)"
    return SimpleNamespace(
        t=t,
        pose_desired=desired,
        pose_actual=desired - error,
        error=error,
        updated=updated,
        u=np.gradient(desired, TAU, axis=0),
        metrics=metrics,
        label=label,
        task_name="ellipse",
    )


def _fake_table(param: str = "lambda", controllers=("ZD", "ETZD"), values=(10, 50, 100, 500, 1000, 2000)) -> list:
    rows = []
    for controller in controllers:
        for value in values:
            scale = np.exp(-value / 400.0) * (1.2 if controller == "ETZD" else 1.0)
            rows.append(
                {
                    "task": "rhomboid",
                    "controller": controller,
                    param: value,
                    "update_count": 16000 if controller == "ZD" else 12000 + (value - 1000) ** 2 // 500,
                    "MAPE": 3e-5 * scale,
                    "AAPE": 1e-5 * scale,
                    "MAOE": 2e-5 * scale,
                    "AAOE": 7e-6 * scale,
                }
            )
    return rows


def _assert_png(path: Path) -> None:
    import matplotlib.image

    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert path.stat().st_size > 20_000
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 600
    assert image[..., :3].std() > 0.05  # something is drawn, not a blank canvas


def _assert_no_temporaries(folder: Path) -> None:
    leftovers = [p.name for p in folder.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp"]
    assert leftovers == []


def test_plot_run_writes_valid_pngs(tmp_path):
    paths = plot_run(_fake_result(), tmp_path / "run" / "ellipse_etzd")
    assert paths == [tmp_path / "run" / "ellipse_etzd_pose.png", tmp_path / "run" / "ellipse_etzd_errors.png"]
    for path in paths:
        _assert_png(path)
    _assert_no_temporaries(tmp_path)


def test_plot_run_svg_when_asked(tmp_path):
    paths = plot_run(_fake_result("ZD", n=400), tmp_path / "zd", formats=("svg",), title="custom title")
    assert [p.name for p in paths] == ["zd_pose.svg", "zd_errors.svg"]
    for path in paths:
        text = path.read_text()
        assert "<svg" in text and "custom title" in text
    _assert_no_temporaries(tmp_path)


def test_one_figure_drawn_twice_gives_the_same_bytes_in_every_format(tmp_path, monkeypatch):
    # no date and no random element ids: two reproductions' figures compare with cmp
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    first, second = (plot_run(_fake_result(), tmp_path / d / "run", formats=("png", "svg", "pdf")) for d in "ab")
    assert [p.suffix for p in first] == [".png", ".svg", ".pdf"] * 2
    for a, b in zip(first, second, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name


def test_later_formats_keep_the_first_ones_layout_and_the_figure_its_engine(tmp_path):
    one, two = (plot_run(_fake_result(), None)["pose"] for _ in range(2))
    engine = two.get_layout_engine()
    save_figure(one, tmp_path / "one", ("png",))
    save_figure(two, tmp_path / "two", ("png", "svg"))  # the SVG drawn without a layout pass of its own
    assert two.get_layout_engine() is engine
    for a, b in zip(one.axes, two.axes, strict=True):
        assert np.array_equal(a.get_position().get_points(), b.get_position().get_points())
    assert (tmp_path / "one.png").read_bytes() == (tmp_path / "two.png").read_bytes()


def test_plot_run_returns_figures_without_prefix(tmp_path):
    from matplotlib.figure import Figure

    figures = plot_run(_fake_result())
    assert set(figures) == {"pose", "errors"}
    assert all(isinstance(fig, Figure) for fig in figures.values())
    assert len(figures["pose"].axes) == 3 and figures["pose"].axes[2].name == "3d"
    errors = figures["errors"]
    assert len(errors.axes) == 3
    count_lines = errors.axes[2].get_lines()
    assert count_lines[0].get_ydata()[-1] == N_SAMPLES  # ZD reference k+1
    assert count_lines[1].get_ydata()[-1] == _fake_result().metrics["update_count"]
    assert count_lines[1].get_color() == "#D55E00"  # ETZD's colour everywhere
    errors.draw_without_rendering()
    for ax in errors.axes[:2]:  # errors ~1e-6 are shown in scientific notation
        assert "10^{-6}" in ax.yaxis.get_offset_text().get_text().replace("\N{MINUS SIGN}", "-")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("label", "controller"), [("ETZD(λ=50, γ=15)", "ETZD"), ("ZD (λ=50)", "ZD"), ("ETZD: λ=50", "ETZD")]
)
def test_run_colour_follows_the_controller_named_in_the_label(label, controller):
    from etzd.plotting._style import CONTROLLER_COLORS, _controller_of, _group_colors

    name = _controller_of(SimpleNamespace(label=label))
    assert name == controller
    assert _group_colors([name])[name] == CONTROLLER_COLORS[controller]


def test_plot_run_rejects_malformed_result():
    bad = _fake_result()
    bad.error = bad.error[:, :3]
    with pytest.raises(EtzdError, match="error"):
        plot_run(bad)
    with pytest.raises(EtzdError, match="lacks"):
        plot_run(SimpleNamespace(t=np.arange(3.0)))
    with pytest.raises(EtzdError, match="formats"):
        plot_run(_fake_result(), "x", formats=("gif",))


def test_plot_sweep_lambda_png_and_svg(tmp_path):
    out = tmp_path / "sweeps" / "fig6.png"
    paths = plot_sweep(_fake_table(), "lambda", out, formats=("png", "svg"))
    assert paths == [out, out.with_suffix(".svg")]
    _assert_png(out)
    assert "<svg" in out.with_suffix(".svg").read_text()
    _assert_no_temporaries(tmp_path)


def test_plot_sweep_figure_panels_scales_and_colours():
    fig = plot_sweep(_fake_table(), "lambda", None)
    count_ax, position_ax, orientation_ax = fig.axes
    assert count_ax.get_yscale() == "linear"
    assert position_ax.get_yscale() == "log" and orientation_ax.get_yscale() == "log"
    assert "λ" in position_ax.get_xlabel() or r"\lambda" in position_ax.get_xlabel()
    colours = {line.get_label(): line.get_color() for line in position_ax.get_lines()}
    assert colours["ZD MAPE"] == colours["ZD AAPE"] != colours["ETZD MAPE"] == colours["ETZD AAPE"]
    # the same controller has the same colour in every figure
    gamma_fig = plot_sweep(_fake_table("gamma", controllers=("ETZD",), values=(1, 5, 15, 50)), "gamma", None)
    assert gamma_fig.axes[0].get_lines()[0].get_color() == colours["ETZD MAPE"]
    assert "γ" in gamma_fig.axes[0].get_xlabel() or r"\gamma" in gamma_fig.axes[0].get_xlabel()


def test_plot_sweep_chosen_panels_and_log_options(tmp_path):
    fig = plot_sweep(_fake_table(), "lambda", None, metrics=(("update_count",), ("MAPE",)), log_x=True, log_y=False)
    assert len(fig.axes) == 2
    assert all(ax.get_xscale() == "log" and ax.get_yscale() == "linear" for ax in fig.axes)
    paths = plot_sweep(_fake_table(), "lambda", tmp_path / "only_counts", metrics=(("update_count",),))
    assert paths == [tmp_path / "only_counts.png"]
    _assert_png(paths[0])


def test_plot_sweep_rejects_bad_tables():
    with pytest.raises(EtzdError, match="empty"):
        plot_sweep([], "lambda", None)
    with pytest.raises(EtzdError, match="lacks"):
        plot_sweep(_fake_table(), "gamma", None)
    with pytest.raises(EtzdError, match="must be numbers"):
        plot_sweep([dict(row, MAPE="big") for row in _fake_table()], "lambda", None)
    mixed = _fake_table() + [dict(row, task="ellipse") for row in _fake_table()]
    with pytest.raises(EtzdError, match="mixes tasks"):
        plot_sweep(mixed, "lambda", None)


def test_failed_save_leaves_no_file(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    def broken_savefig(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(Figure, "savefig", broken_savefig)
    with pytest.raises(KeyboardInterrupt):
        plot_sweep(_fake_table(), "lambda", tmp_path / "fig.png")
    assert list(tmp_path.iterdir()) == []


def test_overwrite_replaces_existing_file(tmp_path):
    out = tmp_path / "fig.png"
    out.write_bytes(b"old")
    plot_sweep(_fake_table(), "lambda", out, metrics=(("MAPE", "AAPE"),))
    _assert_png(out)
    _assert_no_temporaries(tmp_path)


def test_import_etzd_does_not_import_matplotlib():
    code = "import sys, etzd, etzd.plotting; sys.exit('matplotlib' in sys.modules)"
    src = str(Path(__file__).resolve().parents[1] / "src")
    assert subprocess.run([sys.executable, "-c", code], env={"PYTHONPATH": src}, check=False).returncode == 0
