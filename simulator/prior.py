"""The odometry-prior reading of the label signals (docs/labels.md, the ``prior`` rule).

The ``geometry`` signals of :mod:`simulator.labels` judge the scan alone: ``crb`` inverts its Fisher
information with a vanishing prior, and ``ambiguity`` searches the kinematic window (how far the platform
can move in one scan period). A SLAM also has its odometry. With it, a direction the scan does not
constrain is harmless, and only a competitor inside the odometry's uncertainty can mislead the matcher:

- ``crb_prior_sigma_xy`` (m), ``crb_prior_sigma_yaw`` (rad): the posterior Cramer-Rao bound,
  ``(I_scan + I_odom)^-1``, with ``I_odom = diag(1 / s_xy^2, 1 / s_xy^2, 1 / s_yaw^2)`` the information of
  the frame's odometry increment (:func:`odometry_sigmas`);
- ``ambiguity_prior``: :func:`simulator.labels.ambiguity` over the disc of radius ``3 s_xy`` around the
  odometry's prediction (instead of the kinematic window around the previous pose), with rotations up to
  ``3 s_yaw`` (at most the geometry reading's 1.5 degrees). When that disc lies within
  :data:`simulator.labels.AMBIGUITY_FAR` of the truth, no displacement far from the truth can compete
  and the signal is 0 without a search: even a scan with little evidence (which the geometry reading calls
  ambiguous) cannot pull a matcher started at the prediction out of the window.

The increment's sigmas are those of the platform's gaussian odometry error (:class:`scenes.sensor.LuxConfig`
``odom_noise``, ``odom_yaw_noise``, ``odom_turn_noise``) at the frame's true motion; the systematic terms
(scale, slip) and the heavy tail are not in them, as a SLAM's odometry model would not know them.
"""

from __future__ import annotations

import math

import numpy as np

from slamfd.core.observability import bound_of, fisher_information, sigmas_of

#: Sigmas (m, rad) below which an odometry increment counts as exact: the floor of its information.
MIN_SIGMA = 1e-6
#: The prior windows are this many sigmas of the increment.
WINDOW_SIGMAS = 3.0
#: The largest rotation (degrees) the prior ambiguity tries, as the geometry reading's.
MAX_YAW_DEG = 1.5


def odometry_sigmas(config, delta) -> tuple[float, float]:
    """The standard deviations (translation m, per axis; yaw rad) of the odometry increment of a frame
    whose true motion is ``delta`` (3,) (frame t in frame t-1), for sensor settings ``config``
    (:class:`scenes.sensor.LuxConfig`): ``odom_noise * d`` and ``odom_yaw_noise * d + odom_turn_noise *
    |dyaw|``, d the distance travelled."""
    d = math.hypot(float(delta[0]), float(delta[1]))
    sxy = float(getattr(config, "odom_noise", 0.0)) * d
    syaw = float(getattr(config, "odom_yaw_noise", 0.0)) * d
    syaw += float(getattr(config, "odom_turn_noise", 0.0)) * abs(float(delta[2]))
    return sxy, syaw


def posterior_sigmas(info, sxy: float, syaw: float) -> tuple[float, float]:
    """``(sigma_xy, sigma_yaw)`` of the posterior bound ``(info + I_odom)^-1`` (see the module docstring);
    ``info`` (3, 3) is the scan's Fisher information."""
    prior = np.diag([max(sxy, MIN_SIGMA) ** -2, max(sxy, MIN_SIGMA) ** -2, max(syaw, MIN_SIGMA) ** -2])
    return sigmas_of(bound_of(np.asarray(info, dtype=np.float64) + prior))


def prior_signals(
    frame, static, map_xy, true_delta, odom_delta, config, ambiguity, far: float = 0.5, info=None
) -> dict:
    """The prior signals of one frame.

    Parameters
    ----------
    frame : a simulated frame (``xy``, ``normal``, ``incidence``).
    static : (N,) bool, its static returns (:func:`simulator.labels.static_mask`).
    map_xy : (M, 2) the local map in frame t-1, or None when it is empty (then ``ambiguity_prior`` is NaN).
    true_delta, odom_delta : (3,) the true and the odometry increment (frame t in frame t-1).
    config : the sequence's :class:`scenes.sensor.LuxConfig`.
    ambiguity : :func:`simulator.labels.ambiguity` (passed in: this module sits beside it).
    far : metres, its :data:`~simulator.labels.AMBIGUITY_FAR`.
    info : (3, 3) the Fisher information of the static returns
        (:func:`slamfd.core.observability.fisher_information`), when already computed.

    Returns
    -------
    dict with ``crb_prior_sigma_xy`` (m), ``crb_prior_sigma_yaw`` (rad) and ``ambiguity_prior``.
    """
    sxy, syaw = odometry_sigmas(config, true_delta)
    if info is None:
        info = fisher_information(frame.xy[static], frame.normal[static], frame.incidence[static])
    pxy, pyaw = posterior_sigmas(info, sxy, syaw)
    amb = float("nan")
    window = WINDOW_SIGMAS * sxy
    reach = window + math.hypot(float(odom_delta[0] - true_delta[0]), float(odom_delta[1] - true_delta[1]))
    if map_xy is not None and len(map_xy) and reach <= far:
        amb = 0.0  # no candidate of the window is far from the truth: nothing competes
    elif map_xy is not None and len(map_xy):
        yaw = min(MAX_YAW_DEG, math.degrees(WINDOW_SIGMAS * syaw))
        amb = ambiguity(
            frame.xy,
            map_xy,
            true_delta,
            window,
            center=np.asarray(odom_delta[:2], dtype=np.float64),
            yaws_deg=(-yaw, 0.0, yaw) if yaw > 0 else (0.0,),
        )
    return {"crb_prior_sigma_xy": pxy, "crb_prior_sigma_yaw": pyaw, "ambiguity_prior": amb}
