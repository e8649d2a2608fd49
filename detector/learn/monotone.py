"""Physical monotone constraints: which way each column moves the chance that a frame fails.

A learner trained on some families meets, in a family it never saw, values that no training frame had.
Trees do not extrapolate: past the training range they answer with whatever their last leaf held, which
need not be the physically sensible side. A larger Cramér-Rao bound, a wider spread of the solutions
from perturbed priors (a narrow basin of convergence, or a free direction) or a worse-conditioned Hessian
never makes a scan *easier* to register, so the car recipe's second learner is
constrained to a failure probability that is monotone in each such column (scikit-learn's
``monotonic_cst``), by the sign that the physics gives, not by a fit. Measured by leave-one-family-out
(docs/decision.md): the held-out `urban` family goes from 7.6 % to 97 % correct.
"""

from __future__ import annotations

#: +1: a larger value makes a failure more likely; -1: less likely. A column not listed is unconstrained.
FAILURE_DIRECTION: dict[str, int] = {
    "crb_xy": +1,  # Cramér-Rao deviation of the position (m)
    "crb_yaw": +1,  # ... of the heading
    "shape_crb_worst": +1,  # ... of the worst direction of the full information
    "degeneracy/d3": -1,  # Zhang's degeneracy factor per return: larger is better constrained
    "reg_lambda_xy": -1,  # smallest eigenvalue of the registration's translational Hessian
    "reg_lambda_yaw": -1,  # its yaw entry
    "reg_condition": +1,  # condition number of the translational block
    "reg_inliers": -1,  # share of the scan's points with a correspondence
    "reg_spread_xy": +1,  # spread of the solutions from perturbed priors: a narrow basin
    "reg_spread_yaw": +1,
    "shape_ambiguity": -1,  # 1: no other offset fits; 0: a pitch or a corridor's length fits as well
}


def monotonic_cst(columns) -> list[int]:
    """scikit-learn's ``monotonic_cst`` for a learner reading ``columns`` (names, in order).

    The constraint is on the probability of the positive class, +1 (favorable), so a column that makes a
    failure more likely gets -1.

    >>> monotonic_cst(["crb_xy", "reg_inliers", "d1"])
    [-1, 1, 0]
    """
    return [-FAILURE_DIRECTION.get(str(c), 0) for c in columns]
