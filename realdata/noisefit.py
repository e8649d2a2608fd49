"""A scanner's range noise, dropouts and mixed pixels, fitted to its real scans (``slamfd fit-noise``).

Every statistic is taken within single scans, on the beam grid (beam ``i`` at ``start + i * resolution``),
so a log's pose errors play no part:

- **Range noise.** For each return whose ``2 h`` beam neighbours (``h`` = :data:`HALF_WINDOW` each side)
  are all returns on one smooth surface, a line is fitted to the neighbours (total least squares) and the
  return's distance ``e`` to it is taken. A range error ``d`` along the beam moves the return ``d cos b``
  off the surface (``b`` the incidence, from the fitted line), and the line itself is off by
  ``sigma cos b / sqrt(2 h)`` at the window's centre, so ``e / (cos b sqrt(1 + 1 / (2 h)))`` has the range
  error's spread. Its robust standard deviation (1.4826 MAD) over the returns seen at an incidence below
  :data:`NOISE_MAX_INCIDENCE` is the fitted noise, minus the range quantization's share ``q^2 / 12`` (the
  quantization step ``q`` is read off the ranges). Tables by range and by incidence are kept beside it.
- **Dropouts.** A beam whose ``2 h`` neighbours are returns on one line (as above) should have hit that
  line too: it is a dropout when it has no return, a hit when it has. The dropout rate is
  ``dropouts / (dropouts + hits)``: with independent dropouts of probability ``p`` both need the same
  ``2 h`` neighbours, so the ratio is ``p`` without bias. Tables by the line's range and incidence there.
- **Incidence reach.** The incidence that :data:`GRAZING_QUANTILE` of the hits stay below, reported
  (it depends on what the scans saw, so it is not fitted as the sensor's grazing limit).
- **Mixed pixels.** At a depth edge (two beam neighbours more than :data:`EDGE_JUMP` apart in range), a
  return that lies between them and far from both (more than :data:`MIXED_MARGIN`) is a mixed pixel, the
  average of the two surfaces a beam straddling the edge sees. The rate is per edge. The simulator has no
  model of them; the rate is reported, not used.

The fitted numbers become a ``sensor:`` block (:func:`sensor_block`, keys of :class:`scenes.sensor.LuxConfig`)
written with its statistics by :func:`write_profile`; :func:`load_profile` reads one back, validated as a
scene's ``sensor:`` block. The random indoor world draws its noise and dropouts from the ranges fitted to
the shared logs (:data:`scenes.profiles.FITTED_INDOOR`, recomputed by ``benchmarks/noisefit_logs.py``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import yaml

from slamfd.core.errors import DatasetError, InputError

__all__ = [
    "BeamScan",
    "NoiseFit",
    "beam_scans_of_frames",
    "beam_scans_of_log",
    "fit_log",
    "fit_logs_table",
    "fit_noise",
    "load_profile",
    "sensor_block",
    "write_profile",
    "write_table",
]

#: Beams each side of a return whose line fit judges it (7-beam windows).
HALF_WINDOW = 3
#: The noise is the spread of the returns seen below this incidence, degrees (beyond it, the small error
#: of the fitted line's direction grows into the residual as ``tan b``).
NOISE_MAX_INCIDENCE = 60.0
#: Neighbours more than this apart in range (m), plus ``EDGE_SLOPE`` times the range, break a surface.
EDGE_JUMP = 0.3
EDGE_SLOPE = 0.05
#: A window is one line when its neighbours' RMS distance to the line is at most this many times the
#: noise expected there (``sigma cos b``), and at most ``LINE_RMS_MAX`` metres.
LINE_RMS_FACTOR = 3.0
LINE_RMS_MAX = 0.05
#: A mixed pixel lies farther than this (m) from both neighbours of a depth edge.
MIXED_MARGIN = 0.1
#: ``max_incidence`` is the incidence this share of the returns on surfaces stays below.
GRAZING_QUANTILE = 0.995
#: Bins of the tables: range (m) and incidence (degrees).
RANGE_BINS = (0.0, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 1000.0)
INCIDENCE_BINS = (0.0, 20.0, 40.0, 60.0, 75.0, 90.0)
#: Candidate range quantization steps, metres (the largest that every range is a multiple of is taken).
QUANTA = (0.1, 0.05, 0.04, 0.02, 0.01, 0.005, 0.002, 0.001)
#: Readings at or above this share of a log's largest reading are "no return": the codes some logs write
#: just below their maximum (Acapulco: 51.15 and 51.14 m, its largest reading 51.25 m).
NO_RETURN_SHARE = 0.97


@dataclass(frozen=True)
class BeamScan:
    """One scan on its beam grid.

    Attributes
    ----------
    ranges : (B,) float64, metres; NaN where the beam has no return (a dropout or nothing in range).
    angles : (B,) float64, radians, the beams' bearings in the sensor frame, increasing.
    """

    ranges: np.ndarray
    angles: np.ndarray


@dataclass(frozen=True)
class NoiseFit:
    """The statistics fitted by :func:`fit_noise`. Lengths in metres, angles in degrees.

    ``range_noise`` is the gaussian range noise (quantization removed), ``quantization`` the range step,
    ``dropout`` the probability that a beam on a surface has no return, ``max_incidence`` the incidence
    that :data:`GRAZING_QUANTILE` of the returns on surfaces stay below, ``mixed_pixel_rate`` the share
    of depth edges with a mixed pixel, ``max_range`` the largest return seen. The tables are lists of
    rows ``[low, high, value, count]`` (value NaN where a bin holds fewer than :data:`MIN_BIN` samples).
    ``samples`` counts the returns that judged the noise, ``beams`` the beams that judged the dropouts,
    ``edges`` the depth edges.
    """

    range_noise: float
    quantization: float
    dropout: float
    max_incidence: float
    mixed_pixel_rate: float
    max_range: float
    scans: int
    samples: int
    beams: int
    edges: int
    noise_by_range: list = field(default_factory=list)
    noise_by_incidence: list = field(default_factory=list)
    dropout_by_range: list = field(default_factory=list)
    dropout_by_incidence: list = field(default_factory=list)


#: A table bin needs this many samples for a value.
MIN_BIN = 30


def _robust_sigma(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return float("nan")
    return float(1.4826 * np.median(np.abs(x - np.median(x))))


def _windows(ranges: np.ndarray, angles: np.ndarray, h: int):
    """Per beam i in [h, B - h): the neighbours' line fit (the 2 h beams i-h..i+h but i).

    Returns (centres (n,), beam unit vectors (n, 2), line point (n, 2), line normal (n, 2), neighbour RMS
    (n,), neighbours all returns on one surface (n,) bool).
    """
    b = len(ranges)
    idx = np.arange(h, b - h)
    off = np.r_[np.arange(-h, 0), np.arange(1, h + 1)]
    nb = idx[:, None] + off[None, :]
    r = ranges[nb]
    a = angles[nb]
    pts = np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
    present = np.isfinite(r).all(axis=1)
    rr = np.where(np.isfinite(r), r, 0.0)
    # a surface: consecutive neighbours (across the centre, two beams apart) within the edge jump
    jumps = np.abs(np.diff(rr, axis=1))
    smooth = (jumps <= EDGE_JUMP + EDGE_SLOPE * rr[:, 1:]).all(axis=1)
    ok = present & smooth
    pts = np.where(np.isfinite(pts), pts, 0.0)
    mean = pts.mean(axis=1)
    c = pts - mean[:, None, :]
    cov = np.einsum("nki,nkj->nij", c, c) / pts.shape[1]
    lam, vec = np.linalg.eigh(cov)
    normal = vec[:, :, 0]
    rms = np.sqrt(np.maximum(lam[:, 0], 0.0))
    beam = np.stack([np.cos(angles[idx]), np.sin(angles[idx])], axis=-1)
    return idx, beam, mean, normal, rms, ok


def _mixed_pixels(ranges: np.ndarray) -> tuple[int, int]:
    """(depth edges, mixed pixels) of one scan's ranges (B,), beams on two smooth surfaces more than the
    edge jump apart in range (each side agreeing with its outer neighbour). A clean edge: two neighbouring
    beams, one on each surface. A mixed pixel: one beam between them, in range between the two surfaces
    and farther than :data:`MIXED_MARGIN` from both. Every edge is one or the other."""
    r = np.asarray(ranges, dtype=np.float64)
    if len(r) < 5:
        return 0, 0

    def near(x, y):
        return np.abs(x - y) <= EDGE_JUMP + EDGE_SLOPE * np.fmin(x, y)

    with np.errstate(invalid="ignore"):
        a, b, c, d = (r[k : len(r) - 3 + k] for k in range(4))  # clean: b | c, a ~ b and c ~ d
        clean = np.isfinite(a + b + c + d) & near(a, b) & near(c, d) & ~near(b, c)
        a, b, c, d, e = (r[k : len(r) - 4 + k] for k in range(5))  # mixed: b | c | d, a ~ b, d ~ e
        lo, hi = np.fmin(b, d), np.fmax(b, d)
        mixed = np.isfinite(a + b + c + d + e) & near(a, b) & near(d, e) & ~near(b, d)
        mixed &= (c > lo + MIXED_MARGIN) & (c < hi - MIXED_MARGIN) & ~near(b, c) & ~near(c, d)
    return int(clean.sum() + mixed.sum()), int(mixed.sum())


def _quantization(ranges: np.ndarray) -> float:
    r = ranges[np.isfinite(ranges)]
    if len(r) == 0:
        return 0.0
    for q in QUANTA:
        if np.mean(np.abs(r / q - np.rint(r / q)) < 1e-3) >= 0.99:
            return q
    return 0.0


def _table(values: np.ndarray, keys: np.ndarray, bins, reduce) -> list:
    rows = []
    for lo, hi in zip(bins[:-1], bins[1:], strict=True):
        sel = (keys >= lo) & (keys < hi)
        n = int(sel.sum())
        v = float(reduce(values[sel])) if n >= MIN_BIN else float("nan")
        rows.append([float(lo), float(hi), v, n])
    return rows


def fit_noise(scans, half_window: int = HALF_WINDOW) -> NoiseFit:
    """Fit range noise, dropouts and mixed pixels to ``scans`` (see the module docstring).

    Parameters
    ----------
    scans : iterable of :class:`BeamScan` (one scanner's scans).
    half_window : int >= 2, beams each side of a return in its line fit.

    Raises
    ------
    InputError
        When ``half_window`` is below 2, or the scans hold too few returns on surfaces to judge the noise.
    """
    h = int(half_window)
    if h < 2:
        raise InputError(f"fit-noise: half_window must be >= 2 beams, but was {half_window}")
    scans = list(scans)
    all_ranges = [np.asarray(s.ranges, dtype=np.float64).reshape(-1) for s in scans]
    q = _quantization(np.concatenate(all_ranges)) if scans else 0.0
    cols = {k: [] for k in ("centre", "expect", "cosb", "rms", "ok", "e")}
    edges = mixed = 0
    for s, ranges in zip(scans, all_ranges, strict=True):
        angles = np.asarray(s.angles, dtype=np.float64).reshape(-1)
        if len(angles) != len(ranges):
            raise InputError(f"fit-noise: a scan has {len(ranges)} ranges but {len(angles)} beam angles")
        if len(ranges) < 2 * h + 1:
            continue
        idx, beam, mean, normal, rms, ok = _windows(ranges, angles, h)
        cosb = np.abs(np.sum(normal * beam, axis=1))
        with np.errstate(divide="ignore", invalid="ignore"):  # where the beam meets the neighbours' line
            expect = np.sum(mean * normal, axis=1) / np.sum(beam * normal, axis=1)
        ok &= np.isfinite(expect) & (expect > 0) & (cosb > 1e-3)
        centre = ranges[idx]
        for k, v in zip(cols, (centre, expect, cosb, rms, ok), strict=False):
            cols[k].append(v)
        cols["e"].append(np.sum((centre[:, None] * beam - mean) * normal, axis=1))
        n_edges, n_mixed = _mixed_pixels(ranges)
        edges += n_edges
        mixed += n_mixed
    c = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in cols.items()}
    ok = c["ok"].astype(bool)
    hit = ok & np.isfinite(c["centre"])
    inc = np.degrees(np.arccos(np.clip(c["cosb"], 0.0, 1.0)))
    res = c["e"] / (np.maximum(c["cosb"], 1e-3) * math.sqrt(1.0 + 1.0 / (2 * h)))
    low = hit & (inc < NOISE_MAX_INCIDENCE)
    if low.sum() < MIN_BIN:
        raise InputError(
            f"fit-noise: only {int(low.sum())} returns lie on a surface seen below "
            f"{NOISE_MAX_INCIDENCE:g} degrees (at least {MIN_BIN} needed)"
        )
    # keep the windows that are one line (neighbour RMS within the noise expected there), then fit again
    sigma0 = _robust_sigma(res[low])
    line = ok & (c["rms"] <= np.minimum(LINE_RMS_FACTOR * max(sigma0, 1e-3) * c["cosb"], LINE_RMS_MAX))
    use = line & low
    total = _robust_sigma(res[use]) if use.sum() >= MIN_BIN else sigma0
    noise = math.sqrt(max(total**2 - q**2 / 12.0, 0.0))
    # dropouts: beams whose neighbours are one line, with or without a return of their own
    judged = line
    miss = (judged & ~np.isfinite(c["centre"])).astype(np.float64)
    beams = int(judged.sum())
    finite = [r[np.isfinite(r)] for r in all_ranges]
    line_hit = line & hit
    return NoiseFit(
        range_noise=noise,
        quantization=q,
        dropout=float(miss[judged].mean()) if beams else float("nan"),
        max_incidence=float(np.quantile(inc[line_hit], GRAZING_QUANTILE)) if line_hit.any() else float("nan"),
        mixed_pixel_rate=mixed / edges if edges else float("nan"),
        max_range=float(max((f.max() for f in finite if len(f)), default=float("nan"))),
        scans=len(scans),
        samples=int(use.sum()),
        beams=beams,
        edges=int(edges),
        noise_by_range=_table(res[use], c["centre"][use], RANGE_BINS, _robust_sigma),
        noise_by_incidence=_table(res[line_hit], inc[line_hit], INCIDENCE_BINS, _robust_sigma),
        dropout_by_range=_table(miss[judged], c["expect"][judged], RANGE_BINS, np.mean),
        dropout_by_incidence=_table(miss[judged], inc[judged], INCIDENCE_BINS, np.mean),
    )


# ------------------------------------------------------------------------------------------ sources


def beam_scans_of_log(log) -> list[BeamScan]:
    """The scans of a :class:`realdata.carmen.CarmenLog` on their beam grids: NaN where the reader dropped
    a reading and where one is at or above :data:`NO_RETURN_SHARE` of the log's largest reading."""
    out = []
    top = max((float(np.max(sc.range)) for sc in log.scans if len(sc.range)), default=math.inf)
    for sc in log.scans:
        n = int(sc.readings)
        if n < 1:
            continue
        angles = sc.start_angle + sc.resolution * np.arange(n)
        ranges = np.full(n, np.nan)
        i = np.rint((np.asarray(sc.angle) - sc.start_angle) / sc.resolution).astype(np.int64)
        ok = (i >= 0) & (i < n)
        ranges[i[ok]] = np.asarray(sc.range)[ok]
        ranges[ranges >= NO_RETURN_SHARE * top] = np.nan
        out.append(BeamScan(ranges, angles))
    return out


def beam_scans_of_frames(frames, config, sensor: int = 0) -> list[BeamScan]:
    """The first echoes of one sensor of simulated frames (:class:`simulator.simulate.Frame`) on the beam
    grid of its settings ``config`` (:class:`scenes.sensor.LuxConfig`), angles increasing."""
    angles = config.beam_angles()
    order = np.argsort(angles)
    out = []
    for fr in frames:
        ranges = np.full(len(angles), np.nan)
        m = (np.asarray(fr.sensor) == sensor) & (np.asarray(fr.echo) == 0)
        ranges[np.asarray(fr.beam)[m]] = np.asarray(fr.range)[m]
        out.append(BeamScan(ranges[order], angles[order]))
    return out


def fit_log(
    path, record: str | None = None, fov: float = math.pi, max_range: float | None = None
) -> NoiseFit:
    """Fit the noise of a CARMEN log's laser (:func:`realdata.carmen.read_log` reads it; its arguments)."""
    from .carmen import read_log

    return fit_noise(beam_scans_of_log(read_log(path, record=record, fov=fov, max_range=max_range)))


def fit_logs_table(paths) -> dict:
    """The fits of several logs (:func:`fit_log`) as the table ``scenes/data/fitted_noise.yaml`` holds:
    ``{"logs": {file name: {range_noise, quantization, dropout, mixed_pixel_rate, max_incidence, scans,
    samples, beams, edges}}, "ranges": {"range_noise": [low, high], "dropout": [low, high]}}`` (metres;
    the ranges span the logs' fits)."""
    logs = {}
    for path in paths:
        fit = fit_log(path)
        logs[Path(path).name] = {
            k: _plain(getattr(fit, k))
            for k in ("range_noise", "quantization", "dropout", "mixed_pixel_rate", "max_incidence")
        } | {k: getattr(fit, k) for k in ("scans", "samples", "beams", "edges")}
    if not logs:
        raise InputError("fit-noise: no log given")
    noise = [v["range_noise"] for v in logs.values()]
    drop = [v["dropout"] for v in logs.values()]
    return {
        "logs": logs,
        "ranges": {
            "range_noise": [round(min(noise), 4), round(max(noise), 4)],
            "dropout": [round(min(drop), 4), round(max(drop), 4)],
        },
    }


def write_table(table: dict, path) -> Path:
    """Write a :func:`fit_logs_table` table as YAML to ``path``; returns the path."""
    path = Path(path)
    names = "".join(f"#   {name}\n" for name in sorted(table["logs"]))
    head = (
        "# Range noise and dropouts fitted to real scans (realdata.noisefit). Recompute with\n"
        f"#   slamfd fit-noise LOG [LOG ...] --out {path.name}\n"
        f"# from the logs:\n{names}"
        "# The random indoor world draws its sensor noise and dropouts within `ranges` (scenes.profiles).\n"
    )
    try:
        path.write_text(head + yaml.safe_dump(table, sort_keys=False))
    except OSError as err:
        raise DatasetError(f"{path}: cannot write the noise table: {err.strerror or err}") from None
    return path


# ------------------------------------------------------------------------------------------ profiles


def sensor_block(fit: NoiseFit, base: dict | None = None) -> dict:
    """A ``sensor:`` block (keys of :class:`scenes.sensor.LuxConfig`) with the fitted noise: ``base``
    (default the ``sick-lms`` profile, a one-scanner rig) with ``range_noise``, ``quantization`` and
    ``dropout`` replaced (rounded to 4 digits)."""
    from scenes.profiles import PROFILES

    block = dict(PROFILES["sick-lms"] if base is None else base)
    block.update(
        range_noise=round(float(fit.range_noise), 4),
        quantization=round(float(fit.quantization), 4),
        dropout=round(min(max(float(fit.dropout), 0.0), 0.9), 4),
    )
    return block


def _plain(x):
    if isinstance(x, float):
        return None if math.isnan(x) else round(x, 6)
    if isinstance(x, list):
        return [_plain(v) for v in x]
    return x


def write_profile(fit: NoiseFit, path, source: str = "", base: dict | None = None) -> Path:
    """Write ``{sensor: <sensor_block>, fit: <statistics>}`` as YAML to ``path``; returns the path."""
    path = Path(path)
    doc = {
        "sensor": sensor_block(fit, base),
        "fit": {"source": source, **{k: _plain(v) for k, v in asdict(fit).items()}},
    }
    head = (
        f"# sensor noise fitted to {source or 'scans'} by realdata.noisefit (slamfd fit-noise);\n"
        "# the sensor: block is a scene's sensor block, fit: holds the statistics it came from\n"
    )
    try:
        path.write_text(head + yaml.safe_dump(doc, sort_keys=False))
    except OSError as err:
        raise DatasetError(f"{path}: cannot write the sensor profile: {err.strerror or err}") from None
    return path


def load_profile(path) -> dict:
    """The ``sensor:`` block of a profile written by :func:`write_profile`, validated as a scene's
    ``sensor:`` block (:meth:`scenes.sensor.LuxConfig.from_dict`, :meth:`scenes.rig.Rig.from_dict`).

    Raises
    ------
    DatasetError
        The file is missing, not YAML or holds no ``sensor:`` mapping.
    SceneError
        A setting is not valid (names the file and the key).
    """
    from scenes.rig import Rig
    from scenes.sensor import LuxConfig

    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as err:
        raise DatasetError(f"{path}: cannot read the sensor profile: {err.strerror or err}") from None
    except yaml.YAMLError as err:
        raise DatasetError(f"{path}: not valid YAML: {err}".replace("\n", " ")) from None
    block = doc.get("sensor") if isinstance(doc, dict) else None
    if not isinstance(block, dict):
        raise DatasetError(f"{path}: a sensor profile needs a 'sensor:' mapping, but had none")
    LuxConfig.from_dict(block, str(path))
    Rig.from_dict(block, str(path))
    return block
