"""The fuzz campaign: the fuzz tests of ``tests/test_fuzz.py`` run large, every outcome counted per surface.

Run ``python benchmarks/fuzz.py --examples 500`` (``--help`` for the options). It runs pytest on the fuzz
tests with ``SLAMFD_FUZZ_EXAMPLES`` inputs a test (hypothesis, random seeds: a new sample each run), records
one outcome an input instead of stopping at the first failure, and prints, per surface (scene YAML, dataset
specs, label rules, CARMEN lines, HDF5 truncated, HDF5 flipped, manifest missing / text / JSON):

- ``error``: one clear line (a SlamfdError) - handled;
- ``correct``: a correct result (a scene that simulates, a spec or rule that round-trips, a log of finite
  scans, a dataset equal to the original in every array, attribute and table) - handled;
- ``lost``: it opened and read, but differs from what was written (looks valid but is not);
- ``crash``: a traceback (any other exception), ``unclear-error``: a SlamfdError over several lines,
  ``hang``: a test that did not finish within ``--timeout``.

and the first examples of each failing kind.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=300, help="inputs a fuzz test (300)")
    ap.add_argument("--timeout", type=int, default=3600, help="seconds before a test counts as a hang")
    ap.add_argument("--workers", type=int, default=2, help="pytest-xdist workers (2)")
    ap.add_argument("--json", type=Path, default=None, help="also write the counts to this JSON file")
    args = ap.parse_args(argv)
    log = Path(tempfile.mkdtemp(prefix="slamfd-fuzz-")) / "outcomes.jsonl"
    env = dict(
        os.environ,
        SLAMFD_FUZZ_EXAMPLES=str(args.examples),
        SLAMFD_FUZZ_LOG=str(log),
        SLAMFD_FUZZ_RECORD_ONLY="1",
    )
    cmd = [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-p",
        "no:cacheprovider",
        "-n",
        str(args.workers),
        f"--timeout={args.timeout}",
        str(ROOT / "tests" / "test_fuzz.py"),
    ]
    run = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    counts: dict = collections.defaultdict(collections.Counter)
    examples: dict = collections.defaultdict(list)
    for line in log.read_text().splitlines() if log.exists() else []:
        d = json.loads(line)
        counts[d["surface"]][d["outcome"]] += 1
        if d["outcome"] not in ("error", "correct") and len(examples[(d["surface"], d["outcome"])]) < 3:
            examples[(d["surface"], d["outcome"])].append(d["detail"])
    if "Timeout" in run.stdout + run.stderr:
        counts["(pytest)"]["hang"] += 1
    kinds = ("error", "correct", "lost", "crash", "unclear-error")
    print(f"{'surface':<18} {'inputs':>7} " + " ".join(f"{k:>13}" for k in kinds))
    total = collections.Counter()
    for surface in sorted(counts):
        c = counts[surface]
        total.update(c)
        print(f"{surface:<18} {sum(c.values()):>7} " + " ".join(f"{c.get(k, 0):>13}" for k in kinds))
    print(f"{'all':<18} {sum(total.values()):>7} " + " ".join(f"{total.get(k, 0):>13}" for k in kinds))
    handled = total["error"] + total["correct"]
    print(
        f"handled {handled} of {sum(total.values())}; lost data {total['lost']}; crashed "
        f"{total['crash'] + total['unclear-error'] + total['hang']}; pytest exit {run.returncode}"
    )
    for (surface, outcome), details in sorted(examples.items()):
        for d in details:
            print(f"  {surface} {outcome}: {d}")
    if run.returncode not in (0, 1):
        print(run.stdout[-3000:], run.stderr[-3000:])
    if args.json:
        args.json.write_text(json.dumps({s: dict(c) for s, c in counts.items()}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
