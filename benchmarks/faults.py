"""The fault campaign: ``slamfd generate`` (a process, 2 workers, one ``.h5``) hit at random points, resumed.

Run ``python benchmarks/faults.py --trials 30`` (``--help`` for the options). Each trial starts the command on
a small mixed spec and injects one fault, chosen in turn:

- ``kill-parent``: kill -9 of the main process after a random delay;
- ``kill-worker``: kill -9 of one pool worker after a random delay;
- ``kill-merge``: kill -9 of the main process during the merge into one file (at a random part);
- ``sigterm`` / ``sigint``: SIGTERM to the main process, Ctrl-C (SIGINT to the process group);
- ``disk-full``: a random file-size limit (``RLIMIT_FSIZE``) for the whole command.

Then it checks that no process of the command is left, that no temporary file and no partial dataset is
left, that the command's report (if any) is one line, and that ``slamfd generate ... --resume`` completes with
the bytes of an uninterrupted run. A trial is ``handled`` when all of that holds, ``lost`` when the resumed
dataset differs (or cannot be made), ``crashed`` when a process is left or the command printed a traceback.
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import json
import os
import random
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil
import yaml

ROOT = Path(__file__).resolve().parents[1]
SHARD_FRAMES = 5
SPEC = {
    "name": "faults",
    "sequences": [
        {"scene": "urban", "frames": 25, "seed": 1},
        {"scene": "roadside", "frames": 20, "seed": 2},
        {"scene": "repetitive-poles", "frames": 20, "seed": 3},
        {"scene": "mobile-objects", "frames": 15, "seed": 4},
    ],
}
FAULTS = ("kill-parent", "kill-worker", "kill-merge", "sigterm", "sigint", "disk-full")
MERGE_HOOK = """import os, signal, sys
import slamfd.core.dataset as d
append, calls, at = d.DatasetWriter.append, [], int(os.environ["SLAMFD_KILL_AT_PART"])
def killing(self, *a, **k):
    if self.path.name == os.environ["SLAMFD_KILL_IN"]:
        calls.append(1)
        if len(calls) == at:
            os.kill(os.getpid(), signal.SIGKILL)
    return append(self, *a, **k)
d.DatasetWriter.append = killing
from slamfd.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _cmd(spec: Path, out: Path, resume: bool = False, hook: bool = False) -> list[str]:
    head = [sys.executable, "-c", MERGE_HOOK] if hook else [sys.executable, "-m", "slamfd.cli"]
    return (
        head
        + [
            "generate",
            str(spec),
            "--out",
            str(out),
            "--workers",
            "2",
            "--no-progress",
            "--shard-frames",
            str(SHARD_FRAMES),
        ]
        + (["--resume"] if resume else [])
    )


def _tree(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _left(procs: list[psutil.Process], timeout: float = 10.0) -> list[int]:
    deadline = time.monotonic() + timeout
    alive = procs
    while alive and time.monotonic() < deadline:
        alive = [p for p in alive if _alive(p)]
        time.sleep(0.05)
    return [p.pid for p in alive]


def _alive(p: psutil.Process) -> bool:
    try:
        return p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def trial(
    fault: str, spec: Path, root: Path, reference: list, rng: random.Random, n_parts: int, span: float
) -> dict:
    out = root / f"{fault}-{rng.randrange(10**9)}.h5"
    env = dict(os.environ)
    limit = None
    if fault == "kill-merge":
        env.update(SLAMFD_KILL_IN=out.name, SLAMFD_KILL_AT_PART=str(rng.randint(1, n_parts)))
    if fault == "disk-full":
        limit = rng.choice([rng.randint(20_000, 400_000), rng.randint(400_000, 3_000_000)])

    def preexec():
        if limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    t0 = time.monotonic()
    proc = subprocess.Popen(
        _cmd(spec, out, hook=fault == "kill-merge"),
        cwd=ROOT,
        env=env,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        preexec_fn=preexec,
    )
    seen: list[psutil.Process] = []
    delay = rng.uniform(0.05, 1.0) * span  # a random point of the time an uninterrupted run takes
    if fault == "kill-worker":  # the random point is counted from the moment the workers are up
        while proc.poll() is None and len(_tree(proc.pid)) < 2 and time.monotonic() - t0 < 120:
            time.sleep(0.02)
        delay = time.monotonic() - t0 + rng.uniform(0.0, 0.5) * span
    while proc.poll() is None and time.monotonic() - t0 < delay:
        seen += [p for p in _tree(proc.pid) if p.pid not in {q.pid for q in seen}]
        time.sleep(0.02)
    note = f"at {time.monotonic() - t0:.2f} s"
    injected = fault in ("kill-merge", "disk-full") or proc.poll() is None  # (those two act from inside)
    if proc.poll() is None:
        if fault == "kill-parent":
            proc.kill()
        elif fault == "kill-worker":
            kids = _tree(proc.pid)
            if kids:
                rng.choice(kids).kill()
            else:
                note += " (no worker yet)"
                injected = False
        elif fault == "sigterm":
            proc.send_signal(signal.SIGTERM)
        elif fault == "sigint":
            os.killpg(proc.pid, signal.SIGINT)
    else:
        note += " (already ended)"
    try:
        _, err = proc.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        proc.kill()
        return {"fault": fault, "outcome": "crashed", "detail": "hang"}
    left = _left(seen)
    if fault in ("kill-merge", "disk-full"):  # they act from inside the command: did they?
        injected = proc.returncode != 0
    result = {
        "fault": fault,
        "returncode": proc.returncode,
        "note": note,
        "limit": limit,
        "injected": injected,
    }
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if left:
        return {**result, "outcome": "crashed", "detail": f"processes left: {left}"}
    if "Traceback" in err or len(lines) > 1:
        return {**result, "outcome": "crashed", "detail": err[-500:]}
    parts = out.with_name(out.name + ".parts")
    temps = list(out.parent.glob(f"{out.name}.tmp-*")) + list(parts.rglob("*.tmp-*"))
    if temps and fault not in ("kill-parent", "kill-merge"):  # a kill -9 cannot tidy up; resume does
        return {**result, "outcome": "crashed", "detail": f"temporary files left: {temps[:2]}"}
    if out.exists() and proc.returncode != 0 and _sha(out) != reference[0]:
        return {**result, "outcome": "lost", "detail": "a wrong dataset file exists after a failed run"}
    kept = parts.exists() or out.exists()  # nothing kept: the message says to run the command again
    resumed = subprocess.run(_cmd(spec, out, resume=kept), cwd=ROOT, capture_output=True, text=True)
    if resumed.returncode != 0 or not out.exists():
        return {**result, "outcome": "lost", "detail": f"resume failed: {resumed.stderr[-300:]}"}
    if _sha(out) != reference[0]:  # the code may have changed since the reference (a shared tree)
        fresh = root / "reference-again.h5"
        subprocess.run(_cmd(spec, fresh), cwd=ROOT, check=True, capture_output=True)
        reference[0] = _sha(fresh)
        fresh.unlink()
        if _sha(out) != reference[0]:
            return {**result, "outcome": "lost", "detail": "resumed bytes differ from the uninterrupted run"}
    if out.with_name(out.name + ".parts").exists():
        return {**result, "outcome": "crashed", "detail": "parts left after resume"}
    out.unlink()
    return {**result, "outcome": "handled", "detail": lines[0][:200] if lines else ""}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=30, help="faults injected, spread over the kinds (30)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random fault points (0)")
    ap.add_argument("--json", type=Path, default=None, help="also write every trial to this JSON file")
    ap.add_argument("--faults", default=",".join(FAULTS), help=f"kinds, in turn ({','.join(FAULTS)})")
    args = ap.parse_args(argv)
    kinds = [k for k in args.faults.split(",") if k]
    unknown = [k for k in kinds if k not in FAULTS]
    if unknown or not kinds:
        ap.error(f"unknown fault kind {unknown[0] if unknown else ''!r}; kinds: {', '.join(FAULTS)}")
    rng = random.Random(args.seed)
    root = Path(tempfile.mkdtemp(prefix="slamfd-faults-"))
    try:
        spec = root / "spec.yaml"
        spec.write_text(yaml.safe_dump(SPEC, sort_keys=False))
        ref = root / "reference.h5"
        t0 = time.monotonic()
        subprocess.run(_cmd(spec, ref), cwd=ROOT, check=True, capture_output=True)
        span = time.monotonic() - t0
        reference = [_sha(ref)]
        n_parts = sum(-(-s["frames"] // SHARD_FRAMES) for s in SPEC["sequences"])
        trials = [
            trial(kinds[i % len(kinds)], spec, root, reference, rng, n_parts, span)
            for i in range(args.trials)
        ]
    finally:
        shutil.rmtree(root, ignore_errors=True)
    counts = collections.defaultdict(collections.Counter)
    for t in trials:
        counts[t["fault"]][t["outcome"]] += 1
    print(f"{'fault':<12} {'trials':>7} {'injected':>8} {'handled':>8} {'lost':>6} {'crashed':>8}")
    for fault in kinds:
        c = counts[fault]
        hit = sum(t["fault"] == fault and t.get("injected", True) for t in trials)
        print(f"{fault:<12} {sum(c.values()):>7} {hit:>8} {c['handled']:>8} {c['lost']:>6} {c['crashed']:>8}")
    tot = collections.Counter(t["outcome"] for t in trials)
    hit = sum(t.get("injected", True) for t in trials)
    print(f"{'all':<12} {len(trials):>7} {hit:>8} {tot['handled']:>8} {tot['lost']:>6} {tot['crashed']:>8}")
    for t in trials:
        if t["outcome"] != "handled":
            print(f"  {t['fault']} {t['outcome']} {t.get('note', '')}: {t['detail']}")
    if args.json:
        args.json.write_text(json.dumps(trials, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
