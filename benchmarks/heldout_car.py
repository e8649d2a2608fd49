"""Held-out car scenes: does the shipped car model agree with the Figure 1 reading on scenes it never saw?

The scenes are the hand-drawn files of ``benchmarks/heldout_scenes/`` (one Figure 1 case each: dense
traffic, a guardrail with boulders, converging roadsides, a plain street, a tunnel, a single wall, parallel
guardrails, a roundabout, close and wide pole rows, hedges). **They are held out**: no training set, no
tuning run, no choice of recipe, column set, learner or threshold has read them (the car recipe is chosen
by ``slamfd evaluate --lofo`` and the kit's Figure 1 cases, :mod:`simulator.scenarios`; see
``docs/decision.md``). Do not tune on them: a figure measured here is only worth something while that holds.

What it does:

1. writes a dataset spec of one sequence a scene file into ``--out`` and generates it with
   ``slamfd generate`` (geometry signals: the objective labels), unless the same spec is there already;
2. checks that each scene's objective labels give its expected Figure 1 reading (the share of its frames
   labeled so: a scene whose labels disagree says nothing about a detector);
3. runs ``slamfd predict`` with the shipped car model (or ``--model FILE``) and prints, per scene and over
   every frame, the share of frames the model decides as the Figure 1 reading says.

Run::

    python benchmarks/heldout_car.py [--model MODEL.skops] [--out /tmp/heldout-car] [--seed 0] [--scenes DIR]

``--scenes DIR`` runs another folder of held-out scene files instead, whose ``readings.yaml`` maps each file
stem to its Figure 1 reading (``failure`` or ``favorable``), written with the scenes before any was
generated: ``benchmarks/heldout_scenes_b/`` is a second set of ten, drawn after the car recipe was
chosen and measured once.

It is a benchmark: it never runs as a test.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

SCENES = Path(__file__).resolve().parent / "heldout_scenes"
#: The Figure 1 reading of every held-out scene file (by file stem): +1 favorable, -1 failure.
EXPECTED = {
    "dense-traffic": -1,
    "guardrail-boulders": 1,
    "converging-curbs": 1,
    "plain-street": 1,
    "tunnel": -1,
    "single-wall": -1,
    "parallel-guardrails": -1,
    "roundabout": -1,
    "close-poles": -1,
    "wide-poles": 1,
    "hedges": -1,
    "traffic-guardrails": -1,
}


READING = {"failure": -1, "favorable": 1}


def load_readings(folder: Path) -> dict:
    """The Figure 1 reading (+1 favorable, -1 failure) of every scene file of ``folder``, by file stem: its
    ``readings.yaml``, or :data:`EXPECTED` for :data:`SCENES`."""
    if folder.resolve() == SCENES.resolve():
        return dict(EXPECTED)
    path = folder / "readings.yaml"
    if not path.is_file():
        raise SystemExit(f"heldout_car: {path} is missing (file stem: failure or favorable)")
    raw = yaml.safe_load(path.read_text()) or {}
    bad = {k: v for k, v in raw.items() if v not in READING}
    if bad:
        raise SystemExit(f"heldout_car: {path}: readings must be failure or favorable, not {bad}")
    return {str(k): READING[v] for k, v in raw.items()}


def spec_text(seed: int, frames: int | None, folder: Path = SCENES, expected: dict | None = None) -> str:
    """The dataset spec of the held-out scenes (one test sequence a file, in the readings' order)."""
    sequences = []
    for stem in expected or EXPECTED:
        path = folder / f"{stem}.yaml"
        if not path.is_file():
            raise SystemExit(f"heldout_car: {path} is missing")
        seq = {"scene": str(path), "split": "test", "name": stem}
        if frames:
            seq["frames"] = int(frames)
        else:
            seq["frames"] = int(yaml.safe_load(path.read_text())["trajectory"]["frames"])
        sequences.append(seq)
    spec = {"name": "heldout-car", "seed": int(seed), "sequences": sequences}
    # the scene files' digest: an edited scene makes another spec text, so the dataset is generated again
    digest = hashlib.sha256(b"".join(Path(s["scene"]).read_bytes() for s in sequences)).hexdigest()[:16]
    return f"# scene files {digest}\n" + yaml.safe_dump(spec, sort_keys=False)


def run(cmd: list[str]) -> str:
    """Run a slamfd command; its stdout, or exit with its one-line error."""
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode:
        raise SystemExit(f"heldout_car: {' '.join(cmd)} failed: {res.stderr.strip() or res.stdout.strip()}")
    return res.stdout


def generate(
    out: Path, seed: int, frames: int | None, folder: Path = SCENES, expected: dict | None = None
) -> Path:
    """The held-out dataset in ``out`` (generated unless the same spec made it)."""
    out.mkdir(parents=True, exist_ok=True)
    spec = out / "heldout-car.yaml"
    data = out / "heldout-car.h5"
    text = spec_text(seed, frames, folder, expected)
    if data.exists() and spec.exists() and spec.read_text() == text:
        return data
    data.unlink(missing_ok=True)
    spec.write_text(text)
    run(["slamfd", "generate", str(spec), "--out", str(data), "--signals", "geometry", "--quiet"])
    return data


def frame_table(data: Path) -> tuple[np.ndarray, np.ndarray]:
    """(sequence index (F,), objective label (F,)) of every frame of the held-out dataset."""
    from slamfd.core.dataset import open_dataset

    with open_dataset(data) as ds:
        return np.asarray(ds.frames["sequence"]), np.asarray(ds.frames["label"], dtype=np.int64)


def predictions(data: Path, model: str | None, out: Path) -> np.ndarray:
    """The model's decision (F,) for every frame (``slamfd predict``; None: the shipped default model)."""
    csv_path = out / f"pred-{Path(model).stem if model else 'default'}.csv"
    run(["slamfd", "predict", *([model] if model else []), str(data), "--out", str(csv_path), "--quiet"])
    with open(csv_path) as fh:
        rows = list(csv.DictReader(fh))
    return np.array([int(r["decision"]) for r in rows], dtype=np.int64)


def report(seq: np.ndarray, label: np.ndarray, decision: np.ndarray, readings: dict | None = None) -> dict:
    """Per scene and overall: the share of frames whose objective label, and whose decision, is the
    Figure 1 reading (fractions)."""
    readings = readings or EXPECTED
    expected = np.array(list(readings.values()))[seq]
    rows = {}
    for k, stem in enumerate(readings):
        m = seq == k
        rows[stem] = {
            "expected": int(list(readings.values())[k]),
            "frames": int(m.sum()),
            "labels": float(np.mean(label[m] == expected[m])),
            "model": float(np.mean(decision[m] == expected[m])),
        }
    rows["overall"] = {
        "expected": 0,
        "frames": len(seq),
        "labels": float(np.mean(label == expected)),
        "model": float(np.mean(decision == expected)),
    }
    return rows


def main(argv=None) -> int:
    """Generate the held-out scenes, predict them, print the agreement table (markdown)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", default=None, help="model file (default: the shipped car model)")
    p.add_argument("--out", default="/tmp/heldout-car", help="work folder (dataset, predictions)")
    p.add_argument("--seed", type=int, default=0, help="dataset seed (sensor and odometry noise)")
    p.add_argument("--frames", type=int, default=None, help="frames a scene (default: the file's own)")
    p.add_argument(
        "--scenes",
        default=str(SCENES),
        help="folder of scene files and their readings.yaml (default: the first set)",
    )
    args = p.parse_args(argv)
    out = Path(args.out)
    folder = Path(args.scenes).resolve()
    readings = load_readings(folder)
    data = generate(out, args.seed, args.frames, folder, readings)
    seq, label = frame_table(data)
    decision = predictions(data, args.model, out)
    rows = report(seq, label, decision, readings)
    who = args.model or "the shipped car model"
    print(f"model: {who}; scenes {folder}; seed {args.seed}; {len(seq)} frames")
    print("| scene | Figure 1 | frames | labels agree (%) | model agrees (%) |")
    print("|---|---|---|---|---|")
    for stem, r in rows.items():
        fig = {1: "favorable", -1: "failure", 0: ""}[r["expected"]]
        name = f"**{stem}**" if stem == "overall" else stem
        print(f"| {name} | {fig} | {r['frames']} | {100 * r['labels']:.1f} | {100 * r['model']:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
