"""Start-up benchmark (not a test): how long ``slamfd`` takes to answer help and argument errors.

Run with ``python benchmarks/startup.py``. Each case runs the installed ``slamfd`` command as a fresh
process, warm (one untimed run first, so the bytecode cache exists), and reports the median over
``--rounds`` runs of its wall-clock time and of its CPU time (user + system, of the child process).
On a loaded machine the wall-clock time includes waiting for a core; the CPU time does not. The target
of issue 19 is under 0.5 s for every case. ``--importtime CASE`` prints the ten most expensive imports
of one case (``python -X importtime``), to find what a command loads that it does not need.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time

#: (name, arguments, expected exit code)
CASES = (
    ("slamfd --help", ["--help"], 0),
    ("slamfd --version", ["--version"], 0),
    ("slamfd generate --help", ["generate", "--help"], 0),
    ("slamfd predict --help", ["predict", "--help"], 0),
    ("slamfd evaluate --help", ["evaluate", "--help"], 0),
    ("slamfd import-carmen --help", ["import-carmen", "--help"], 0),
    ("slamfd slam-eval --help", ["slam-eval", "--help"], 0),
    ("slamfd predict (missing arguments)", ["predict"], 2),
    ("slamfd train --method nope (bad choice)", ["train", "x.h5", "--method", "nope", "--out", "m"], 2),
    ("slamfd nope (unknown command)", ["nope"], 2),
)


def _command() -> list[str]:
    exe = shutil.which("slamfd")
    return [exe] if exe else [sys.executable, "-m", "slamfd"]


def run_once(args: list[str]) -> tuple[float, float, int]:
    """Run ``slamfd ARGS`` once: (wall seconds, CPU seconds of the child, exit code)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(_command() + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.returncode


def importtime(args: list[str], top: int = 10) -> None:
    """Print the ``top`` imports of ``slamfd ARGS`` with the largest cumulative time."""
    code = "import sys; from slamfd.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", code, *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    rows = []
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        _, cum_us, name = line.split("|")
        rows.append((int(cum_us), name.strip()))
    for cum, name in sorted(rows, reverse=True)[:top]:
        print(f"{cum / 1e6:8.3f} s  {name}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5, help="timed runs of each case (default 5)")
    parser.add_argument("--importtime", metavar="CASE", type=int, help="index of a case to break down")
    opts = parser.parse_args()
    if opts.importtime is not None:
        importtime(CASES[opts.importtime][1])
        return
    print(f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; median of {opts.rounds} warm runs")
    print(f"{'case':45s} {'wall s':>7s} {'cpu s':>7s}")
    for name, args, expected in CASES:
        run_once(args)  # warm: bytecode written
        walls, cpus = [], []
        for _ in range(opts.rounds):
            wall, cpu, code = run_once(args)
            if code != expected:
                raise SystemExit(f"{name}: exit {code}, expected {expected}")
            walls.append(wall)
            cpus.append(cpu)
        print(f"{name:45s} {statistics.median(walls):7.3f} {statistics.median(cpus):7.3f}")


if __name__ == "__main__":
    main()
