"""The CorAl-style verifier (realdata/verifier.py) on held-out real logs: misalignments injected into the
consecutive scan pairs of the corrected CARMEN logs, trained on five logs, tested on the four others.

The model (logistic or forest) is chosen by leave-one-log-out cross-validation on the training logs only
(balanced accuracy); the test logs are scored once, with the chosen model. Run from the project root:

    python benchmarks/verifier.py [CARMEN_DIR]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from sklearn.metrics import balanced_accuracy_score, roc_auc_score

from realdata.carmen import read_log
from realdata.verifier import Verifier, injected_pairs

TRAIN = ("intel", "aces", "acapulco", "belgioioso", "edmonton")
TEST = ("fhw", "freiburg-101", "orebro", "seattle")


def main(folder: Path) -> None:
    t0 = time.perf_counter()
    data = {}
    for i, name in enumerate(TRAIN + TEST):
        clog = read_log(folder / f"{name}-corrected.log.gz")
        X, y, _ = injected_pairs([s.xy for s in clog.scans], [s.pose for s in clog.scans], seed=i)
        data[name] = (X, y)
    print(f"features of {sum(len(v[1]) for v in data.values())} pairs: {time.perf_counter() - t0:.1f} s")
    cv = {}
    for model in ("logistic", "forest"):
        scores = []
        for held in TRAIN:
            X = np.vstack([data[n][0] for n in TRAIN if n != held])
            y = np.concatenate([data[n][1] for n in TRAIN if n != held])
            v = Verifier(model=model).fit(X, y)
            scores.append(balanced_accuracy_score(data[held][1], v.predict(data[held][0])))
        cv[model] = float(np.mean(scores))
        each = ", ".join(f"{s:.3f}" for s in scores)
        print(f"cv {model}: balanced accuracy {cv[model]:.3f} ({each})")
    model = max(cv, key=cv.get)
    v = Verifier(model=model).fit(
        np.vstack([data[n][0] for n in TRAIN]), np.concatenate([data[n][1] for n in TRAIN])
    )
    print(f"chosen: {model}; trained on {', '.join(TRAIN)}")
    for name in TEST:
        X, y = data[name]
        p, s = v.predict(X), v.score(X)
        print(
            f"{name}: {len(y)} pairs, {100 * (y == 1).mean():.1f} % misaligned; "
            f"accuracy {(p == y).mean():.3f}, "
            f"balanced {balanced_accuracy_score(y, p):.3f}, ROC AUC {roc_auc_score(y == 1, s):.3f}"
        )
    print(f"{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    default = Path(__file__).resolve().parents[2] / "shared" / "data" / "carmen"
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else default)
