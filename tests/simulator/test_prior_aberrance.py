"""The odometry-prior signals, backend aberrance and the named label rules (docs/labels.md)."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from scenes import make_scene
from scenes.sensor import LuxConfig
from simulator.aberrance import BLOCK, _errors
from simulator.factory import check_signals, generate, sim_seed, stored_signals
from simulator.labels import labeled_frames
from simulator.prior import odometry_sigmas, posterior_sigmas
from slamfd.core.dataset import dataset_info, format_info, open_dataset, relabel
from slamfd.core.errors import SpecError
from slamfd.core.labelrule import LabelRule, default_rule
from slamfd.core.observability import SIGMA_CAP, fisher_information


def test_odometry_sigmas_follow_the_platform_noise_model():
    cfg = LuxConfig(odom_noise=0.02, odom_yaw_noise=0.003, odom_turn_noise=0.1)
    sxy, syaw = odometry_sigmas(cfg, [3.0, 4.0, -0.2])  # 5 m travelled, 0.2 rad turned
    assert sxy == pytest.approx(0.1) and syaw == pytest.approx(0.015 + 0.02)


def test_posterior_bound_takes_the_odometry_along_a_direction_the_scan_leaves_free():
    # one wall y = 4: the scan constrains y and yaw, not x
    x = np.linspace(-20, 20, 200)
    xy, n, beta = np.c_[x, np.full_like(x, 4.0)], np.tile([0.0, -1.0], (200, 1)), np.arctan2(np.abs(x), 4.0)
    info = fisher_information(xy, n, beta)
    sxy, syaw = posterior_sigmas(info, 0.008, 0.0008)
    assert sxy == pytest.approx(0.008, rel=1e-6)  # x: the odometry's sigma alone
    # y and yaw: the scan's and the odometry's information add
    lam = np.linalg.inv(info[1:, 1:] + np.diag([0.008**-2, 0.0008**-2]))
    assert syaw == pytest.approx(math.sqrt(lam[1, 1]), rel=1e-6)


def test_prior_signals_clear_a_corridor_that_the_geometry_reading_fails():
    scene = make_scene("parallel-walls", seed=2, frames=4)
    out = list(labeled_frames(scene, sim_seed(2), 0, 4, prior=True))
    step = 10.0 / 12.5  # the family drives 10 m/s at 12.5 Hz
    for _frame, sig in out[1:]:
        assert sig["crb_sigma_xy"] > 0.5 * SIGMA_CAP and sig["ambiguity"] > 0.5  # unobservable, ambiguous
        # the car's odometry (1 % of the 0.8 m step) bounds the free direction, and no competitor lies
        # in its 3-sigma window (2.4 cm around the prediction)
        assert sig["crb_prior_sigma_xy"] == pytest.approx(0.01 * step, rel=0.02)
        assert sig["ambiguity_prior"] < 1e-3
    plain = list(labeled_frames(scene, sim_seed(2), 0, 4))
    for (_, a), (_, b) in zip(plain, out, strict=True):  # the geometry signals are unchanged
        assert a["ambiguity"] == b["ambiguity"] and np.array_equal(a["match_error"], b["match_error"])
        assert "ambiguity_prior" not in a


def test_a_poor_odometry_leaves_the_corridor_ambiguous_under_the_prior_too():
    from dataclasses import replace

    scene = make_scene("parallel-walls", seed=2, frames=4)
    scene = replace(scene, sensor={**(scene.sensor or {}), "odom_noise": 1.0})  # 100 % of the distance
    for _frame, sig in list(labeled_frames(scene, sim_seed(2), 0, 4, prior=True))[1:]:
        # a 2.4 m window (3 sigma of 0.8 m) around the prediction: the corridor's other modes are in it
        assert sig["crb_prior_sigma_xy"] == pytest.approx(0.8, rel=1e-3) and sig["ambiguity_prior"] > 0.5


def test_errors_of_a_jump_and_its_snap_back():
    true = np.c_[np.arange(10.0), np.zeros(10), np.zeros(10)]
    est = true.copy()
    est[5, 1] += 0.5  # frame 5 jumps 0.5 m sideways, frame 6 comes back
    e = _errors(est, true)
    assert np.isnan(e[0]).all() and np.isnan(e[1, 2:]).all()
    np.testing.assert_allclose(e[5], [0.5, 0.0, 0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(e[6], [0.5, 0.0, 0.0, 0.0], atol=1e-12)  # the snap-back
    np.testing.assert_allclose(e[7], [0.0, 0.0, 0.5, 0.0], atol=1e-12)
    rule = LabelRule(reading="aberrance/kiss-icp")
    labels = rule.apply({"aberrance/kiss-icp": e})
    # the jump fails; its snap-back (own error 0.5 m, two-frame 0) and the frame after (own 0) do not
    assert labels.tolist() == [1, 1, 1, 1, 1, -1, 1, 1, 1, 1]


def test_named_rules_parse_and_keep_the_default_rule_text():
    assert "reading" not in default_rule().to_dict()  # the geometry rule reads as it always has
    assert LabelRule.from_dict({"reading": "prior"}).reading == "prior"
    assert LabelRule.from_yaml(LabelRule(reading="aberrance/small-gicp").to_yaml()).reading == (
        "aberrance/small-gicp"
    )
    with pytest.raises(SpecError, match="reading: must be geometry, prior or aberrance"):
        LabelRule.from_dict({"reading": "odometry"})
    with pytest.raises(SpecError, match="no prior signals"):
        LabelRule(reading="prior").apply({"crb_sigma_xy": 1.0, "crb_sigma_yaw": 0.0, "ambiguity": 0.0})


def test_check_signals():
    assert check_signals(None) == ("prior", "kiss-icp", "small-gicp") == check_signals("all")
    assert check_signals("geometry") == ()
    assert check_signals("backends") == ("kiss-icp", "small-gicp")
    assert check_signals("small-gicp,prior") == ("prior", "small-gicp")
    with pytest.raises(SpecError, match="unknown signal group 'kiss'"):
        check_signals("kiss")


# A sequence across a backend block boundary (frame BLOCK), cut into shards that start inside blocks
SPEC = {
    "name": "ab",
    "seed": 1,
    "sequences": [{"scene": "repetitive-poles", "frames": BLOCK + 12, "seed": 3}],
}


def _frames(path):
    with h5py.File(path) as f:
        return {k: f["frames"][k][()] for k in f["frames"]}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    root = tmp_path_factory.mktemp("aberrance")
    generate(SPEC, root / "one.h5", progress=False)
    generate(SPEC, root / "dir", shard_frames=37, workers=2, progress=False)
    return root


@pytest.mark.slow
def test_aberrance_does_not_depend_on_shards_workers_or_resume(made):
    one = _frames(made / "one.h5")
    assert {"aberrance_kiss-icp", "aberrance_small-gicp", "crb_prior_sigma_xy", "ambiguity_prior"} <= set(one)
    with open_dataset(made / "one.h5") as ds:
        assert stored_signals(ds) == ("prior", "kiss-icp", "small-gicp")
    for b in ("kiss-icp", "small-gicp"):
        ab = one[f"aberrance_{b}"]
        assert ab.shape == (BLOCK + 12, 4) and np.isfinite(ab).all()  # every frame has a displacement
    parts = sorted((made / "dir" / "shards").glob("*.h5"))
    assert len(parts) == 4
    joined = {k: np.concatenate([_frames(p)[k] for p in parts]) for k in one if k != "beam_offset"}
    for k, v in joined.items():
        assert np.array_equal(v, one[k], equal_nan=v.dtype.kind == "f"), k
    # resume: a lost shard (one that starts inside block 0 and ends inside block 1) is made again
    lost = parts[2]
    before = lost.read_bytes()
    lost.unlink()
    (made / "dir" / "manifest.json").unlink()
    report = generate(SPEC, made / "dir", shard_frames=37, resume=True, progress=False)
    assert report.shards_run == 1 and lost.read_bytes() == before


@pytest.mark.slow
def test_resume_refuses_other_signals(made, tmp_path):
    from slamfd.core.errors import DatasetError

    (made / "dir" / "manifest.json").unlink()
    with pytest.raises(DatasetError, match="signals geometry,prior,kiss-icp,small-gicp vs geometry"):
        generate(SPEC, made / "dir", shard_frames=37, resume=True, progress=False, signals="geometry")


@pytest.mark.slow
def test_relabel_by_named_rules_and_info_shows_them(made, tmp_path):
    path = tmp_path / "d.h5"
    path.write_bytes((made / "one.h5").read_bytes())
    with open_dataset(path) as ds:
        sig = ds.signals
        geometry = ds.frames["label"].copy()
    assert np.array_equal(geometry, default_rule().apply(sig))
    info = dataset_info(path)
    assert list(info["rules"]) == ["geometry", "prior", "aberrance/kiss-icp", "aberrance/small-gicp"]
    assert info["rules"]["geometry"] == int((geometry == -1).sum()) and info["reading"] == "geometry"
    text = format_info(info)
    assert "named rules" in text and "geometry (default) [stored]" in text
    for reading in ("prior", "aberrance/small-gicp"):
        counts = relabel(path, {"reading": reading})
        with open_dataset(path) as ds:
            labels = ds.frames["label"]
            assert LabelRule.from_yaml(ds.attrs["label_rule"]).reading == reading
        assert np.array_equal(labels, LabelRule(reading=reading).apply(sig))
        assert counts["failure"] == info["rules"][reading] == int((labels == -1).sum())
    with pytest.raises(SpecError, match="no such signal"):
        relabel(path, {"reading": "aberrance/nope"})


def test_geometry_signals_only_store_no_optional_column(tmp_path):
    spec = {"name": "g", "sequences": [{"scene": "repetitive-poles", "frames": 3, "seed": 3}]}
    generate(spec, tmp_path / "g.h5", progress=False, signals="geometry")
    with open_dataset(tmp_path / "g.h5") as ds:
        assert not [c for c in ds.frames.columns if "prior" in c or "aberrance" in c]
        assert stored_signals(ds) == ()
        assert dataset_info(tmp_path / "g.h5")["rules"] == {"geometry": int((ds.frames["label"] == -1).sum())}
