"""Ray-caster benchmark (not a test): rays per second on an urban scene, single thread.

Run with ``NUMBA_NUM_THREADS=1 python benchmarks/raycast.py``. It compares, on the same beams of the same
frames, in the same run:

* the project's caster (:func:`simulator.raycast.cast_frame`, noise off, static geometry only),
* a shapely 2 reference caster (beam line strings intersected with the scene, the ir-sim approach),
* a vectorized numpy brute force (every beam against every segment and every circle),

and it times a complete five-sensor frame (noise, volumes, mobile objects) through ``simulate``.
Timings are warm (the JIT compile is excluded), the best of a few rounds, in CPU time of the one
thread that runs them (the full frames also in wall-clock time). The default scene is a
street built here with the issue's size (501 segments, 50 circles, 2 volumes, 10 mobile objects);
``--family`` also runs the ``urban`` family (about 6300 segments and 400 circles). Targets of issue 2:
>= 2000x shapely, >= 50x numpy, <= 0.25 ms a full frame.

``--before REV`` compares, in the same run, the caster of ``simulator/raycast.py`` at git revision REV
(``git show REV:simulator/raycast.py``, imported as a module of its own from a folder under the
temporary directory, where its numba cache stays for the next run) with the working tree's: first that
both give identical arrays on every frame, then the kernel-only and the full-frame (through
``simulate()``, the old kernel swapped in) timings and the kernel on the static geometry without
noise (the caster comparison's case), interleaved ABAB over ``--rounds`` rounds so that
the load of a shared machine falls on both alike; it reports the medians, their ratio and the median of
the rounds' own ratios (after / before of one round, the steadier figure on a loaded machine). Each kernel
gets the tables its own ``CastTables`` names, taken by name from the working tree's (a revision before
the glass tables takes the same arrays without them; one before ``CastTables`` the leading ones, by
position), so the scene must be one both can render: without glass.

``--before`` also takes the path of a ``.py`` file, a variant of ``simulator/raycast.py``, and ``--after
FILE`` times such a file in place of the working tree's caster (each imported as a module of its own, named
by a hash of its text, so its numba cache stays valid), so that variants of the kernel can be compared
without editing the working tree.

``--glass`` times what glass costs: the kernel on the same frames of an ``office`` floor (a SICK LMS-style
scanner, the route planned) with its default glazing and with ``glass: 0``, interleaved ABAB.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import inspect
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from scenes.model import (  # noqa: E402
    Box,
    Circle,
    Disc,
    LineTrajectory,
    Polygon,
    Polyline,
    Scene,
    Volume,
)
from simulator.raycast import cast_frame, shapely_cast  # noqa: E402
from simulator.simulate import Simulator  # noqa: E402


def urban_scene(seed: int = 0, buildings: int = 125, poles: int = 50, frames: int = 200) -> Scene:
    """An urban block: a street along x lined with buildings (4 walls each), poles, hedges and traffic."""
    rng = np.random.default_rng(seed)
    static = []
    x = -120.0
    for k in range(buildings):
        side = 1.0 if k % 2 == 0 else -1.0
        w = rng.uniform(8.0, 20.0)
        depth = rng.uniform(8.0, 15.0)
        y0 = side * rng.uniform(7.0, 12.0)
        y1 = y0 + side * depth
        pts = [[x, y0], [x + w, y0], [x + w, y1], [x, y1]]
        if side < 0:
            pts = pts[::-1]
        static.append(Polygon(pts, reflectivity=float(rng.uniform(0.2, 0.9)), kind="building"))
        if k % 2 == 1:
            x += w + rng.uniform(1.0, 6.0)
    for _ in range(poles):
        static.append(
            Circle(
                [rng.uniform(-120.0, x), rng.choice([-1, 1]) * rng.uniform(5.0, 6.5)],
                float(rng.uniform(0.08, 0.3)),
                kind="pole",
            )
        )
    static.append(Polyline([[-130.0, -4.5], [x + 10.0, -4.5]], reflectivity=0.3, kind="curb"))
    volumes = (
        Volume("vegetation", [[10, 6], [40, 6], [40, 7.5], [10, 7.5]], density=2.0),
        Volume("dust", [[-20, -4], [60, -4], [60, 4], [-20, 4]], density=0.02),
    )
    mobile = tuple(
        Box(
            [4.5, 1.8],
            [rng.uniform(-60, 120), rng.choice([-2.0, 2.0]), 0.0],
            [rng.uniform(-15, 15), 0.0],
            kind="car",
        )
        for _ in range(6)
    ) + tuple(
        Disc(0.3, [rng.uniform(-40, 80), rng.uniform(-5.5, 5.5)], [0.0, rng.uniform(-1.5, 1.5)])
        for _ in range(4)
    )
    return Scene(
        "urban-bench",
        tuple(static),
        volumes,
        mobile,
        LineTrajectory([-40.0, 0.0, 0.0], speed=10.0, frames=frames),
    )


def numpy_cast(ox, oy, dx, dy, seg, circ):
    """Vectorized brute force: every beam against every segment and every circle; (N,) distances."""
    ox, oy, dx, dy = (a.reshape(-1, 1) for a in (ox, oy, dx, dy))
    px, py = seg[:, 0], seg[:, 1]
    ex, ey = seg[:, 2] - px, seg[:, 3] - py
    with np.errstate(divide="ignore", invalid="ignore"):
        den = dx * ey - dy * ex
        wx, wy = px - ox, py - oy
        t = (wx * ey - wy * ex) / den
        u = (wx * dy - wy * dx) / den
        t = np.where((den != 0) & (t > 1e-9) & (u >= 0) & (u <= 1), t, np.inf)
        best = t.min(axis=1)
        cx, cy, r = circ[:, 0], circ[:, 1], circ[:, 2]
        wx, wy = ox - cx, oy - cy
        b = wx * dx + wy * dy
        disc = b * b - (wx * wx + wy * wy - r * r)
        sq = np.sqrt(np.maximum(disc, 0.0))
        tc = -b - sq
        tc = np.where((disc >= 0) & (tc > 1e-9), tc, np.inf)
    return np.minimum(best, tc.min(axis=1))


def best_times(fn, number: int, repeat: int = 5) -> tuple[float, float]:
    """Best mean seconds per call over ``repeat`` rounds of ``number`` calls (after one warm-up call), in
    CPU time of this thread (``time.thread_time``: other jobs on the machine inflate it less) and in
    wall-clock time (``time.perf_counter``)."""
    fn()
    best = np.inf
    wall = np.inf
    for _ in range(repeat):
        w = time.perf_counter()
        t = time.thread_time()
        for _ in range(number):
            fn()
        best = min(best, (time.thread_time() - t) / number)
        wall = min(wall, (time.perf_counter() - w) / number)
    return best, wall


def best_time(fn, number: int, repeat: int = 5) -> float:
    """:func:`best_times` in thread CPU time only; every caster here runs in this one thread."""
    return best_times(fn, number, repeat)[0]


def bench(scene: Scene, frames: int, ks=(0, 60, 120), shapely_repeat: int = 2) -> None:
    """Print the caster comparison on frames ``ks`` of ``scene`` and its full-frame timing."""
    static = Scene(scene.name, scene.static, trajectory=scene.trajectory, sensor={"exact": True})
    sim = Simulator(static)
    idx = sim.index
    n_seg, n_circ = len(idx.seg), len(idx.circle)
    t_ours = t_np = t_sh = 0.0
    agree = 0.0
    n_rays = 0
    for k in ks:  # the same frames (different places along the route) for every caster
        t0 = k * sim.period
        ox, oy, dx, dy, _ = sim.rays(k)
        n_rays += ox.size
        p0, p1 = sim.pose(t0), sim.pose(t0 + sim.sweep)

        def ours(p0=p0, p1=p1, t0=t0):
            return cast_frame(p0, p1, t0, sim.sweep, *sim._tables, 12345)

        out = ours()
        ref_np = numpy_cast(ox, oy, dx, dy, idx.seg, idx.circle)
        r_ours = np.full(ox.shape, np.inf)
        r_ours[out[3].astype(int), out[4].astype(int)] = out[1]
        rep = np.isfinite(r_ours.ravel())  # ours reports only hits within the reflectivity-limited range
        agree = max(agree, float(np.abs(r_ours.ravel()[rep] - ref_np[rep]).max()) if rep.any() else 0.0)
        t_ours += best_time(ours, 500)
        rays = (ox, oy, dx, dy)
        t_np += best_time(lambda rays=rays: numpy_cast(*rays, idx.seg, idx.circle), 2, 3)
        t_sh += best_time(lambda rays=rays: shapely_cast(*rays, static, quad_segs=8), 1, shapely_repeat)
    per = len(ks)
    print(
        f"== {scene.name}: {n_seg} segments, {n_circ} circles, {len(scene.volumes)} volumes, "
        f"{len(scene.mobile)} mobile; {n_rays // per} beams a frame "
        f"({sim.rig.n} sensors x {len(sim.angles)}); frames {ks}"
    )
    print(f"max |ours - numpy| on the reported beams: {agree:.2e} m")
    for name, t in (("slamfd numba", t_ours), ("numpy brute force", t_np), ("shapely 2 reference", t_sh)):
        print(f"{name:22s} {t / per * 1e3:10.3f} ms/frame  {n_rays / t / 1e6:10.3f} M rays/s")
    print(f"speed-up vs numpy:   {t_np / t_ours:10.1f}x   (target >= 50x)")
    print(f"speed-up vs shapely: {t_sh / t_ours:10.1f}x   (target >= 2000x)")

    # complete frames: noise, volumes, mobile objects, odometry, Frame objects
    full = Simulator(scene)
    n = sum(f.n for f in full.frames(seed=0, frames=frames))

    def run():
        return sum(1 for _ in full.frames(seed=0, frames=frames))

    dt, dw = (x / frames for x in best_times(run, 1, 5))
    poses = [
        (full.pose(k * full.period), full.pose(k * full.period + full.sweep), k * full.period)
        for k in range(frames)
    ]

    def kernels():
        for p0, p1, t0 in poses:
            cast_frame(p0, p1, t0, full.sweep, *full._tables, 12345)

    t_kernel, w_kernel = (x / frames for x in best_times(kernels, 1, 5))
    print(
        f"full frame through simulate(): {dt * 1e3:.3f} ms thread CPU, {dw * 1e3:.3f} ms wall "
        f"({1 / dt:.0f} frames/s, {n / frames:.0f} returns a frame, mean of {frames} frames)"
        f"   (target <= 0.25 ms)"
    )
    print(
        f"full frame, compiled kernel only: {t_kernel * 1e3:.3f} ms thread CPU, {w_kernel * 1e3:.3f} ms wall"
    )


def kernel_at(rev: str):
    """``simulator/raycast.py`` at git revision ``rev`` (or the ``.py`` file at path ``rev``) as a module
    of its own (``_raycast_<sha>``, the commit's, or a hash of the file's text); returns (module, sha)."""
    root = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", "-C", str(root), *args], check=True, capture_output=True, text=True
        ).stdout

    if rev.endswith(".py") and Path(rev).is_file():
        src = Path(rev).read_text()
        sha = hashlib.sha1(src.encode()).hexdigest()
    else:
        sha = git("rev-parse", "--verify", f"{rev}^{{commit}}").strip()
        src = git("show", f"{sha}:simulator/raycast.py")
    folder = Path(tempfile.gettempdir()) / f"slamfd-bench-raycast-{sha[:12]}"
    folder.mkdir(exist_ok=True)
    path = folder / f"_raycast_{sha[:12]}.py"
    if not path.exists() or path.read_text() != src:
        path.write_text(src)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = mod
    spec.loader.exec_module(mod)
    return mod, sha


def tables_for(mod, tables) -> tuple:
    """The arrays the kernel of module ``mod`` takes between ``sweep`` and ``seed``, from the working
    tree's :class:`~simulator.raycast.CastTables` ``tables``: by the names of ``mod.CastTables``, or (a
    module without it) the leading ones, as many as its kernel takes."""
    fields = getattr(getattr(mod, "CastTables", None), "_fields", None)
    if fields is None:
        n = len(inspect.signature(mod.cast_frame.py_func).parameters) - 5
        return tuple(tables)[:n]
    return tuple(getattr(tables, f) for f in fields)


def compare(rev: str, scene: Scene, frames: int, rounds: int, after: str | None = None) -> None:
    """Print the caster at ``rev`` against the working tree's (or the file ``after``'s) on ``frames``
    frames of ``scene`` (ABAB)."""
    simulate = sys.modules[Simulator.__module__]  # the module (``simulator.simulate`` is also a function)

    old, sha = kernel_at(rev)
    new = kernel_at(after)[0] if after else None
    full = Simulator(scene)
    poses = [
        (full.pose(k * full.period), full.pose(k * full.period + full.sweep), k * full.period)
        for k in range(frames)
    ]
    if full.index.glass.shape[0]:
        raise SystemExit(f"{scene.name} has glass: --before compares scenes that both kernels can render")
    kernels = {"before": old.cast_frame, "after": new.cast_frame if new else cast_frame}
    args = {
        "before": tables_for(old, full._tables),
        "after": tables_for(new, full._tables) if new else tuple(full._tables),
    }
    n_ret = 0
    for k, (p0, p1, t0) in enumerate(poses):  # identical arrays first (also compiles or loads both)
        a, b = (fn(p0, p1, t0, full.sweep, *args[name], 1000 + k) for name, fn in kernels.items())
        if len(a) != len(b) or any(
            x.dtype != y.dtype or x.tobytes() != y.tobytes() for x, y in zip(a, b, strict=True)
        ):
            raise SystemExit(f"frame {k}: the kernels at {sha[:12]} and in the working tree differ")
        n_ret += len(b[1])

    def kernel_only(name):
        fn, tables = kernels[name], args[name]

        def run():
            for p0, p1, t0 in poses:
                fn(p0, p1, t0, full.sweep, *tables, 12345)

        return run

    def through_simulate(name):
        fn, tables, mine = kernels[name], args[name], full._tables

        def run():
            simulate.cast_frame = fn
            full._tables = tables  # the simulator passes ``*self._tables``: the kernel's own arguments
            try:
                for _ in full.frames(seed=0, frames=frames):
                    pass
            finally:
                simulate.cast_frame = cast_frame
                full._tables = mine

        return run

    print(
        f"== {scene.name}: {rev} ({sha[:12]}) vs {after or 'working tree'}, {frames} frames "
        f"({n_ret / frames:.0f} returns a frame): identical arrays on every frame"
    )
    static = Simulator(Scene(scene.name, scene.static, trajectory=scene.trajectory, sensor={"exact": True}))
    static_poses = [
        (static.pose(k * static.period), static.pose(k * static.period + static.sweep), k * static.period)
        for k in range(frames)
    ]

    static_args = {
        "before": tables_for(old, static._tables),
        "after": tables_for(new, static._tables) if new else tuple(static._tables),
    }

    def static_only(name):
        fn, tables = kernels[name], static_args[name]

        def run():
            for p0, p1, t0 in static_poses:
                fn(p0, p1, t0, static.sweep, *tables, 12345)

        return run

    for label, make in (
        ("kernel only", kernel_only),
        ("full frame through simulate()", through_simulate),
        ("static geometry, no noise", static_only),
    ):
        runs = {name: make(name) for name in kernels}
        times = {name: [] for name in runs}
        for run in runs.values():
            run()  # warm
        for _ in range(rounds):
            for name, run in runs.items():  # ABAB: before, after, before, after, ...
                t = time.thread_time()
                run()
                times[name].append((time.thread_time() - t) / frames)
        med = {name: float(np.median(v)) for name, v in times.items()}
        # each round's ratio: a load that slows one round slows both of its runs alike
        ratio = float(np.median(np.array(times["after"]) / np.array(times["before"])))
        print(
            f"{label:30s} before {med['before'] * 1e3:.4f} ms  after {med['after'] * 1e3:.4f} ms  "
            f"after/before {med['after'] / med['before']:.3f}, per round {ratio:.3f}  (medians of {rounds} "
            f"interleaved rounds, thread CPU a frame; min {min(times['before']) * 1e3:.4f} / "
            f"{min(times['after']) * 1e3:.4f} ms)"
        )


def glass_cost(frames: int, rounds: int, seed: int = 0) -> None:
    """Print the kernel's time a frame on an office floor with its glass panes and without (ABAB)."""
    from scenes.profiles import PROFILES
    from scenes.registry import make_scene

    sims = {}
    for name, glass in (("no glass", 0.0), ("glass", None)):
        params = {"route": "planned"} if glass is None else {"route": "planned", "glass": glass}
        sc = make_scene("office", seed=seed, **params)
        sensor = dict(PROFILES["sick-lms"], rate=5.0)
        sims[name] = Simulator(Scene(sc.name, sc.static, sc.volumes, sc.mobile, sc.trajectory, sensor=sensor))
    runs, counts = {}, {}
    for name, sim in sims.items():
        poses = [
            (sim.pose(k * sim.period), sim.pose(k * sim.period + sim.sweep), k * sim.period)
            for k in range(frames)
        ]
        outs = [
            cast_frame(p0, p1, t0, sim.sweep, *sim._tables, 7 + k) for k, (p0, p1, t0) in enumerate(poses)
        ]
        counts[name] = np.bincount(np.concatenate([o[8] for o in outs]), minlength=21)

        def run(sim=sim, poses=poses):
            for p0, p1, t0 in poses:
                cast_frame(p0, p1, t0, sim.sweep, *sim._tables, 12345)

        runs[name] = run
    times = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            t = time.thread_time()
            run()
            times[name].append((time.thread_time() - t) / frames)
    med = {name: float(np.median(v)) for name, v in times.items()}
    from scenes.kinds import KIND_CODE

    g = counts["glass"]
    print(
        f"== office seed {seed}, {frames} frames: {len(sims['glass'].index.glass)} panes; returns a frame "
        + ", ".join(
            f"{k} {g[KIND_CODE[k]] / frames:.1f}" for k in ("glass", "glass-through", "glass-phantom")
        )
        + f" of {g.sum() / frames:.1f}"
    )
    print(
        f"kernel a frame: no glass {med['no glass'] * 1e3:.4f} ms, glass {med['glass'] * 1e3:.4f} ms, "
        f"ratio {med['glass'] / med['no glass']:.3f} (medians of {rounds} interleaved rounds, thread CPU)"
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100, help="frames for the full-frame timing")
    ap.add_argument(
        "--family",
        action="store_true",
        help="also benchmark make_scene('urban') (the scene family, much larger)",
    )
    ap.add_argument(
        "--before",
        metavar="REV",
        help="compare against simulator/raycast.py at git revision REV, or a .py file (see the docstring)",
    )
    ap.add_argument(
        "--after",
        metavar="FILE",
        help="with --before: time this variant of simulator/raycast.py instead of the working tree's",
    )
    ap.add_argument("--rounds", type=int, default=9, help="interleaved rounds of --before (default: 9)")
    ap.add_argument("--glass", action="store_true", help="time an office floor with and without its glass")
    args = ap.parse_args(argv)
    if args.glass:
        glass_cost(min(args.frames, 60), args.rounds)
        return
    if args.before:
        compare(args.before, urban_scene(frames=max(args.frames, 121)), args.frames, args.rounds, args.after)
        if args.family:
            from scenes.registry import make_scene

            compare(args.before, make_scene("urban", seed=0), min(args.frames, 100), args.rounds, args.after)
        return
    bench(urban_scene(frames=max(args.frames, 121)), args.frames)
    if args.family:
        from scenes.registry import make_scene

        bench(make_scene("urban", seed=0), min(args.frames, 100), ks=(0, 40, 80), shapely_repeat=1)


if __name__ == "__main__":
    main()
