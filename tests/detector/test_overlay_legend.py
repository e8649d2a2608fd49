"""``slamfd render --detector``: every legend entry (kinds of the returns, detector classes, the trajectory)
can be told apart from every other one, by its colour (at least 20 CIE76 units apart) or by its marker."""

from __future__ import annotations

import matplotlib
import matplotlib.colors as mcolors
import numpy as np
import pytest

matplotlib.use("Agg")

from detector.characterize import CLASS_NAMES  # noqa: E402
from detector.overlay import CLASS_COLORS, draw  # noqa: E402
from scenes import make_scene  # noqa: E402
from simulator.render import KIND_COLORS, render_png  # noqa: E402

MIN_DELTA_E = 20.0


def lab(color) -> np.ndarray:
    """CIE L*a*b* (D65) of a matplotlib colour."""
    rgb = np.array(mcolors.to_rgb(color))
    rgb = np.where(rgb > 0.04045, ((rgb + 0.055) / 1.055) ** 2.4, rgb / 12.92)
    m = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    xyz = m @ rgb / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > 216 / 24389, np.cbrt(xyz), (24389 / 27 * xyz + 16) / 116)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def test_lab_of_known_colours():
    assert np.allclose(lab("white"), [100, 0, 0], atol=0.05)
    assert np.allclose(lab("black"), [0, 0, 0], atol=1e-9)
    assert np.allclose(lab("red"), [53.24, 80.09, 67.20], atol=0.1)  # the textbook sRGB red


def test_every_kind_and_class_colour_is_far_from_every_other():
    colors = {f"kind {k}": c for k, c in KIND_COLORS.items()}
    colors.update({f"class {n}": c for n, c in zip(CLASS_NAMES, CLASS_COLORS, strict=True)})
    names = list(colors)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            d = np.linalg.norm(lab(colors[a]) - lab(colors[b]))
            assert d >= MIN_DELTA_E, f"{a} ({colors[a]}) and {b} ({colors[b]}) are {d:.1f} apart"


def _legend_entries(ax) -> dict:
    """label -> (kind of handle, colour, marker or line style) of every labelled artist of ``ax``."""
    out = {}
    for coll in ax.collections:
        label = coll.get_label()
        if label and not label.startswith("_"):
            verts = coll.get_paths()[0].vertices
            out[label] = ("marker", tuple(coll.get_facecolor()[0][:3]), tuple(np.round(verts, 3).ravel()))
    for line in ax.lines:
        label = line.get_label()
        if label and not label.startswith("_"):
            out[label] = ("line", mcolors.to_rgb(line.get_color()), line.get_linestyle())
    return out


@pytest.mark.parametrize("family", ["repetitive-poles", "urban"])
def test_render_detector_legend_entries_are_distinguishable(family, tmp_path, monkeypatch):
    drawn_on = []

    def overlay(ax, frame, tw):
        drawn_on.append(ax)  # the figure's one axes, which render_png finishes (legend) and saves
        return draw(ax, frame, tw)

    render_png(make_scene(family, seed=0), tmp_path / "f.png", seed=0, frame=0, overlay=overlay)
    (ax,) = drawn_on[0].figure.axes
    entries = _legend_entries(ax)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert set(legend) == set(entries)
    if family == "repetitive-poles":  # the pair of the issue: a kind and a class, once both orange
        assert any(t.startswith("pole") for t in legend) and "circle-arc" in legend
    names = list(entries)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            (ka, ca, ma), (kb, cb, mb) = entries[a], entries[b]
            far = np.linalg.norm(lab(ca) - lab(cb)) >= MIN_DELTA_E
            assert far or ka != kb or ma != mb, f"legend entries {a!r} and {b!r} look the same"
            assert far or ka != kb, f"legend entries {a!r} and {b!r} differ only by marker"
