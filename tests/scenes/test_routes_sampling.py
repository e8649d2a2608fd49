"""scenes.routes.sample_inside: the batched draw gives the point and the stream of one-at-a-time draws."""

import numpy as np
import pytest
import shapely

from scenes.routes import sample_inside


def _one_at_a_time(rng, region, bounds, tries):
    for _ in range(tries):
        q = rng.uniform((bounds[0], bounds[1]), (bounds[2], bounds[3]))
        if shapely.contains_xy(region, q[0], q[1]):
            return q
    return None


@pytest.mark.parametrize("tries", [1, 3, 16, 17, 50, 200])
def test_same_point_and_stream_as_one_at_a_time(tries):
    # an L-shaped corridor fills 19 % of its bounding box: many candidates miss, some calls find none
    region = shapely.Polygon([(0, 0), (10, 0), (10, 1), (1, 1), (1, 10), (0, 10)])
    shapely.prepare(region)
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    found = 0
    for _ in range(300):
        p, q = sample_inside(a, region, region.bounds, tries), _one_at_a_time(b, region, region.bounds, tries)
        assert (p is None) == (q is None)
        if p is not None:
            found += 1
            assert np.array_equal(p, q) and shapely.contains_xy(region, *p)
        assert a.bit_generator.state == b.bit_generator.state
    assert 0 < found and (tries > 3 or found < 300)


def test_none_when_the_region_misses_the_bounds():
    region = shapely.box(5.0, 5.0, 6.0, 6.0)
    rng = np.random.default_rng(1)
    assert sample_inside(rng, region, (0.0, 0.0, 1.0, 1.0), 40) is None
    ref = np.random.default_rng(1)
    ref.uniform(size=80)  # all 40 candidates (x, y) were drawn
    assert rng.bit_generator.state == ref.bit_generator.state


def _walk_one_at_a_time(rng, region, length, radius, start, heading, lead, leg, max_turn):
    """scenes.routes._walk as it was before its tries were batched: one draw and one test a try."""
    import math

    from scenes.routes import MAX_CORNER, _sample_point

    p = np.asarray(start, dtype=np.float64) if start is not None else _sample_point(rng, region)
    if p is None or not shapely.contains_xy(region, p[0], p[1]):
        return None
    pts = [p]
    fixed = heading is not None
    heading = float(heading) if fixed else rng.uniform(-math.pi, math.pi)
    total, first = 0.0, True
    shortest = 2.0 * radius * math.tan(MAX_CORNER / 2.0) + 0.1
    while total < length:
        for tries in range(60):
            if first:
                dh = 0.0 if fixed else rng.uniform(-math.pi, math.pi)
            else:
                wide = tries >= 40
                dh = rng.uniform(-MAX_CORNER, MAX_CORNER) if wide else rng.uniform(-max_turn, max_turn)
                if tries % 2 and not wide:
                    dh *= 0.15
                dh = max(-MAX_CORNER, min(MAX_CORNER, dh))
            h = heading + dh
            lo = max(leg[0], lead + shortest / 2.0, shortest) if first else max(leg[0], shortest)
            d = rng.uniform(lo, max(lo, leg[1]))
            q = p + d * np.array([math.cos(h), math.sin(h)])
            if shapely.contains(region, shapely.linestrings(np.array((p, q)))):
                break
        else:
            return None
        pts.append(q)
        total += d
        p, heading, first = q, h, False
    return np.array(pts)


@pytest.mark.parametrize("fixed", [False, True])
def test_walk_same_waypoints_and_stream_as_one_try_at_a_time(fixed):
    from scenes.routes import _walk

    # an L corridor (narrow: many tries fail, some walks give up) and a hall around a pillar
    regions = [
        shapely.Polygon([(0, 0), (30, 0), (30, 2), (2, 2), (2, 30), (0, 30)]),
        shapely.box(0, 0, 20, 12).difference(shapely.box(8, 4, 12, 8)),
    ]
    walks = gave_up = 0
    for region in regions:
        shapely.prepare(region)
        for seed in range(40):
            a, b = np.random.default_rng(seed), np.random.default_rng(seed)
            start = (1.0, 1.0) if fixed else None
            heading = 0.0 if fixed else None
            args = (region, 25.0, 0.6, start, heading, 1.5, (2.0, 10.0), np.radians(100.0))
            p, q = _walk(a, *args), _walk_one_at_a_time(b, *args)
            assert (p is None) == (q is None)
            if p is None:
                gave_up += 1
            else:
                walks += 1
                assert p.shape == q.shape and np.array_equal(p, q)
            assert a.bit_generator.state == b.bit_generator.state
    assert walks > 10 and gave_up > 0
