"""Label signals of real logs: estimated normals, and agreement with the simulator's own signals."""

from __future__ import annotations

import numpy as np
import pytest

from realdata.labels import RealLabelConfig, label_signals
from scenes import make_scene
from simulator.labels import SIGMA_CAP, default_rule, labeled_frames
from slamfd.core.observability import estimate_normals, estimated_crb

#: The car's settings, so that a simulated sequence "imported as a log" is labeled like the simulator does.
CAR = RealLabelConfig(
    sigma_r=0.04,
    map_distance=4.0,
    map_frames=5,
    max_speed=36.1,
    max_window=2.89,
    period=0.08,
    match_downsampling=0.4,
    match_voxel=2.0,
    match_max_correspondence=1.0,
)


def test_normals_of_a_wall_and_a_circle_are_exact_up_to_noise():
    rng = np.random.default_rng(0)
    x = np.linspace(-10, 10, 400)
    wall = np.c_[x, 3.0 + rng.normal(0, 0.01, x.size)]
    n, beta, var = estimate_normals(wall)
    ok = np.isfinite(beta)
    assert ok.mean() > 0.95
    np.testing.assert_allclose(np.abs(n[ok, 1]), 1.0, atol=1e-3)  # along y, within 2.6 degrees
    np.testing.assert_allclose(beta[ok], np.arctan2(np.abs(x[ok]), 3.0), atol=0.05)  # incidence from origin
    assert np.all(var[ok] < 1e-4)  # the angle variance of a fit over ~40 returns with 1 cm noise
    a = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    circle = np.c_[5 + 4 * np.cos(a), 4 * np.sin(a)]  # radius 4: flat enough over 2 m neighbourhoods
    n, beta, _ = estimate_normals(circle)
    ok = np.isfinite(beta)
    radial = np.c_[np.cos(a), np.sin(a)]
    assert ok.mean() > 0.9
    np.testing.assert_allclose(np.abs(np.sum(n[ok] * radial[ok], axis=1)), 1.0, atol=1e-3)


def test_too_few_returns_have_no_normal_and_no_information():
    n, beta, _ = estimate_normals(np.array([[1.0, 0.0], [1.0, 0.1]]))
    assert np.isnan(n).all() and np.isnan(beta).all()
    out = label_signals([np.zeros((0, 2)), np.zeros((0, 2))], np.zeros((2, 3)), np.zeros((2, 3)))
    np.testing.assert_array_equal(out["crb_sigma_xy"], [SIGMA_CAP, SIGMA_CAP])


def test_the_estimated_bound_of_a_corridor_is_unbounded_along_it():
    rng = np.random.default_rng(1)
    x = np.linspace(-20, 20, 800)
    corridor = np.r_[np.c_[x, 2 + rng.normal(0, 0.03, x.size)], np.c_[x, -2 + rng.normal(0, 0.03, x.size)]]
    cfg = RealLabelConfig(sigma_r=0.03)
    assert estimated_crb(corridor, config=cfg)[0] > 0.5  # nothing fixes x: far above the 5 cm rule
    corner = np.r_[corridor, np.c_[np.full(200, 8.0), np.linspace(-2, 2, 200)]]  # a wall across the end
    assert estimated_crb(corner, config=cfg)[0] < 0.01


@pytest.mark.slow
@pytest.mark.parametrize(
    ("family", "expected"),
    [
        ("tunnel", -1),
        ("parallel-walls", -1),
        ("urban", 1),
        ("converging-roadsides", 1),
        ("repetitive-poles", 1),
    ],
)
def test_a_simulated_sequence_imported_as_a_log_gets_the_simulators_labels(family, expected):
    scene = make_scene(family, seed=1, frames=25)
    frames, sims = zip(*labeled_frames(scene, seed=1, start=0, stop=25), strict=True)
    real = label_signals(
        [f.xy for f in frames],
        np.array([f.pose for f in frames]),
        np.array([f.odom for f in frames]),
        np.array([f.t for f in frames]),
        CAR,
    )
    rule = default_rule()
    sim_labels = np.array([s["label"] for s in sims])
    real_labels = rule.apply(real)
    assert np.mean(real_labels[1:] == sim_labels[1:]) >= 0.9
    assert np.mean(real_labels[1:] == expected) >= 0.9
    # and for the right reason: the crb verdict agrees too (the failure cases are unobservable)
    sim_crb = np.array([s["crb_sigma_xy"] for s in sims]) > rule.crb_sigma_xy
    assert np.mean((real["crb_sigma_xy"] > rule.crb_sigma_xy) == sim_crb) >= 0.9


@pytest.mark.slow
def test_signals_are_deterministic_and_the_first_frame_has_no_map():
    scene = make_scene("urban", seed=2, frames=6)
    frames = [f for f, _ in labeled_frames(scene, seed=2, start=0, stop=6)]
    args = ([f.xy for f in frames], np.array([f.pose for f in frames]), np.array([f.pose for f in frames]))
    a, b = label_signals(*args), label_signals(*args)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert np.isnan(a["ambiguity"][0]) and np.isnan(a["match_error"][0]).all()
    assert np.isfinite(a["match_error"][1:]).all()
    other = label_signals(*args, config=RealLabelConfig(seed=1))  # a perturbed prior: odometry == poses
    assert not np.array_equal(other["match_error"], a["match_error"])


def test_the_window_follows_the_platform():
    cfg = RealLabelConfig(max_speed=1.5, min_window=0.5, max_window=2.89)
    assert cfg.window(dt=0.1, travel=0.1) == 0.5  # a slow step: the floor
    assert cfg.window(dt=1.0, travel=0.5) == 1.5  # max speed times dt
    assert cfg.window(dt=10.0, travel=0.5) == 2.89  # capped at the car's window
    assert cfg.window(dt=0.1, travel=4.0) == 5.0  # the truth always inside
