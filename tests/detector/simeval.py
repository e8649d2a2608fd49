"""Ground-truth evaluation of the detector on simulated frames (tests only: the detector never sees this)."""

from __future__ import annotations

import numpy as np

from detector import extract
from detector.characterize import CIRCLE, LINE, NOISY, NON_QUALIFIED
from scenes.kinds import KIND_CODE

#: Which element classes count as agreeing with an object kind.
EXPECTED = {
    KIND_CODE["wall"]: {LINE},
    KIND_CODE["pole"]: {CIRCLE},
    KIND_CODE["vegetation"]: {NOISY, NON_QUALIFIED},
}


def evaluate(frames, config=None, min_object_points=4, max_range=np.inf):
    """Point-weighted cluster purity and completeness against ground-truth object ids, and per-kind class
    agreement (fraction of elements whose majority kind is in :data:`EXPECTED` that got an expected class).
    Completeness counts only returns within ``max_range`` (m) of the vehicle origin.

    Returns
    -------
    dict with ``purity``, ``completeness`` (floats in [0, 1]) and ``agreement`` {kind code: (agree, total)}.
    """
    pur_num = pur_den = comp_num = comp_den = 0
    agree = {k: [0, 0] for k in EXPECTED}
    for f in frames:
        a = extract(f.xy, config=config)
        lab = a.labels
        obj = np.asarray(f.object)
        kind = np.asarray(f.kind)
        el = a.elements
        for j in range(len(el)):
            idx = el.index[el.offsets[j] : el.offsets[j + 1]]
            ids, cnt = np.unique(obj[idx], return_counts=True)
            pur_num += cnt.max()
            pur_den += idx.size
            major = ids[np.argmax(cnt)]
            k = int(np.bincount(kind[idx]).argmax())
            if k in agree and major >= 0:
                agree[k][1] += 1
                agree[k][0] += int(el.cls[j]) in EXPECTED[k]
        for o in np.unique(obj):
            if o < 0:
                continue
            m = (obj == o) & (np.hypot(f.xy[:, 0], f.xy[:, 1]) <= max_range)
            if m.sum() < min_object_points or kind[m][0] == KIND_CODE["vegetation"]:
                continue  # a hedge's returns are not one consistent surface
            inel = lab[m]
            inel = inel[inel >= 0]
            comp_num += np.bincount(inel).max() if inel.size else 0
            comp_den += m.sum()
    return {
        "purity": pur_num / max(pur_den, 1),
        "completeness": comp_num / max(comp_den, 1),
        "agreement": {k: tuple(v) for k, v in agree.items()},
    }
