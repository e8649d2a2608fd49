"""``noise_seed`` (``slamfd generate --noise-seed``): the same world with an independent draw of the noise."""

from __future__ import annotations

import numpy as np
import pytest

from simulator.factory import SHARD_DIR, _resume_command, generate, sequence_scene, sim_seed
from simulator.simulate import Simulator
from simulator.spec import load_spec
from slamfd.cli import main as cli_main
from slamfd.core.dataset import MANIFEST, open_dataset
from slamfd.core.errors import DatasetError, SpecError
from tests.common import TINY_SPEC, dataset_arrays

SPEC = TINY_SPEC


def _arrays(path) -> dict:
    return dataset_arrays(path, spec=True)


def _identical(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        a[k] == b[k] if k in ("sequences", "spec") else a[k].tobytes() == b[k].tobytes() for k in a
    )


@pytest.fixture(scope="module")
def draws(tmp_path_factory):
    """The tiny spec without a noise seed and with noise seed 4 (geometry signals: no backend)."""
    root = tmp_path_factory.mktemp("noise")
    generate(SPEC, root / "plain", shard_frames=2, progress=False, signals="geometry")
    generate(SPEC, root / "n4", shard_frames=2, progress=False, signals="geometry", noise_seed=4)
    return root, _arrays(root / "plain"), _arrays(root / "n4")


def test_the_default_simulation_seed_is_the_one_datasets_were_made_with():
    for s in (0, 3, 2**40 + 7):
        assert sim_seed(s) == int(np.random.SeedSequence(s).spawn(1)[0].generate_state(1)[0])
        assert sim_seed(s, None) == sim_seed(s)
        assert len({sim_seed(s), sim_seed(s, 0), sim_seed(s, 1)}) == 3  # noise seed 0 is a draw of its own
    spec = load_spec(SPEC)
    assert spec.noise_seed is None and "noise_seed" not in spec.to_yaml()  # a default spec's stored YAML
    assert all(q.noise_seed is None for q in spec.sequences)


def test_noise_seed_changes_the_noise_and_not_the_world(draws):
    _, a, b = draws
    for key in (
        "frames/t",
        "frames/pose",
        "frames/index",
        "frames/family",
        "frames/semantic",
        "frames/sequence",
    ):
        assert a[key].tobytes() == b[key].tobytes(), key  # the route, the truth and the sections
    assert a["sequences"] == b["sequences"]  # the scenes: seeds, params, sensor
    assert not np.array_equal(a["frames/odom"][1:], b["frames/odom"][1:])  # odometry noise
    np.testing.assert_array_equal(a["frames/odom"][0], b["frames/odom"][0])  # both start at the true pose
    xa, xb = a["beams/xy"], b["beams/xy"]
    assert len(xa) != len(xb) or not np.array_equal(xa, xb)  # sensor noise and dropouts
    assert "noise_seed: 4" in b["spec"] and "noise_seed" not in a["spec"]


def test_a_noise_draw_is_the_simulator_run_at_the_factorys_seed(draws):
    root, _, b = draws
    seq = load_spec(SPEC, noise_seed=4).sequences[1]
    frames = list(Simulator(sequence_scene(seq)).frames(sim_seed(seq.seed, 4), frames=seq.frames))
    with open_dataset(root / "n4") as ds:
        rows = np.flatnonzero(np.asarray(ds.frames["sequence"]) == 1)
        for f, row in zip(frames, rows, strict=True):
            np.testing.assert_allclose(ds.frame(int(row))["xy"], f.xy, atol=1e-5)
            np.testing.assert_array_equal(ds.frames["odom"][row], f.odom)


@pytest.mark.slow
def test_a_noise_draw_is_the_same_at_any_worker_count_and_after_resume(draws, tmp_path):
    _, _, b = draws
    generate(SPEC, tmp_path / "w2.h5", workers=2, shard_frames=3, progress=False, signals="geometry",
             noise_seed=4)  # fmt: skip
    assert _identical(b, _arrays(tmp_path / "w2.h5"))
    out = tmp_path / "cut"
    generate(SPEC, out, shard_frames=2, progress=False, signals="geometry", noise_seed=4)
    (out / MANIFEST).unlink()  # as if killed before the last shard
    next(iter(sorted((out / SHARD_DIR).glob("*.h5")))).unlink()
    with pytest.raises(DatasetError, match="different spec"):
        generate(SPEC, out, shard_frames=2, progress=False, signals="geometry", resume=True)  # no noise seed
    with pytest.raises(DatasetError, match="different spec"):
        generate(SPEC, out, shard_frames=2, progress=False, signals="geometry", resume=True, noise_seed=5)
    report = generate(SPEC, out, shard_frames=2, progress=False, signals="geometry", resume=True,
                      noise_seed=4)  # fmt: skip
    assert report.shards_run == 1
    assert _identical(b, _arrays(out))


def test_the_spec_key_and_the_option_agree_and_bad_values_are_named(draws, tmp_path, capsys):
    _, _, b = draws
    generate({**SPEC, "noise_seed": 4}, tmp_path / "k", shard_frames=2, progress=False, signals="geometry")
    assert _identical(b, _arrays(tmp_path / "k"))
    assert load_spec({**SPEC, "noise_seed": 9}, noise_seed=4).noise_seed == 4  # the option overrides the key
    with pytest.raises(
        SpecError, match=r"<spec>: noise_seed: must be an integer from 0 to 2\*\*63 - 1, but was -1"
    ):
        load_spec({**SPEC, "noise_seed": -1})
    with pytest.raises(SpecError, match="noise_seed: must be an integer"):
        load_spec(load_spec(SPEC), noise_seed=True)
    assert " --noise-seed 4 --resume" in _resume_command("kitti01", "o.h5", 2, 1.0, 4)
    with pytest.raises(SystemExit):
        cli_main(["generate", "kitti01", "--out", str(tmp_path / "x.h5"), "--noise-seed", "-3"])
    assert "--noise-seed: must be an integer from 0 to 2**63 - 1, but was -3" in capsys.readouterr().err


def test_generate_noise_seed_on_the_command_line(draws, tmp_path):
    import yaml

    _, _, b = draws
    spec = tmp_path / "tiny.yaml"
    spec.write_text(yaml.safe_dump(SPEC))
    out = tmp_path / "cli"
    code = cli_main(["generate", str(spec), "--out", str(out), "--noise-seed", "4", "--signals", "geometry",
                     "--shard-frames", "2", "--quiet"])  # fmt: skip
    assert code == 0
    got = _arrays(out)
    assert all(got[k].tobytes() == b[k].tobytes() for k in b if k.startswith(("frames/", "beams/")))
