"""The scan-shape descriptors on analytic scenes: a corridor, a ring, a roundabout's island, a pole row,
a static world and a world that moved."""

from __future__ import annotations

import math

import numpy as np
import pytest

from detector.scanshape import (
    GAP_CAP,
    GAP_FLOOR,
    ROTATION_LEVER,
    SCANSHAPE_NAMES,
    ambiguity_settings,
    expected_odometry_error,
    odometry_gap,
    scan_information,
    scanshape_descriptors,
    self_ambiguity,
    worst_direction_crb,
)
from slamfd.core.observability import fisher_information
from slamfd.core.poses import compose, inverse_transform


def _wall(x0, y0, x1, y1, step=0.05):
    n = int(math.hypot(x1 - x0, y1 - y0) / step) + 1
    t = np.linspace(0.0, 1.0, n)
    return np.c_[x0 + t * (x1 - x0), y0 + t * (y1 - y0)]


def _circle(cx, cy, r, n):
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.c_[cx + r * np.cos(a), cy + r * np.sin(a)]


def _noisy(xy, seed=0, sigma=0.005):
    return xy + np.random.default_rng(seed).normal(0.0, sigma, xy.shape)


def test_a_straight_corridor_leaves_translation_along_it_free():
    xy = _noisy(np.vstack([_wall(-40, 3, 40, 3), _wall(-40, -3, 40, -3)]))
    info = scan_information(xy)
    lam, vec = np.linalg.eigh(info)
    assert lam[0] < 1e-3 * lam[1]  # along the corridor: (almost) no information
    assert abs(vec[0, 0]) > 0.99  # and that direction is x
    sigma, direction = worst_direction_crb(info)
    assert sigma > 10.0 and abs(direction[0]) > 0.99
    # a closed room constrains every direction
    room = _noisy(
        np.vstack(
            [_wall(-10, 3, 10, 3), _wall(-10, -3, 10, -3), _wall(-10, -3, -10, 3), _wall(10, -3, 10, 3)]
        )
    )
    assert worst_direction_crb(scan_information(room))[0] < 0.01


def test_a_ring_around_the_sensor_leaves_the_rotation_free():
    xy = _noisy(_circle(0.0, 0.0, 10.0, 1200))
    sigma, direction = worst_direction_crb(scan_information(xy))
    assert sigma > 10.0
    assert abs(direction[2]) > 0.99  # the free direction is the yaw


def test_concentric_arcs_leave_the_rotation_about_their_centre_free():
    # a curved road: two arcs of radius 20 and 30 m about (0, 25), the sensor between them. A rotation
    # about the centre c moves no surface: the direction (c_y, -c_x, 1) in (x, y, yaw)
    c = np.array([0.0, 25.0])
    a = np.linspace(-0.5 * math.pi - 0.8, -0.5 * math.pi + 0.8, 1500)
    normals = np.tile(np.c_[np.cos(a), np.sin(a)], (2, 1))
    xy = np.vstack([c + r * np.c_[np.cos(a), np.sin(a)] for r in (20.0, 30.0)])
    expected = np.array([c[1], -c[0], ROTATION_LEVER])  # in (x, y, lever * yaw)
    expected /= np.linalg.norm(expected)
    exact = fisher_information(xy, normals, np.zeros(len(xy)), sigma_r=0.03)
    sigma, direction = worst_direction_crb(exact)
    assert sigma > 100.0 and abs(float(direction @ expected)) > 0.999
    # neither per-axis reading sees it: the yaw alone and the translation alone are well determined
    assert exact[2, 2] > 1e6 * np.linalg.eigvalsh(exact)[0]
    assert np.linalg.eigvalsh(exact[:2, :2])[0] > 1e6 * np.linalg.eigvalsh(exact)[0]
    # from normals estimated on a noisy scan: the same direction, five times worse than a closed room
    est = scan_information(_noisy(xy))
    sigma_est, direction_est = worst_direction_crb(est)
    assert abs(float(direction_est @ expected)) > 0.99
    room = _noisy(
        np.vstack(
            [_wall(-10, 3, 10, 3), _wall(-10, -3, 10, -3), _wall(-10, -3, -10, 3), _wall(10, -3, 10, 3)]
        )
    )
    assert sigma_est > 5.0 * worst_direction_crb(scan_information(room))[0]


def test_a_regular_pole_row_has_a_secondary_minimum_at_its_pitch():
    pitch = 2.0
    poles = np.vstack([_circle(x, 4.0, 0.1, 24) for x in np.arange(-30.0, 30.1, pitch)])
    residual, offset = self_ambiguity(poles)
    assert residual < 0.1
    assert abs(abs(offset[0]) - pitch) < 1e-9 and abs(offset[1]) < 1e-9
    # poles farther apart than the window: no shift fits; an irregular scene likewise
    wide = np.vstack([_circle(x, 4.0, 0.1, 24) for x in np.arange(-30.0, 30.1, 6.0)])
    assert self_ambiguity(wide)[0] > 0.9
    rng = np.random.default_rng(3)
    clutter = np.vstack([_circle(x, y, 0.3, 30) for x, y in rng.uniform(-20, 20, (40, 2))])
    assert self_ambiguity(clutter)[0] > 0.5


def test_a_corridor_is_ambiguous_along_itself_and_a_room_is_not():
    corridor = np.vstack([_wall(-40, 3, 40, 3), _wall(-40, -3, 40, -3)])
    residual, offset = self_ambiguity(corridor)
    assert residual < 0.05 and abs(offset[1]) < 1e-9 and abs(offset[0]) > 0.5
    # a square room: a shift along one pair of walls leaves the other pair (half of the points) unmatched
    room = np.vstack([_wall(-4, 4, 4, 4), _wall(-4, -4, 4, -4), _wall(-4, -4, -4, 4), _wall(4, -4, 4, 4)])
    assert self_ambiguity(room)[0] > 0.4


def test_the_ambiguity_lengths_follow_the_window_and_the_car_keeps_the_defaults():
    from simulator.labels import PRIOR_WINDOW

    car = 130.0 / 3.6 * 0.08  # the car platform's window, as scanshape_descriptors derives it
    for travel in (0.0, 0.8, 2.5, 6.0):  # any step, also beyond the window
        assert ambiguity_settings(car, travel, sigma_r=0.05) == {"window": car, "far": 0.5}
    # the indoor robot's 0.12 m window: far is half of it, the lattice a quarter of far, cap and cell
    # shrink with far (the cap not below 4 range-noise deviations)
    s = ambiguity_settings(0.12, 0.0, sigma_r=0.0)
    assert s == pytest.approx({"window": 0.12, "far": 0.06, "step": 0.015, "cap": 0.036, "voxel": 0.024})
    assert ambiguity_settings(0.12, 0.0, sigma_r=0.02)["cap"] == pytest.approx(0.08)
    # the window covers 1.25 odometry steps, up to the car prior: far reaches the label's 0.5 m at 0.8 m
    assert ambiguity_settings(0.12, 0.2)["window"] == pytest.approx(0.25)
    assert ambiguity_settings(0.12, 1.0) == {"window": pytest.approx(1.25), "far": 0.5}
    assert ambiguity_settings(0.12, 5.0)["window"] == PRIOR_WINDOW
    # far is at least three of the indoor odometry's expected errors at every step up to 3 m
    for travel in np.linspace(0.0, 3.0, 31):
        far = ambiguity_settings(0.12, travel)["far"]
        assert far >= 3.0 * expected_odometry_error([travel, 0.0, 0.0], 0.05, 0.02)[0] - 1e-12


def _stepping(world, travel, seed):
    """Two noisy scans of ``world`` (1 cm), the second ``travel`` m along x: scans and odometry."""
    rng = np.random.default_rng(seed)
    poses = np.array([[0.0, 0.0, 0.0], [travel, 0.0, 0.0]])
    return [inverse_transform(p, world) + rng.normal(0.0, 0.01, world.shape) for p in poses], poses


@pytest.mark.parametrize("travel", [0.0, 0.15, 1.0])
def test_an_indoor_robot_sees_a_corridor_ambiguous_and_a_room_not(travel):
    """With the indoor robot's 0.12 m window the column was 1 on every scan (its far distance 0.5 m lay
    outside the window); now a corridor fits itself along its length and a room does not, at a step
    of 0 (turning in place), 0.15 m (the simulated robot) and 1 m (a logged robot's)."""
    from scenes.profiles import PLATFORMS

    corridor = np.vstack([_wall(-40, 1.5, 40, 1.5), _wall(-40, -1.5, 40, -1.5)])
    room = np.vstack([_wall(-3, 3, 3, 3), _wall(-3, -3, 3, -3), _wall(-3, -3, -3, 3), _wall(3, -3, 3, 3)])
    indoor = PLATFORMS["indoor-robot"]
    for seed in range(2):
        c = scanshape_descriptors(*_stepping(corridor, travel, seed), platform=indoor, sigma_r=0.01)[1, 2]
        r = scanshape_descriptors(*_stepping(room, travel, seed), platform=indoor, sigma_r=0.01)[1, 2]
        assert c < 0.3 and r > 0.5 and r > 2.0 * c


def test_the_car_ambiguity_column_is_the_fixed_default_search_at_every_step():
    """The car's column is what it was before the window followed the step: self_ambiguity's defaults
    in the car's 2.89 m window, also for steps beyond it (the shipped car model reads it)."""
    from slam.match import relative

    world = _room_world()
    poses = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.02], [3.5, 0.3, 0.05], [9.5, 0.3, 0.05]])
    scans = [inverse_transform(p, world) for p in poses]
    out = scanshape_descriptors(scans, poses)  # the car platform
    for k in range(1, len(poses)):
        inc = relative(poses[k - 1], poses[k])  # the step in the previous scan's frame
        kappa = float(inc[2]) / math.hypot(inc[0], inc[1])
        assert out[k, 2] == self_ambiguity(scans[k], window=130.0 / 3.6 * 0.08, kappa=kappa)[0]


def test_the_odometry_gap_is_in_units_of_the_odometry_error():
    inc = np.array([2.0, 0.0, 0.1])
    st, sy = expected_odometry_error(inc, 0.01, 0.001, 0.05)
    assert st == pytest.approx(GAP_FLOOR[0] + 0.02) and sy == pytest.approx(GAP_FLOOR[1] + 0.002 + 0.005)
    assert odometry_gap(inc + [3 * st, 0.0, 0.0], inc, 0.01, 0.001, 0.05) == pytest.approx(3.0)
    assert odometry_gap(inc + [0.0, 0.0, -2 * sy], inc, 0.01, 0.001, 0.05) == pytest.approx(2.0)


def _room_world():
    walls = [_wall(-20, -8, 20, -8), _wall(-20, 8, 20, 8), _wall(-20, -8, -20, 8), _wall(20, -8, 20, 8)]
    walls += [_circle(5.0, 3.0, 0.5, 60), _circle(-6.0, -4.0, 0.8, 80), _wall(-3, 2, 2, 5)]
    return np.vstack(walls)


def test_a_static_world_disagrees_with_the_odometry_by_its_noise_and_a_moved_one_by_far_more():
    world = _room_world()
    poses = np.array([[0.0, 0.0, 0.0], [1.5, 0.2, 0.03]])
    scans = [_noisy(inverse_transform(p, world), seed=k) for k, p in enumerate(poses)]
    sigma_t = GAP_FLOOR[0] + 0.01 * math.hypot(1.5, 0.2)
    odom = np.array([poses[0], compose(poses[1], [0.0, sigma_t, 0.0])])  # one expected error off, sideways
    gap = scanshape_descriptors(scans, odom)[1, 0]
    assert 0.5 < gap < 1.5
    # the whole world moved 1 m between the scans (a convoy filling the view): the registration follows
    # it, the odometry does not
    moved = world + [1.0, 0.0]
    scans2 = [scans[0], _noisy(inverse_transform(poses[1], moved), seed=1)]
    assert scanshape_descriptors(scans2, np.array([poses[0], poses[1]]))[1, 0] > 20.0


def test_the_descriptors_of_a_sequence():
    world = _room_world()
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    scans = [inverse_transform(p, world) for p in poses]
    out = scanshape_descriptors(scans, poses, sequence=[0, 0, 1])
    assert out.shape == (3, len(SCANSHAPE_NAMES))
    assert out[0, 0] == 0.0 and out[2, 0] == 0.0  # the first frame of each sequence
    assert out[1, 0] < 1.0
    np.testing.assert_array_equal(out, scanshape_descriptors(scans, poses, sequence=[0, 0, 1]))
    with pytest.raises(Exception, match="3 scans need 3 odometry poses"):
        scanshape_descriptors(scans, poses[:2])


def test_an_empty_scan_gets_the_gap_cap_and_the_frame_after_it_starts_again():
    # the frame after an empty one has nothing to register onto: like a first frame, not a disagreement
    # (a gap at the cap would trip the car model's odometry rule on a good scan)
    world = _room_world()
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    scans = [inverse_transform(p, world) for p in poses]
    scans[1] = np.zeros((0, 2))
    gap = scanshape_descriptors(scans, poses)[:, 0]
    assert gap[0] == 0.0 and gap[1] == GAP_CAP and gap[2] == 0.0
    assert gap[3] < 1.0


def test_describe_stores_them_and_the_learning_set_reads_them(tmp_path, capsys):
    from detector.learn.data import dataset_scanshape, load_learning_set, stored_scanshape
    from simulator.factory import generate
    from slamfd.cli import main as cli_main
    from slamfd.core.dataset import open_dataset
    from tests.common import TINY_SPEC

    # tests.common's two sequences, shortened to 3 and 2 frames: each frame's descriptors cost about 0.1 CPU-s
    # and are computed twice here (the expected ones and describe's)
    frames = (3, 2)
    short = [{**s, "frames": n} for s, n in zip(TINY_SPEC["sequences"], frames, strict=True)]
    spec = {**TINY_SPEC, "sequences": short}
    path = tmp_path / "tiny.h5"
    generate(spec, path, progress=False)
    with open_dataset(path) as ds:
        assert stored_scanshape(ds) is None
        expected = scanshape_descriptors(
            [xy for _, b in ds.iter_scans(batch=64) for xy in b],
            np.asarray(ds.frames["odom"]),
            np.asarray(ds.frames["sequence"]),
            sigma_r=0.04,  # the stored Lux range noise
        )
    assert cli_main(["describe", str(path), "--no-registration", "--no-physics", "--scanshape"]) == 0
    assert "and the scan-shape descriptors" in capsys.readouterr().out
    with open_dataset(path) as ds:
        assert tuple(ds.descriptors.names)[-3:] == SCANSHAPE_NAMES
        np.testing.assert_array_equal(stored_scanshape(ds), expected)
        np.testing.assert_array_equal(dataset_scanshape(ds), expected)
    ls = load_learning_set(path, columns="physics-reg-shape")
    assert ls.columns[-3:] == SCANSHAPE_NAMES and len(ls.columns) == 12
    np.testing.assert_array_equal(ls.X[:, -3:], expected)
    # the first frame of each sequence has nothing to disagree with
    assert len(expected) == sum(frames) and np.all(expected[np.r_[0, frames[0]], 0] == 0.0)


@pytest.mark.parametrize("seed", range(6))
def test_the_grid_nearest_neighbours_are_the_kd_trees_to_the_bit(seed):
    """The ambiguity's capped nearest-neighbour distances (a grid of cells of the cap's side) equal
    scipy's cKDTree with ``distance_upper_bound`` then the cap, float for float, with ties, points on cell
    edges, far coordinates and queries beyond the cap."""
    from scipy.spatial import cKDTree

    from slamfd.core.clustering import cell_grid, nearest_in_cells

    rng = np.random.default_rng(seed)
    cap = (0.3, 0.05, 1.0)[seed % 3]
    pts = rng.normal(size=(int(rng.integers(1, 300)), 2)) * (0.5, 20.0, 5e4)[seed % 3]
    if seed % 2:
        pts = np.round(pts / cap) * cap  # points on the cells' edges, and duplicates
    q = pts[rng.integers(0, len(pts), 1500)] + rng.normal(size=(1500, 2)) * 2 * cap
    q[::7] = np.round(q[::7] / cap) * cap
    want, _ = cKDTree(pts).query(q, distance_upper_bound=cap)
    got = nearest_in_cells(q[:, 0].copy(), q[:, 1].copy(), *cell_grid(pts, cap))
    assert np.array_equal(np.minimum(got, cap), np.minimum(want, cap))
    assert (got[want < cap] == want[want < cap]).all() and (got[want == np.inf] >= cap).all()
