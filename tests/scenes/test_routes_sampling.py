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
