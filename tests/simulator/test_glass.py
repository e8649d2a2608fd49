"""Glass panes in the ray caster: returns from the pane, through it and mirror phantoms, with analytic or
shapely ground truth, and the outcome shares over many beams against the material's curve."""

from __future__ import annotations

import re

import numpy as np
import pytest
import shapely

from scenes import dump_scene, load_scene, make_scene
from scenes.kinds import KIND_CODE
from scenes.model import Circle, Glass, Polyline
from scenes.yamlio import scene_from_dict
from simulator import Simulator, frame_rng
from simulator.labels import static_mask
from simulator.raycast import scene_index
from simulator.render import render_png
from slamfd.core.errors import SceneError

from .util import render, scene, wall_x

PANE = KIND_CODE["glass"]
THROUGH = KIND_CODE["glass-through"]
PHANTOM = KIND_CODE["glass-phantom"]


def pane_x(d, glass, half=500.0):
    """A glass pane along the line x = d (world frame)."""
    return Polyline([[d, -half], [d, half]], reflectivity=1.0, kind="glass", glass=glass)


def fan(left=30.0, right=-30.0, resolution=1.0, **more):
    """One exact sensor at the origin; no grazing limit, long reach."""
    return dict(
        fov_left=left, fov_right=right, resolution=resolution, grazing_limit=90.0, range_at_10=200.0, **more
    )


def first_beam(f, angle=0.0):
    """Mask of the returns of the beam at ``angle`` (rad)."""
    return np.isclose(f.angle, angle, atol=1e-12)


def test_normal_incidence_returns_from_the_pane():
    # pane_return 1: at normal incidence cos**k = 1, so every draw returns from the pane
    sc = scene([pane_x(3.0, Glass(pane_return=1.0)), wall_x(7.0)], **fan())
    for seed in range(5):
        f = render(sc, seed=seed)
        m = first_beam(f)
        assert m.sum() == 1
        assert f.kind[m][0] == PANE and f.object[m][0] == 0
        assert abs(f.range[m][0] - 3.0) < 1e-12
        assert abs(f.incidence[m][0]) < 1e-7


def test_a_beam_through_the_pane_returns_the_wall_behind():
    # no pane return, no reflectance: at normal incidence Schlick's R is 0, so every beam passes
    sc = scene([pane_x(3.0, Glass(pane_return=0.0, reflectance=0.0)), wall_x(7.0, kind="wall")], **fan())
    f = render(sc, seed=1)
    m = first_beam(f)
    assert m.sum() == 1
    assert f.kind[m][0] == THROUGH and f.object[m][0] == 1  # the wall, seen through the pane
    assert abs(f.range[m][0] - 7.0) < 1e-12
    assert np.allclose(f.normal[m][0], [-1.0, 0.0]) and abs(f.incidence[m][0]) < 1e-7
    # off normal too, the through returns lie on the wall behind at 7 / cos(angle)
    t = f.kind == THROUGH
    assert t.sum() > 50
    assert np.allclose(f.range[t], 7.0 / np.cos(f.angle[t]), atol=1e-9)


def test_bounce_limit_one_the_second_pane_returns_the_beam():
    clear = Glass(pane_return=0.0, reflectance=0.0)
    sc = scene([pane_x(3.0, clear), pane_x(5.0, clear), wall_x(9.0)], **fan())
    f = render(sc)
    m = first_beam(f)
    # the beam passed the first pane; the second, after the bounce limit, returns it like a wall
    assert f.kind[m][0] == THROUGH and f.object[m][0] == 1 and abs(f.range[m][0] - 5.0) < 1e-12


def shapely_phantom(origin, d, pane, others, reach=500.0):
    """The mirror phantom's range along beam ``d`` from ``origin``: the beam's hit on ``pane`` (a shapely
    LineString), the direction reflected in it and the nearest hit of ``others`` along it, all by shapely;
    None when the beam misses the pane or the reflected ray hits nothing."""
    o = np.asarray(origin, dtype=float)
    beam = shapely.LineString([o, o + reach * d])
    h = beam.intersection(pane)
    if h.is_empty:
        return None
    h = np.asarray(h.coords[0])
    t1 = float(np.hypot(*(h - o)))
    e = np.diff(np.asarray(pane.coords), axis=0)[0]
    n = np.array([-e[1], e[0]]) / np.hypot(*e)
    r = d - 2.0 * np.dot(d, n) * n
    ray = shapely.LineString([h + 1e-9 * r, h + reach * r])
    hits = [ray.intersection(g) for g in others]
    dist = [
        min(np.hypot(*(np.asarray(p) - h)) for p in shapely.get_coordinates(x))
        for x in hits
        if not x.is_empty
    ]
    return (t1 + min(dist)) if dist else None


def test_a_mirror_phantom_lies_at_the_reflected_path_length_along_the_beam():
    # reflectance 1: Schlick's R is 1 at every angle, so every beam that meets the pane is reflected
    mirror = Glass(pane_return=0.0, reflectance=1.0)
    pane_pts = [[3.0, -4.0], [5.0, 4.0]]
    wall_pts = [[-10.0, 6.0], [10.0, 6.0]]
    back_pts = [[-3.0, -20.0], [-3.0, 20.0]]
    post = ([-1.0, 3.0], 0.5)
    static = [
        Polyline(pane_pts, 1.0, "glass", mirror),
        Polyline(wall_pts, 1.0, "wall"),
        Polyline(back_pts, 1.0, "wall"),
        Circle(post[0], post[1], 1.0, "pole"),
    ]
    sc = scene(static, **fan(60.0, -60.0, 0.5))
    f = render(sc)
    others = [
        shapely.LineString(wall_pts),
        shapely.LineString(back_pts),
        shapely.Point(post[0]).buffer(post[1], quad_segs=4096).exterior,
    ]
    pane = shapely.LineString(pane_pts)
    ph = f.kind == PHANTOM
    assert ph.sum() > 40
    assert not np.any(f.kind == PANE) and not np.any(f.kind == THROUGH)
    checked = 0
    for a, r, xy, obj in zip(f.angle, f.range, f.xy, f.object, strict=True):
        d = np.array([np.cos(a), np.sin(a)])
        want = shapely_phantom((0.0, 0.0), d, pane, others)
        if want is None:
            continue
        assert abs(r - want) < 1e-6, (a, r, want)
        assert f.kind[f.range == r][0] == PHANTOM
        # on the straight extension of the beam, behind the pane
        assert np.allclose(xy, r * d, atol=1e-9)
        assert shapely.LineString([[0, 0], xy]).crosses(pane)
        assert obj in (1, 2, 3)
        checked += 1
    assert (
        checked == ph.sum()
    )  # every phantom has its shapely reflection, and no beam that has one is missing


def test_phantom_normal_is_the_real_normal_mirrored_in_the_pane():
    # a pane on x = 3 and a wall on y = -4: the wall's image is the wall itself mirrored across x = 3
    mirror = Glass(pane_return=0.0, reflectance=1.0)
    sc = scene([pane_x(3.0, mirror), Polyline([[-50.0, -4.0], [2.9, -4.0]], 1.0, "wall")], **fan())
    f = render(sc)
    ph = f.kind == PHANTOM
    assert ph.sum() > 5
    # the phantom point is the mirror image of a point of the wall: y = -4, x = 6 - x_wall > 3
    assert np.allclose(f.xy[ph, 1], -4.0, atol=1e-9) and np.all(f.xy[ph, 0] > 3.0)
    assert np.allclose(f.normal[ph], [[0.0, 1.0]] * ph.sum(), atol=1e-12)  # facing the sensor, as the wall


def outcome_counts(sc, frames, lo, hi):
    """Per incidence bin of the beams in [lo, hi) rad, the counts of (pane, mirror, through) outcomes and
    of beams, over ``frames`` frames (independent streams)."""
    sim = Simulator(sc)
    edges = np.linspace(lo, hi, 7)
    counts = np.zeros((6, 3))
    n = np.zeros(6)
    for k in range(frames):
        f = sim.render(k, frame_rng(11, k), (0.0, 0.0, 0.0))
        a = np.abs(f.angle)
        b = np.digitize(a, edges) - 1
        for code, col in ((PANE, 0), (PHANTOM, 1), (THROUGH, 2)):
            m = (f.kind == code) & (b >= 0) & (b < 6)
            np.add.at(counts[:, col], b[m], 1)
    a = np.abs(sim.angles)
    b = np.digitize(a, edges) - 1
    ok = (b >= 0) & (b < 6)
    np.add.at(n, b[ok], frames)
    return counts, n, a[ok], b[ok]


def test_outcome_shares_follow_the_material_curve_within_binomial_tolerance():
    glass = Glass(pane_return=0.8, pane_angle_deg=20.0, reflectance=0.2)
    # pane on x = 2 (incidence = beam angle), a wall behind it and a wall behind the sensor for reflections
    static = [pane_x(2.0, glass), wall_x(6.0), wall_x(-6.0)]
    sc = scene(static, **fan(70.0, -70.0, 0.25))
    frames = 12
    counts, n, a, b = outcome_counts(sc, frames, 0.0, np.radians(69.0))
    pane, mirror, through = glass.probabilities(a)
    for j in range(6):
        m = b == j
        for col, p in enumerate((pane, mirror, through)):
            expect = frames * p[m].sum()
            sd = np.sqrt(frames * (p[m] * (1.0 - p[m])).sum())
            assert abs(counts[j, col] - expect) <= 4.0 * sd + 1.0, (j, col, counts[j, col], expect, sd)
    assert counts.sum() == n.sum()  # every beam has exactly one outcome: all three are seen
    # the curve: the pane returns near normal incidence, reflections take over at grazing
    assert counts[0, 0] > counts[0, 1] and counts[-1, 1] > counts[-1, 0]


def test_same_seed_same_outcomes_other_seed_other_outcomes():
    sc = scene([pane_x(2.0, Glass()), wall_x(6.0), wall_x(-6.0)], **fan(70.0, -70.0, 0.25))
    a, b, c = render(sc, seed=3), render(sc, seed=3), render(sc, seed=4)
    assert a.kind.tobytes() == b.kind.tobytes() and a.range.tobytes() == b.range.tobytes()
    assert a.kind.tobytes() != c.kind.tobytes()


def test_a_scene_without_glass_has_empty_glass_tables():
    idx = scene_index(scene([wall_x(5.0), Circle([2.0, 1.0], 0.3)]))
    assert idx.glass.shape == (0, 3)
    assert np.all(idx.object_glass == -1)
    idx = scene_index(scene([wall_x(5.0), pane_x(2.0, Glass(pane_angle_deg=20.0))]))
    assert idx.object_glass.tolist() == [-1, 0]
    assert np.allclose(idx.glass, [[0.9, np.log(2) / -np.log(np.cos(np.radians(20.0))), 0.1]])


def test_glass_returns_in_the_labels():
    # the pane is real static geometry; what is seen through it or in it is not counted as static
    assert static_mask([PANE, THROUGH, PHANTOM, KIND_CODE["wall"]]).tolist() == [True, False, False, True]


def test_material_curve_and_refusals():
    g = Glass(pane_return=0.8, pane_angle_deg=20.0, reflectance=0.2)
    pane, mirror, through = g.probabilities(np.radians([0.0, 20.0, 90.0]))
    assert np.allclose(pane, [0.8, 0.4, 0.0])
    assert np.allclose(mirror, [0.2 * 0.2, 0.6 * (0.2 + 0.8 * (1 - np.cos(np.radians(20.0))) ** 5), 1.0])
    assert np.allclose(pane + mirror + through, 1.0)
    for bad in (
        {"pane_return": 1.5},
        {"pane_angle_deg": 0.0},
        {"pane_angle_deg": 90.0},
        {"reflectance": -0.1},
    ):
        with pytest.raises(ValueError, match="glass"):
            Glass(**bad)
    with pytest.raises(ValueError, match="kind glass"):
        Polyline([[0, 0], [1, 0]], 0.5, "wall", Glass())
    with pytest.raises(ValueError, match="polylines only"):
        Circle([0, 0], 1.0, 0.5, "glass")
    assert Polyline([[0, 0], [1, 0]], 0.5, "glass").glass == Glass()  # kind glass: the default material


def test_a_glass_pane_round_trips_through_a_scene_file(tmp_path):
    sc = scene([pane_x(3.0, Glass(pane_return=0.7, pane_angle_deg=12.0, reflectance=0.25)), wall_x(7.0)])
    dump_scene(sc, tmp_path / "g.yaml")
    text = (tmp_path / "g.yaml").read_text()
    assert text.count("glass") == 2  # the pane's kind and its material; the wall has none
    back = load_scene(tmp_path / "g.yaml")
    assert back.static[0].glass == sc.static[0].glass and back.static[1].glass is None
    assert np.array_equal(render(back).range, render(sc).range)


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"kind": "wall", "glass": {}}, "static[0].glass: is the material of a pane: needs kind: glass"),
        ({"kind": "glass", "glass": {"reflectance": 1.5}}, "static[0].glass.reflectance: must be <= 1"),
        ({"kind": "glass", "glass": {"pane_angle_deg": 90}}, "static[0].glass.pane_angle_deg: must be < 90"),
        ({"kind": "glass", "glass": {"reflect": 0.1}}, "static[0].glass: unknown key"),
    ],
)
def test_scene_file_glass_refusals(entry, message):
    d = {
        "name": "g",
        "static": [{"type": "polyline", "points": [[1, -1], [1, 1]], **entry}],
        "trajectory": {"type": "line", "start": [0, 0, 0]},
    }
    with pytest.raises(SceneError, match=re.escape(message)):
        scene_from_dict(d, "g.yaml")
    d["static"] = [{"type": "circle", "center": [1, 1], "radius": 0.2, "kind": "glass"}]
    with pytest.raises(SceneError, match=re.escape("static[0].kind: glass is a material of polylines only")):
        scene_from_dict(d, "g.yaml")


@pytest.mark.slow
def test_office_panes_lie_on_its_walls_and_glass_0_has_none():
    plain = make_scene("office", seed=2, glass=0.0)
    glazed = make_scene("office", seed=2)
    assert not any(o.kind == "glass" for o in plain.static)
    panes = [o for o in glazed.static if o.kind == "glass"]
    assert len(panes) > 5 and all(o.glass is panes[0].glass for o in panes)  # one material a floor
    walls = shapely.union_all([shapely.LineString(o.points) for o in plain.static if o.kind == "wall"])
    for o in panes:
        assert walls.distance(shapely.Point(o.points[0])) < 1e-9
        assert walls.distance(shapely.Point(o.points[1])) < 1e-9
        assert shapely.LineString(o.points).difference(walls.buffer(1e-9)).length < 1e-9
    # the glass goes on the walls: the rest of the floor is that of the seed
    rest = [o for o in glazed.static if o.kind not in ("wall", "glass")]
    rest0 = [o for o in plain.static if o.kind != "wall"]
    assert len(rest) == len(rest0)
    assert all(np.array_equal(a.points, b.points) for a, b in zip(rest, rest0, strict=True))
    wall_len = sum(shapely.LineString(o.points).length for o in glazed.static if o.kind in ("wall", "glass"))
    assert (
        abs(wall_len - sum(shapely.LineString(o.points).length for o in plain.static if o.kind == "wall"))
        < 1e-6
    )


def test_random_indoor_world_glass_is_drawn_last():
    plain = make_scene("random-world", seed=1, variant="indoor", glass=0.0)
    glazed = make_scene("random-world", seed=1, variant="indoor")
    assert not any(o.kind == "glass" for o in plain.static) and "glass" not in plain.params["features"]
    assert any(o.kind == "glass" for o in glazed.static) and "glass" in glazed.params["features"]
    assert np.array_equal(plain.trajectory.points, glazed.trajectory.points)
    assert len(plain.mobile) == len(glazed.mobile)


def test_render_draws_panes_and_glass_returns(tmp_path):
    mirror = Glass(pane_return=0.3, reflectance=0.5)
    sc = scene([pane_x(3.0, mirror, half=6.0), wall_x(7.0), wall_x(-4.0)], **fan(80.0, -80.0, 0.5))
    axes = []
    render_png(sc, tmp_path / "g.png", overlay=lambda ax, f, tw: axes.append(ax))
    (ax,) = axes
    bands = [c for c in ax.collections if c.get_label() == "glass pane"]
    assert len(bands) == 1 and bands[0].get_linewidths()[0] == 5.0
    legend = [t.get_text().split(" (")[0] for t in ax.get_legend().get_texts()]
    assert {"glass pane", "glass", "glass-through", "glass-phantom"} <= set(legend)
    assert (tmp_path / "g.png").stat().st_size > 0
