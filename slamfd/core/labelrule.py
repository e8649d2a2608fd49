"""The label rule: thresholds on the label signals, as data (YAML) stored with every dataset.

A frame is a SLAM failure (-1) when ANY of its signals exceeds its threshold, and favorable (+1) otherwise.
The signals themselves are computed by :mod:`simulator.labels` (simulated frames, from ground truth) and
:mod:`realdata.labels` (real logs, against their corrected poses); the rule is the part that both share
with the dataset format, so it lives here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from slamfd.core import yamlload

from .errors import SpecError, did_you_mean

__all__ = ["GEOMETRY", "PRIOR", "READINGS", "LabelRule", "default_rule", "readings_of"]

#: The named label rules (readings; docs/labels.md). ``geometry``: the Figure 1 reading of the laser alone,
#: crb, ambiguity over the kinematic window, match (the default). ``prior``: the same with the platform's
#: odometry prior, crb as the posterior bound and ambiguity over the odometry's 3-sigma window.
#: ``aberrance/<backend>``: the backend's own displacement error against the truth (one a registered SLAM
#: backend the dataset ran), bounded by the match thresholds.
GEOMETRY = "geometry"
PRIOR = "prior"
READINGS = (GEOMETRY, PRIOR, "aberrance/<backend>")


def readings_of(signals: Mapping) -> list[str]:
    """The named rules (readings) a dataset's ``signals`` (:attr:`slamfd.core.dataset.Dataset.signals`)
    can be labeled by: ``geometry``, ``prior`` when the prior signals are stored, and one
    ``aberrance/<backend>`` per backend column."""
    out = [GEOMETRY]
    if "crb_prior_sigma_xy" in signals:
        out.append(PRIOR)
    out += sorted(k for k in signals if k.startswith("aberrance/"))
    return out


@dataclass(frozen=True)
class LabelRule:
    """Thresholds of the label signals. A frame is -1 when ANY signal exceeds (>) its threshold.

    Parameters
    ----------
    crb_sigma_xy : float >= 0, metres, threshold on the worst translational Cramer-Rao sigma.
    crb_sigma_yaw_deg : float >= 0, degrees, threshold on the yaw Cramer-Rao sigma.
    ambiguity : float >= 0, threshold on :func:`ambiguity` (``exp(-evidence / 10 points)``).
    match_translation : float >= 0, metres, threshold on the matcher's translation error (Table IV: 0.15).
    match_rotation_deg : float >= 0, degrees, threshold on the matcher's rotation error (Table IV: 1.0).

    The dataclass defaults are those of the shipped rule ``slamfd/core/data/default_label_rule.yaml``
    (:func:`default_rule`), calibrated on the Figure 1 scenario tests in ``tests/scenarios/``:

    - ``crb_sigma_xy`` 0.05 m and ``crb_sigma_yaw_deg`` 0.33 deg put 3 sigma of the Cramer-Rao bound
      inside the match tolerance (15 cm, 1 deg). Measured (25 frames, seed 0): the salient cases have
      sigma_xy <= 0.006 m (boulder 0.002-0.006, converging 0.0035, poles 0.001-0.004, urban <= 0.0013);
      one roadside, parallel walls, the tunnel, vegetation and traffic without static geometry reach the
      1000 m cap; the roundabout (concentric arcs) 0.10-0.11 m with a yaw sigma of 0.30-0.34 deg (the
      polyline facets of the rings carry a little information about the rotation about their centre).
    - ``ambiguity`` 0.9: a frame is ambiguous when the truth beats the best second mode by about one
      0.3 m cell or less. Measured: poles every 2 m 0.92-1.66 (every 3.1 m, beyond the 2.9 m window
      radius but reachable from the previous pose at 10 m/s: above 0.9 on 79-100 % of frames; every
      4.5 m: <= 0.004), corridor-like cases and the roundabout >= 1.07, poles every 12 m <= 0.14,
      converging roadsides (15 deg) and urban corners ~0, the roadside with a boulder 0.36-1.34 (median
      0.59; the frames above 0.9 are the first ones of the sequence, whose map holds one or two frames).
    - ``match_translation`` 0.15 m and ``match_rotation_deg`` 1 deg are the paper's Table IV values.

    The figures above were measured with the signals of dataset revision 3. Revision 4 made the geometry
    signals independent of the platform's speed (docs/labels.md, "Speed": no grazing returns in the
    ambiguity, a finer refinement of its far candidate, small-gicp at 2 m and 1 m voxels for match) and
    kept the thresholds: every Figure 1 scenario test still gets its reading.

    ``reading`` names the rule's signals (:data:`READINGS`): ``geometry`` (the default: the Figure 1
    reading of the laser alone), ``prior`` (``crb_prior_*`` and ``ambiguity_prior`` instead of ``crb_*``
    and ``ambiguity``, the same thresholds) or ``aberrance/<backend>`` (that backend's displacement error,
    against ``match_translation`` and ``match_rotation_deg``; a snap-back frame, whose displacement only
    undoes the previous frame's error, is favorable: see :meth:`failures`).
    """

    crb_sigma_xy: float = 0.05
    crb_sigma_yaw_deg: float = 0.33
    ambiguity: float = 0.9
    match_translation: float = 0.15
    match_rotation_deg: float = 1.0
    reading: str = GEOMETRY

    def __post_init__(self):
        ok = self.reading in (GEOMETRY, PRIOR) or (
            self.reading.startswith("aberrance/") and len(self.reading) > len("aberrance/")
        )
        if not ok:
            raise SpecError(
                f"label_rule: reading: must be geometry, prior or aberrance/<backend>, "
                f"but was {self.reading!r}"
            )

    @classmethod
    def from_dict(cls, d, source: str = "label_rule", base: LabelRule | None = None) -> LabelRule:
        """Build a rule from a mapping; keys not given keep their value in ``base`` (default: the
        dataclass defaults, those of the shipped rule).

        Raises
        ------
        SpecError
            naming ``source``, the key and the value: not a mapping, an unknown key (with the nearest
            valid one), a value that is not a real number, or a negative / non-finite threshold.
        """
        if d is None:
            d = {}
        if not isinstance(d, Mapping):
            raise SpecError(f"{source}: label rule must be a mapping of thresholds, but was {d!r}")
        names = [f.name for f in fields(cls)]
        values = {}
        for key, value in d.items():
            if key == "reading":
                if not isinstance(value, str):
                    raise SpecError(f"{source}: reading: must be a rule name (text), but was {value!r}")
                values[key] = value
                continue
            if key not in names:
                raise SpecError(
                    f"{source}: {key}: unknown label rule key ({did_you_mean(key, names)}valid: "
                    f"{', '.join(names)}), but was {value!r}"
                )
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SpecError(f"{source}: {key}: must be a number, but was {value!r}")
            if not math.isfinite(value) or value < 0:
                raise SpecError(f"{source}: {key}: must be a finite number >= 0, but was {value!r}")
            values[key] = float(value)
        return replace(base, **values) if base is not None else cls(**values)

    def to_dict(self) -> dict:
        """The thresholds as a plain dict (the YAML form). The default reading (``geometry``) is left out,
        so that a geometry rule reads as it did before readings were named."""
        d = asdict(self)
        if d["reading"] == GEOMETRY:
            del d["reading"]
        return d

    def to_yaml(self) -> str:
        """The rule as a YAML mapping, the form stored in a dataset's ``label_rule`` attribute."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    @classmethod
    def from_yaml(cls, text: str, source: str = "label_rule") -> LabelRule:
        """Parse a rule from YAML text; raise :class:`SpecError` naming ``source`` on bad YAML or values."""
        try:
            d = yamlload.load(text)
        except yaml.YAMLError as err:
            raise SpecError(f"{source}: not valid YAML: {err}".replace("\n", " ")) from None
        return cls.from_dict(d, source)

    @classmethod
    def load(cls, path) -> LabelRule:
        """Read a rule from a YAML file; errors name the file."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as err:
            raise SpecError(f"{path}: cannot read label rule: {err.strerror or err}") from None
        return cls.from_yaml(text, str(path))

    def failures(self, signals: Mapping) -> dict:
        """Which signal fails, per frame: a dict of boolean arrays keyed ``crb``, ``ambiguity``, ``match``.

        ``signals`` holds ``crb_sigma_xy`` (m), ``crb_sigma_yaw`` (rad), ``ambiguity``, and either
        ``match_translation`` (m) and ``match_rotation`` (rad) (the names of
        :attr:`slamfd.core.dataset.Dataset.signals`) or both together as ``match_error`` ((2,) or (F, 2):
        metres, radians, the stored column), each a scalar or shape (F,). A NaN signal never fails.

        With the ``prior`` reading, ``crb`` and ``ambiguity`` are read from ``crb_prior_sigma_xy``,
        ``crb_prior_sigma_yaw`` and ``ambiguity_prior``. With ``aberrance/<backend>`` the one group is
        ``aberrance``, from ``signals["aberrance/<backend>"]`` ((4,) or (F, 4): the translation (m) and
        rotation (rad) error of the frame's displacement, then of the displacement from two frames
        before): the frame fails when both its own error and the two-frame one exceed a threshold, so a
        snap-back frame (whose displacement undoes the previous frame's aberrant one, its two-frame
        error small) is favorable and the failure stays with the frame that went wrong.

        Raises
        ------
        SpecError
            When the signals of the rule's reading are missing (the dataset did not compute them).
        """
        if self.reading.startswith("aberrance/"):
            if self.reading not in signals:
                have = ", ".join(k for k in signals if k.startswith("aberrance/")) or "none"
                raise SpecError(
                    f"label rule reading {self.reading}: the dataset holds no such signal "
                    f"(aberrance signals: {have}); generate it with that backend"
                )
            ab = np.asarray(signals[self.reading], dtype=np.float64)
            t = np.fmin(ab[..., 0], ab[..., 2])  # fmin: a NaN two-frame error leaves the frame's own
            r = np.fmin(ab[..., 1], ab[..., 3])
            return {"aberrance": (t > self.match_translation) | (r > math.radians(self.match_rotation_deg))}
        keys = ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity")
        if self.reading == PRIOR:
            keys = ("crb_prior_sigma_xy", "crb_prior_sigma_yaw", "ambiguity_prior")
            if keys[0] not in signals:
                raise SpecError(
                    "label rule reading prior: the dataset holds no prior signals (crb_prior_sigma_xy, "
                    "ambiguity_prior); generate it with --signals prior"
                )
        sxy = np.asarray(signals[keys[0]], dtype=np.float64)
        syaw = np.asarray(signals[keys[1]], dtype=np.float64)
        amb = np.asarray(signals[keys[2]], dtype=np.float64)
        if "match_translation" in signals:
            mt = np.asarray(signals["match_translation"], dtype=np.float64)
            mr = np.asarray(signals["match_rotation"], dtype=np.float64)
        else:
            merr = np.asarray(signals["match_error"], dtype=np.float64)
            mt, mr = merr[..., 0], merr[..., 1]
        return {
            "crb": (sxy > self.crb_sigma_xy) | (syaw > math.radians(self.crb_sigma_yaw_deg)),
            "ambiguity": amb > self.ambiguity,
            "match": (mt > self.match_translation) | (mr > math.radians(self.match_rotation_deg)),
        }

    def apply(self, signals: Mapping) -> np.ndarray:
        """Labels (int8, +1 favorable / -1 failure) of frames from their signals (see :meth:`failures`).

        Returns an int8 array of the frames' shape (0-d for the signals of one frame).
        """
        f = self.failures(signals)
        bad = np.logical_or.reduce(list(f.values()))
        return np.where(bad, -1, 1).astype(np.int8)


def default_rule() -> LabelRule:
    """The shipped default rule, read from ``slamfd/core/data/default_label_rule.yaml``."""
    text = resources.files("slamfd.core").joinpath("data/default_label_rule.yaml").read_text()
    return LabelRule.from_yaml(text, "slamfd/core/data/default_label_rule.yaml")
