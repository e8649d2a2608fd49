"""Faults injected into ``slamfd generate`` (run as a process, 2 workers, one ``.h5``): kill -9 of the parent,
of a worker and during the merge, SIGTERM, Ctrl-C and a file-size limit. After each: no process is left, no
temporary file, nothing that looks like a finished dataset, one clear line when the command reports, and
``--resume`` gives the bytes of an uninterrupted run. The larger random campaign is ``benchmarks/faults.py``.
"""

from __future__ import annotations

import hashlib
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
import yaml

from simulator.factory import SHARD_DIR, generate
from slamfd.core.dataset import open_dataset
from slamfd.core.errors import DatasetError

ROOT = Path(__file__).resolve().parents[2]
SHARD_FRAMES = 5
SPEC = {
    "name": "faults",
    "sequences": [
        {"scene": "parallel-walls", "frames": 30, "seed": 3},
        {"scene": "urban", "frames": 30, "seed": 4, "split": "test"},
        {"scene": "repetitive-poles", "frames": 20, "seed": 5},
    ],
}
SHARDS = 16
# the geometry signals only: the faults concern the pool, the shards and the files, which the backends'
# aberrance signals do not touch (they halve the cost of every generation here); that those signals do not
# depend on shards, workers or --resume is tested in test_prior_aberrance.py
SIGNALS = "geometry"


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("spec") / "faults.yaml"
    path.write_text(yaml.safe_dump(SPEC, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def reference(spec_file) -> str:
    """The bytes (sha256) of the uninterrupted one-file dataset, made in this process with one worker."""
    out = spec_file.parent / "ref.h5"
    generate(spec_file, out, shard_frames=SHARD_FRAMES, progress=False, signals=SIGNALS)
    return _sha(out)


def _start(spec_file: Path, out: Path, *prefix: str, limit: int | None = None) -> subprocess.Popen:
    """``slamfd generate`` with 2 workers in its own session (so a signal can reach its process group)."""

    def preexec():
        if limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    cmd = [*prefix] if prefix else [sys.executable, "-m", "slamfd.cli"]
    cmd += [
        "generate",
        str(spec_file),
        "--out",
        str(out),
        "--workers",
        "2",
        "--no-progress",
        "--shard-frames",
        str(SHARD_FRAMES),
        "--signals",
        SIGNALS,
    ]
    return subprocess.Popen(
        cmd,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=preexec,
    )


def _shards(out: Path) -> int:
    d = out.with_name(out.name + ".parts") / SHARD_DIR
    return sum(".tmp-" not in p.name for p in d.iterdir()) if d.is_dir() else 0


def _wait_for(cond, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if proc.poll() is not None:
            pytest.fail(f"generate ended before the fault could be injected: {proc.stderr.read()}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("timed out waiting for the fault point")
        time.sleep(0.01)


def _workers(proc: subprocess.Popen) -> list[psutil.Process]:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        kids = psutil.Process(proc.pid).children(recursive=True)
        if len(kids) >= 2:
            return kids
        time.sleep(0.01)
    pytest.fail("the pool's two workers never started")


def _assert_none_left(procs: list[psutil.Process], timeout: float = 10.0) -> None:
    """Every process of ``procs`` ends (a zombie waiting for init counts as ended) within ``timeout``."""
    deadline = time.monotonic() + timeout
    alive = procs
    while alive and time.monotonic() < deadline:
        alive = [p for p in alive if _alive(p)]
        time.sleep(0.05)
    assert not alive, f"processes left running: {[p.pid for p in alive]}"


def _alive(p: psutil.Process) -> bool:
    try:
        return p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _assert_resumes_to(reference: str, spec_file: Path, out: Path) -> None:
    """Nothing finished-looking is left (a kill -9 during the merge, which runs while the shards are made,
    leaves its temporary file, never ``out``), and ``--resume`` completes the dataset with the reference
    bytes and removes every temporary file."""
    parts = out.with_name(out.name + ".parts")
    if parts.exists() and not out.exists():
        with pytest.raises(DatasetError, match="--resume"):
            open_dataset(out)
    report = generate(
        spec_file, out, resume=True, workers=2, shard_frames=SHARD_FRAMES, progress=False, signals=SIGNALS
    )
    assert report.frames == 80 and report.shards == SHARDS
    assert _sha(out) == reference and not parts.exists()
    assert not list(out.parent.glob(f"{out.name}.tmp-*"))


@pytest.mark.slow
def test_kill_9_of_the_parent_leaves_no_worker_and_resumes_to_the_same_bytes(reference, spec_file, tmp_path):
    out = tmp_path / "parent.h5"
    proc = _start(spec_file, out)
    workers = _workers(proc)
    _wait_for(lambda: _shards(out) >= 2, proc)
    proc.kill()
    proc.wait()
    _assert_none_left(workers)
    assert 2 <= _shards(out) < SHARDS and not out.exists()
    _assert_resumes_to(reference, spec_file, out)


@pytest.mark.slow
def test_kill_9_of_a_worker_is_one_line_and_stops_the_other(reference, spec_file, tmp_path):
    out = tmp_path / "worker.h5"
    proc = _start(spec_file, out)
    workers = _workers(proc)
    _wait_for(lambda: _shards(out) >= 1, proc)
    workers[0].kill()
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2
    assert err.count("\n") == 1 and "a worker process died" in err and "--resume" in err, err
    _assert_none_left(workers)
    _assert_resumes_to(reference, spec_file, out)


@pytest.mark.slow
def test_kill_9_during_the_merge_resumes_to_the_same_bytes(reference, spec_file, tmp_path):
    out = tmp_path / "merge.h5"
    # the same command, whose merge kills its own process at its third part (a deterministic point)
    hook = (
        "import os, signal, sys\n"
        "import slamfd.core.dataset as d\n"
        "append, calls = d.DatasetWriter.append, []\n"
        "def killing(self, *a, **k):\n"
        f"    if self.path.name == {out.name!r}:\n"
        "        calls.append(1)\n"
        "        if len(calls) == 3:\n"
        "            os.kill(os.getpid(), signal.SIGKILL)\n"
        "    return append(self, *a, **k)\n"
        "d.DatasetWriter.append = killing\n"
        "from slamfd.cli import main\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    proc = _start(spec_file, out, sys.executable, "-c", hook)
    proc.communicate(timeout=120)
    assert proc.returncode == -signal.SIGKILL
    assert 3 <= _shards(out) <= SHARDS and not out.exists()
    assert list(out.parent.glob(f"{out.name}.tmp-*"))  # the killed merge's file: never the dataset
    with pytest.raises(DatasetError, match="--resume"):
        open_dataset(out)
    done = _shards(out)
    report = generate(spec_file, out, resume=True, progress=False, signals=SIGNALS)
    assert report.shards_run == SHARDS - done and _sha(out) == reference
    assert not list(out.parent.glob(f"{out.name}.tmp-*"))


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_sigterm_and_ctrl_c_stop_the_pool_and_say_how_to_resume(reference, spec_file, tmp_path, sig, code):
    out = tmp_path / f"{sig.name}.h5"
    proc = _start(spec_file, out)
    workers = _workers(proc)
    _wait_for(lambda: _shards(out) >= 2, proc)
    os.killpg(proc.pid, sig) if sig == signal.SIGINT else proc.send_signal(sig)  # Ctrl-C: the whole group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert err.count("\n") == 1 and f"interrupted by {sig.name}" in err, err
    assert f"slamfd generate {spec_file} --out {out} --signals {SIGNALS} --resume" in err
    _assert_none_left(workers)
    assert not list((out.with_name(out.name + ".parts") / SHARD_DIR).glob("*.tmp-*"))
    _assert_resumes_to(reference, spec_file, out)


@pytest.mark.slow
@pytest.mark.parametrize("limit", [60_000, 600_000])
def test_a_file_size_limit_is_one_clear_line_and_resume_completes(reference, spec_file, tmp_path, limit):
    """60 kB: every shard's write fails (nothing is kept, the run starts afresh); 600 kB: the shards fit,
    the merge into one file does not and is refused before it starts (at the first shard, from the size
    the shards made so far take)."""
    out = tmp_path / f"full-{limit}.h5"
    proc = _start(spec_file, out, limit=limit)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 2 and err.count("\n") == 1, err
    assert "no space left to write" in err and ("File too large" in err or "ulimit -f" in err), err
    assert not out.exists() and not list(out.parent.glob(f"{out.name}.tmp-*"))
    parts = out.with_name(out.name + ".parts")
    if limit == 600_000:
        assert _shards(out) >= 1 and not list(parts.rglob("*.tmp-*"))
        assert f"slamfd generate {spec_file} --out {out} --signals {SIGNALS} --resume" in err
    else:
        assert "nothing was kept" in err and not parts.exists()
    _assert_resumes_to(reference, spec_file, out)


@pytest.mark.slow
def test_killed_while_removing_the_parts_the_merged_file_stands(reference, spec_file, tmp_path):
    """A kill after the merged file is in place but before its parts are gone: resume only tidies up."""
    out = tmp_path / "tidy.h5"
    generate(spec_file, out, shard_frames=SHARD_FRAMES, progress=False, signals=SIGNALS)
    parts = out.with_name(out.name + ".parts") / SHARD_DIR
    parts.mkdir(parents=True)
    (parts / "s00000-00000000-00000005.h5").write_bytes(b"left over")
    with pytest.raises(DatasetError, match="already exists"):
        generate(spec_file, out, shard_frames=SHARD_FRAMES, progress=False, signals=SIGNALS)
    report = generate(spec_file, out, resume=True, progress=False, signals=SIGNALS)
    assert report.shards_run == 0 and _sha(out) == reference and not parts.parent.exists()


#: A generation in a process of its own, whose labeler sends SIGTERM to that process at frame 2 and swallows
#: the signal's exception, as Python does when a signal lands in a finalizer or a weakref callback. It runs
#: apart from the test process: a signal sent to a pytest-xdist worker that no handler catches would end the
#: worker, and xdist's --dist loadfile can then wait forever for the file's other tests.
SWALLOWING = """
import os, signal, sys, time
from simulator.factory import GenerationInterrupted, generate
from simulator.labels import labeled_frames

def labeler(scene, seed, start, stop, rule=None):
    for k, item in enumerate(labeled_frames(scene, seed, start, stop, rule=rule)):
        if k == 2:
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.01)
            except BaseException:  # what a finalizer does to the signal's exception
                pass
        yield item

try:
    generate(sys.argv[1], sys.argv[2], shard_frames=int(sys.argv[3]), labeler=labeler, progress=False,
             signals=sys.argv[4])
except GenerationInterrupted as err:
    print(int(err.signum), signal.getsignal(signal.SIGTERM) is signal.SIG_DFL, str(err).splitlines()[0])
else:
    print("finished")
"""


def test_a_stop_signal_swallowed_by_a_finalizer_still_stops_the_generation(spec_file, tmp_path):
    out = tmp_path / "swallowed"
    args = [str(spec_file), str(out), str(SHARD_FRAMES), SIGNALS]
    proc = subprocess.run(
        [sys.executable, "-c", SWALLOWING, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, f"exit status {proc.returncode}: {proc.stderr[-2000:]}"
    signum, restored, message = proc.stdout.strip().split(" ", 2)
    assert int(signum) == signal.SIGTERM and restored == "True"  # the default handler is back
    assert "interrupted by SIGTERM" in message, message
    assert not (out / "manifest.json").exists()
