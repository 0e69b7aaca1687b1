"""A reproduction's figures saved by a forked process: the same files as saved in this process, a bad
target refused at once, the rendering's error raised here, text with mathtext and several fonts."""

from __future__ import annotations

import os

import pytest
from matplotlib.figure import Figure

from etzd.errors import OutputError
from etzd.paper._figures import BackgroundFigures
from etzd.plotting import save_figure

pytestmark = pytest.mark.skipif(not BackgroundFigures.available(), reason="no fork here")


def _figure(title: str) -> Figure:
    fig = Figure(figsize=(3, 2), layout="constrained")
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [1, 0, 2], label=r"$\lambda = 50$, $\gamma$")
    ax.set_title(title)
    ax.set_xlabel(r"$t$ (s) and $\|e\|_\infty$")
    ax.legend()
    return fig


def test_the_files_are_those_saved_here(tmp_path):
    figures = BackgroundFigures()
    names = []
    for i in range(4):  # this process draws text while the forked one renders the previous figure
        names += [p.name for p in figures.save(_figure(f"figure {i}"), tmp_path / f"bg{i}", ("png", "svg"))]
        save_figure(_figure(f"figure {i}"), tmp_path / f"here{i}", ("png",))
    figures.wait()
    assert names == [f"bg{i}.{fmt}" for i in range(4) for fmt in ("png", "svg")]
    for i in range(4):
        assert (tmp_path / f"bg{i}.png").read_bytes() == (tmp_path / f"here{i}.png").read_bytes()
        assert (tmp_path / f"bg{i}.svg").read_text().rstrip().endswith("</svg>")
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")]  # no temporary file left


def test_a_bad_target_is_refused_before_anything_is_rendered(tmp_path):
    (tmp_path / "fig.svg").mkdir()
    figures = BackgroundFigures()
    with pytest.raises(OutputError, match="fig.svg"):
        figures.save(_figure("x"), tmp_path / "fig", ("png", "svg"))
    assert not (tmp_path / "fig.png").exists()
    with pytest.raises(Exception, match="formats"):
        figures.save(_figure("x"), tmp_path / "other", ("gif",))


class _Boom(Exception):
    pass


def test_the_renderings_error_is_raised_here(tmp_path):
    fig = _figure("x")

    def draw(renderer):
        raise _Boom("drawing failed")

    fig.axes[0].lines[0].draw = draw
    figures = BackgroundFigures()
    figures.save(fig, tmp_path / "bad", ("png",))
    with pytest.raises(_Boom, match="drawing failed"):
        figures.wait()
    figures.wait()  # reported once
    figures.save(_figure("y"), tmp_path / "good", ("png",))
    figures.wait()
    assert (tmp_path / "good.png").is_file()


def test_the_next_figure_raises_the_previous_ones_error(tmp_path):
    fig = _figure("x")
    fig.axes[0].lines[0].draw = lambda renderer: (_ for _ in ()).throw(_Boom("first"))
    figures = BackgroundFigures()
    figures.save(fig, tmp_path / "bad", ("png",))
    with pytest.raises(_Boom, match="first"):
        figures.save(_figure("y"), tmp_path / "next", ("png",))
