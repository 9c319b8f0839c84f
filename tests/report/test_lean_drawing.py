"""The plot worker's two shortcuts in matplotlib's drawing give matplotlib's own results.

:func:`jacolab.report.plot_worker.copy_named_marker` and
:func:`jacolab.report.plot_worker.draw_glyphs` are called directly here against matplotlib's
own code (nothing is patched in this process); that the worker, which installs them, writes the
same files as this process is tested in test_plot_worker.py.
"""

from __future__ import annotations

import copy

import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.font_manager import FontProperties
from matplotlib.markers import MarkerStyle

from jacolab.report.plot_worker import copy_named_marker, draw_glyphs

pytestmark = pytest.mark.skipif(not matplotlib.__version__.startswith("3.11."),
                                reason="mirrors matplotlib 3.11's code; other versions unpatched")

NAMED = [m for m in MarkerStyle.markers if not (isinstance(m, str) and m.startswith("$"))]


def _state(marker: MarkerStyle) -> tuple[object, ...]:
    alt = marker.get_alt_path()
    alt_transform = marker._alt_transform  # type: ignore[attr-defined]
    return (marker.get_marker(), marker.get_fillstyle(), marker.get_joinstyle(),
            marker.get_capstyle(), marker.is_filled(), marker.get_snap_threshold(),
            marker.get_path().vertices.tolist(), marker.get_path().codes is None
            or marker.get_path().codes.tolist(), marker.get_transform().get_matrix().tolist(),
            None if alt is None else alt.vertices.tolist(),
            None if alt_transform is None else alt_transform.get_matrix().tolist())


@pytest.mark.parametrize("fillstyle", MarkerStyle.fillstyles)
def test_a_named_marker_built_from_its_name_equals_matplotlibs_deep_copy(fillstyle: str) -> None:
    for name in NAMED:
        source = MarkerStyle(name, fillstyle=fillstyle, capstyle="round", joinstyle="bevel")
        reference = MarkerStyle(source)  # matplotlib's copy (copy.deepcopy of its attributes)
        built = MarkerStyle.__new__(MarkerStyle)
        assert copy_named_marker(built, source, MarkerStyle._set_marker), name
        assert _state(built) == _state(reference) == _state(source), (name, fillstyle)


def test_markers_it_does_not_copy_are_left_to_matplotlib() -> None:
    from matplotlib.transforms import Affine2D

    blank = MarkerStyle.__new__(MarkerStyle)
    for source in (MarkerStyle("o", transform=Affine2D().rotate_deg(30)),
                   MarkerStyle("$x$"), MarkerStyle(np.array([[0.0, 0.0], [1.0, 1.0]])),
                   "o"):
        before = copy.copy(blank.__dict__)
        assert copy_named_marker(blank, source, MarkerStyle._set_marker) is False
        assert blank.__dict__ == before


@pytest.mark.parametrize("angle", [0.0, 90.0, 33.0])
@pytest.mark.parametrize("antialiased", [True, False])
def test_glyphs_drawn_with_one_matrix_per_string_are_matplotlibs_pixels(
    angle: float, antialiased: bool
) -> None:
    prop = FontProperties(size=9.5)
    strings = ["sigma_min = 0.013 m/s", "\N{GREEK SMALL LETTER OMEGA}x -7.5 [deg]"]

    def render(draw: object) -> np.ndarray:
        renderer = RendererAgg(320, 240, 110)
        gc = renderer.new_gc()
        gc.set_antialiased(antialiased)
        for k, s in enumerate(strings):
            font = renderer._prepare_font(prop)
            items = font._layout(s, flags=matplotlib.backends.backend_agg.get_hinting_flag())
            size = prop.get_size_in_points()
            glyphs = [(item.ft_object, size, item.glyph_index, 0.2 * k, 1.0 - 0.1 * k,
                       item.x, item.y) for item in items]  # a slant and a stretch too
            if draw is None:
                renderer._draw_text_glyphs_and_boxes(gc, 40.0, 80.0 + 60 * k, angle, glyphs,
                                                     [])
            else:
                draw_glyphs(renderer, gc, 40.0, 80.0 + 60 * k, angle, glyphs)
        return np.asarray(renderer.buffer_rgba()).copy()

    expected = render(None)
    assert expected[..., 3].any()  # something was drawn
    assert np.array_equal(render(draw_glyphs), expected)
