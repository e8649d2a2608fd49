"""The detector's one typed configuration: every threshold of section IV-B to IV-D, with its default.

Defaults are tuned for the simulated IBEO-Lux rig (range noise sigma_r = 0.04 m, 4 cm range quantization, 0.25
deg beams, five sensors). The config that produced an output is stored with it
(:meth:`DetectorConfig.to_dict`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from slamfd.core.errors import InputError


@dataclass(frozen=True)
class DetectorConfig:
    """Thresholds of clustering (IV-B), characterization (IV-C) and descriptors (IV-D).

    All lengths are metres, all angles radians.

    Parameters
    ----------
    c : float, default 0.3
        Amplification coefficient of eq. 1, in sqrt(m): a point at range ``rho`` (m) from its sensor centre
        has a circular neighbouring window of radius ``w(rho) = c * sqrt(rho)``. Two points ``i``, ``j`` are
        linked iff their distance is at most ``max(w_i, w_j)`` (see :mod:`slamfd.core.clustering`). On
        simulated
        Lux frames 0.3 keeps a pole 1.5 m in front of a wall apart from it up to 25 m. 0.4 joins more of
        each wall (test corridor: completeness 0.91 vs 0.68) but merges half the poles into it (21 pole
        elements vs 39, purity 0.994 vs 0.998, walls as line-segments 77 % vs 82 %).
    min_range : float, default 0.3
        Ranges below this are clamped to it when computing ``w`` (the Lux's minimum range), so a point at the
        sensor centre still has a non-zero window.
    max_isolated : int, default 3
        Clusters of at most this many points are isolated points ``I_t`` (the paper: "three or less points").
    sigma : float, default 0.08
        Distance (m) under which a point counts as a good fit in delta2 (eq. 3): two range-noise standard
        deviations.
    tau1 : float, default 0.05
        A fit is accepted only if delta1 (eq. 2, mean point-to-approximation distance, m) is at most ``tau1``.
    tau2 : float, default 0.8
        A fit is accepted only if delta2 (eq. 3, fraction of points within ``sigma``) is at least ``tau2``.
    min_line_length : float, default 1.0
        A line-segment must also extend at least this far (m) along its line. The paper calls non-salient
        lines *long* line-segments; with it, a short element (a pole whose curvature is buried in the range
        noise) goes on to the circle test instead of passing as a line.
    circle_max_radius : float, default 500.0
        A Taubin circle with a larger radius (or a degenerate fit) is not a circle-arc; the element goes on to
        the spline. Such a set is nearly straight and would have been accepted as a line if it were
        consistent.
    large_radius : float, default 2.0
        Circle-arcs with a radius of at least this are *large-circle-arcs*: the ones whose centres make d2 and
        the ones tested for concentricity (d19, d20). Poles and trunks stay out of it.
    spline_bandwidth : float, default 0.3
        Smallest bandwidth ``h`` (m of arc length) of the smoothing spline's equivalent kernel. The smoothing
        parameter of the penalized objective ``sum (y_i - g(s_i))^2 + lam * int g''(s)^2 ds`` is ``lam =
        h_eff^4 * N / L`` (``N`` points over arc length ``L``), which gives a kernel of width ``h_eff``
        whatever the point density (Silverman 1984).
    spline_min_neighbours : float, default 4.0
        ``h_eff = max(spline_bandwidth, spline_min_neighbours * median point spacing)``: the spline always
        averages over about this many neighbours, so it cannot interpolate point-to-point scatter
        (vegetation).
    smooth_tau1, smooth_tau2 : float, default 0.08, 0.65
        smooth-curve: the spline's delta1 <= ``smooth_tau1`` and delta2 >= ``smooth_tau2``, i.e. the
        silhouette is about as consistent as the sensor noise allows. Looser than ``tau1``/``tau2``: a
        curve is often seen by two sensors whose returns interleave in bearing order (single-sensor subsets
        of parked cars give delta1 0.03-0.05 m, the union 0.05-0.06 m). On 15 frames x 3 seeds of 9
        families this classes 37 % of parked-car elements smooth (19 % with 0.05, 0.8) and 1 % of
        vegetation elements (0 %).
    noisy_tau1, noisy_tau2 : float, default 0.3, 0.3
        noisy-curve: not smooth, but delta1 <= ``noisy_tau1`` and delta2 >= ``noisy_tau2``: a silhouette
        exists but is dispersed well beyond sensor noise. Everything else is non-qualified (no consistent
        silhouette).
    spline_samples : int, default 2
        dist() to a spline is the distance to a polyline that samples each knot interval at this many
        sub-steps. A chord of length h on a curve of radius R is off by at most h^2 / (8 R): with 2 sub-steps
        of 5 cm knot intervals and R >= 0.3 m, under 0.3 mm.
    spline_window : int, default 4
        A point's distance is searched over the spline intervals within this many knots of its own knot (an
        upper bound of the distance to the whole polyline; on 30 urban frames 99.6 % of the elements get the
        class the full search gives, 98.8 % with 2, 99.9 % with 8).
    parallel_tolerance : float, default 5 deg (0.0873 rad)
        Two line-segments are parallel when their incline angles differ by at most this, modulo pi (d17, d18).
    concentric_tolerance : float, default 0.15
        Two large-circle-arcs are concentric when their centres are closer than this fraction of the smaller
        radius (d19, d20).
    """

    c: float = 0.3
    min_range: float = 0.3
    max_isolated: int = 3
    sigma: float = 0.08
    tau1: float = 0.05
    tau2: float = 0.8
    min_line_length: float = 1.0
    circle_max_radius: float = 500.0
    large_radius: float = 2.0
    spline_bandwidth: float = 0.3
    spline_min_neighbours: float = 4.0
    smooth_tau1: float = 0.08
    smooth_tau2: float = 0.65
    noisy_tau1: float = 0.3
    noisy_tau2: float = 0.3
    spline_samples: int = 2
    spline_window: int = 4
    parallel_tolerance: float = math.radians(5.0)
    concentric_tolerance: float = 0.15

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            want_int = f.type in ("int", int)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(f"detector config: {f.name}: must be a number, but was {value!r}")
            if want_int and int(value) != value:
                raise InputError(f"detector config: {f.name}: must be an integer, but was {value!r}")
            if not math.isfinite(value):
                raise InputError(f"detector config: {f.name}: must be finite, but was {value!r}")
            lo, strict = _BOUNDS[f.name]
            if value < lo or (strict and value == lo):
                rel = ">" if strict else ">="
                raise InputError(f"detector config: {f.name}: must be {rel} {lo}, but was {value!r}")
            object.__setattr__(self, f.name, int(value) if want_int else float(value))
        for key in ("tau2", "smooth_tau2", "noisy_tau2"):
            if getattr(self, key) > 1.0:
                value = getattr(self, key)
                raise InputError(f"detector config: {key}: must be <= 1 (a fraction), but was {value!r}")

    def to_dict(self) -> dict[str, float | int]:
        """Return the config as a plain dict (YAML/JSON friendly); :meth:`from_dict` inverts it."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict, source: str = "detector config") -> DetectorConfig:
        """Build a config from a dict; a bad or unknown key raises :class:`~slamfd.core.errors.InputError`
        naming ``source`` (the file, for a config file) and the key, with the nearest valid key."""
        from slamfd.core.errors import did_you_mean

        if not isinstance(data, dict):
            raise InputError(f"{source}: must be a mapping, but was {data!r}")
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise InputError(
                    f"{source}: {key}: unknown key ({did_you_mean(key, sorted(known))}valid keys: "
                    f"{', '.join(sorted(known))}), but was {data[key]!r}"
                )
        try:
            return cls(**data)
        except InputError as err:
            text = str(err)
            if source != "detector config" and text.startswith("detector config"):
                text = source + text[len("detector config") :]
            raise InputError(text) from None

    def to_yaml(self) -> str:
        """Return the config as a YAML mapping (what ``slamfd describe`` stores with the descriptors)."""
        import yaml

        return yaml.safe_dump({"detector": self.to_dict()}, sort_keys=False)

    @classmethod
    def from_yaml(cls, text: str, source: str = "detector config") -> DetectorConfig:
        """Inverse of :meth:`to_yaml` (also accepts a bare mapping without the ``detector`` key); errors
        name ``source``."""
        import yaml

        from slamfd.core import yamlload

        try:
            data = yamlload.load(text) or {}
        except yaml.YAMLError as err:
            raise InputError(f"{source}: not valid YAML: {' '.join(str(err).split())}") from None
        if isinstance(data, dict) and "detector" in data:
            data = data["detector"]
        return cls.from_dict(data, source)


#: Lower bound of every key, and whether the bound is strict.
_BOUNDS: dict[str, tuple[float, bool]] = {
    "c": (0.0, True),
    "min_range": (0.0, True),
    "max_isolated": (0, False),
    "sigma": (0.0, True),
    "tau1": (0.0, True),
    "tau2": (0.0, False),
    "min_line_length": (0.0, False),
    "circle_max_radius": (0.0, True),
    "large_radius": (0.0, False),
    "spline_bandwidth": (0.0, True),
    "spline_min_neighbours": (0.0, False),
    "smooth_tau1": (0.0, True),
    "smooth_tau2": (0.0, False),
    "noisy_tau1": (0.0, True),
    "noisy_tau2": (0.0, False),
    "spline_samples": (1, False),
    "spline_window": (1, False),
    "parallel_tolerance": (0.0, False),
    "concentric_tolerance": (0.0, False),
}
