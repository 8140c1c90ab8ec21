"""Figures: they are written, atomically, deterministically, with points at infinity as arrows."""

from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from rbcad import RbcadError, ShapeError, circles, plot


@pytest.mark.slow
def test_png_and_svg_are_written_and_deterministic(tmp_path: Path) -> None:
    for suffix in ("png", "svg"):
        a = plot.save(plot.curve_figure(circles.quartic_circle(), title="quartic"), tmp_path / f"a.{suffix}")
        b = plot.save(plot.curve_figure(circles.quartic_circle(), title="quartic"), tmp_path / f"b.{suffix}")
        assert a.read_bytes() == b.read_bytes() and a.stat().st_size > 1000
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "a.svg", "b.png", "b.svg"]  # no temporary left


def test_points_at_infinity_are_drawn_as_arrows() -> None:
    fig = plot.curve_figure(circles.quartic_circle())
    arrows = [t for t in fig.axes[0].texts if getattr(t, "arrow_patch", None) is not None]
    assert len(arrows) == 2  # rows 1 and 3 have weight 0
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert "w=0.3333" in labels and sum("w=0 (∞)" in s for s in labels) == 2


def test_speed_figure_and_spline(tmp_path: Path) -> None:
    plot.save(plot.speed_figure(circles.circle(6)), tmp_path / "speed.png")
    plot.save(plot.curve_figure(circles.quadratic_circle(3)), tmp_path / "q.png")


def test_bad_paths(tmp_path: Path) -> None:
    with pytest.raises(ShapeError, match=".png or .svg"):
        plot.save(plot.curve_figure(circles.quadratic_arc(1.0)), tmp_path / "x.jpg")
    with pytest.raises(RbcadError, match="does not exist"):
        plot.save(plot.curve_figure(circles.quadratic_arc(1.0)), tmp_path / "missing" / "x.png")
    with pytest.raises(ShapeError, match="planar"):
        plot.curve_figure(circles.quadratic_arc(1.0).place())
