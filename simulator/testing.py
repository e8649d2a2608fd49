"""slamfd's pytest kit: the Figure 1 scenarios as fixtures, and assertions for your own failure detector and
scan matcher. Installed with slamfd, its plugin (:mod:`simulator.pytest_plugin`, the hooks and fixtures)
loads itself in pytest through the ``pytest11`` entry point ``slamfd`` (``pytest -p no:slamfd`` turns it
off); it imports the cases, and so numpy and numba, only when a test uses a kit fixture.

Fixtures
--------
``figure1_case``
    One test per Figure 1 case (:data:`simulator.scenarios.CASES`): a
    :class:`simulator.scenarios.ScenarioCase` with its frames, true poses, odometry, objective label
    signals and expected label. ``@pytest.mark.slamfd_cases("tunnel", "urban")``, the option
    ``--slamfd-cases`` or the ini value ``slamfd_cases`` choose the cases.
``degenerate_case``
    The same over the cases whose geometry leaves the road axis unobservable (roadside, parallel walls,
    tunnel), for scan matchers.
``scene_file_case``
    One test per scene file listed in the ini value ``slamfd_scenes`` (paths or globs relative to the ini
    file, each optionally ``PATH:+1`` or ``PATH:-1`` for its expected label; without one, the majority of its
    objective labels).
``slamfd_case(name, frames=None, seed=None)`` and ``slamfd_scene(scene_or_path, expected=None, ...)``
    Factories for any case or scene at any size and seed.
``slamfd_settings``
    The kit's settings: ``frames`` (``--slamfd-frames`` / ini ``slamfd_frames``, default 25), ``seed``
    (``--slamfd-seed`` / ``slamfd_seed``, default 0) and ``share`` (``--slamfd-share`` / ``slamfd_share``,
    default 0.8).

Assertions (plain functions, usable without the fixtures)
----------------------------------------------------------
:func:`assert_detector`
    A failure detector (``detector(scans) -> (F,) +1/-1``, or an object with that ``predict``) flags a
    failure case, or passes a favorable one, on at least ``share`` of its frames.
:func:`assert_matcher_degenerate`
    A scan matcher (``matcher(source_xy, target_xy, guess) -> (3,)`` the source frame's pose in the
    target frame) started off the truth along and across the road fails along the road axis, the direction
    the static geometry leaves unobservable (from the true Cramér-Rao bound), and converges across it.
:func:`assert_matcher_recovers`
    The same matcher recovers both offsets on a salient case.

Cases are simulated once per process (and size and seed) and shared by the tests that use them.
"""

from __future__ import annotations

import numpy as np

# the pytest hooks and fixtures live in simulator.pytest_plugin (the pytest11 entry point), which loads the
# cases only when a test uses them; its settings are re-exported here
from .pytest_plugin import DEFAULT_SHARE, KitSettings, settings_of  # noqa: F401
from .scenarios import ScenarioCase

#: Offsets (m) the matcher assertions start a matcher from, along and across the degenerate axis.
DEFAULT_OFFSET = 0.5


# ------------------------------------------------------------------------------------------ assertions


def _decide(detector, case: ScenarioCase, inputs: str) -> np.ndarray:
    if inputs not in ("scans", "frames"):
        raise ValueError(f"inputs must be 'scans' or 'frames', but was {inputs!r}")
    data = case.scans if inputs == "scans" else list(case.frames)
    fn = getattr(detector, "predict", detector)
    if not callable(fn):
        raise TypeError(f"the detector must be callable or have a predict method, but was {detector!r}")
    decisions = np.asarray(fn(data)).reshape(-1)
    if decisions.shape != (len(case),):
        raise AssertionError(
            f"{_name(detector)} gave {decisions.shape[0]} decisions for the {len(case)} frames of {case.name}"
        )
    bad = ~np.isin(decisions, (1, -1))
    if bad.any():
        value = decisions[bad][0].item()
        raise AssertionError(
            f"{_name(detector)} gave {value!r} for a frame of {case.name}: "
            f"decisions are +1 (favorable) or -1 (failure)"
        )
    return decisions.astype(np.int64)


def _name(obj) -> str:
    return getattr(obj, "__qualname__", None) or type(obj).__name__


def _check_share(share: float) -> float:
    share = float(share)
    if not 0.0 < share <= 1.0:
        raise ValueError(f"share must be in (0, 1], but was {share}")
    return share


def assert_detector(detector, case: ScenarioCase, share: float = DEFAULT_SHARE, inputs: str = "scans"):
    """Assert that ``detector`` gives ``case`` its expected label on at least ``share`` of its frames.

    Parameters
    ----------
    detector : callable ``detector(data) -> array (F,)`` of +1 (favorable) / -1 (failure), or an object
        with such a ``predict`` method (a scikit-learn pipeline from scans to decisions, for example).
    case : :class:`simulator.scenarios.ScenarioCase`.
    share : float in (0, 1], the fraction of the frames that must get ``case.expected``.
    inputs : ``"scans"`` (default: the list of (N, 2) point arrays, vehicle frame) or ``"frames"`` (the
        :class:`simulator.simulate.Frame` objects, with ranges, angles, sensors and stamps; use only what a
        real sensor gives, not ``object`` or ``kind``).

    Returns
    -------
    The (F,) decisions.

    Raises
    ------
    AssertionError naming the detector, the case, the share reached and the share asked.
    """
    share = _check_share(share)
    decisions = _decide(detector, case, inputs)
    got = float(np.mean(decisions == case.expected))
    if got + 1e-12 < share:
        what = "flags as failures" if case.expected == -1 else "passes as favorable"
        reason = f", failing on {case.reason}" if case.reason else ""
        raise AssertionError(
            f"{_name(detector)} {what} {got:.0%} of the {len(case)} frames of {case.name} (a "
            f"{'failure' if case.expected == -1 else 'favorable'} case{reason}); the kit asks {share:.0%}"
        )
    return decisions


def _offsets_run(matcher, case: ScenarioCase, offset: float, axis=None):
    """Run ``matcher`` on every consecutive pair from the truth moved ``offset`` along and across ``axis``
    (per pair: from the true Cramér-Rao bound of the target frame when None). Returns (along, across,
    axes): the absolute translation error along and across the axis of each pair, metres."""
    from simulator.labels import crb_covariance, static_mask
    from slam.match import relative

    if len(case) < 2:
        raise ValueError(f"{case.name}: a matcher needs at least 2 frames, but the case has {len(case)}")
    offset = float(offset)
    if not offset > 0:
        raise ValueError(f"offset must be > 0 metres, but was {offset}")
    along, across, axes = [], [], []
    for k in range(1, len(case)):
        target, source = case.frames[k - 1], case.frames[k]
        truth = relative(target.pose, source.pose)
        if axis is None:
            m = static_mask(target.kind)
            cov = crb_covariance(target.xy[m], target.normal[m], target.incidence[m])
            d = np.linalg.eigh(cov[:2, :2])[1][:, -1]
        else:
            d = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
        n = np.array([-d[1], d[0]])
        guess = truth.copy()
        guess[:2] += offset * (d + n)
        est = matcher(np.asarray(source.xy), np.asarray(target.xy), guess.copy())
        est = np.asarray(est, dtype=np.float64)
        if est.shape != (3,):
            raise AssertionError(
                f"{_name(matcher)} gave an estimate of shape {est.shape}, not (3,) x, y, yaw"
            )
        err = est[:2] - truth[:2]
        along.append(abs(float(err @ d)))
        across.append(abs(float(err @ n)))
        axes.append(d)
    return np.array(along), np.array(across), np.array(axes)


def assert_matcher_degenerate(
    matcher,
    case: ScenarioCase,
    offset: float = DEFAULT_OFFSET,
    share: float = DEFAULT_SHARE,
    kept: float = 0.5,
    converged: float = 0.1,
):
    """Assert that ``matcher`` fails along the unobservable axis of a degenerate case, and only there.

    For every consecutive pair of frames the matcher registers frame k (source) against frame k-1
    (target), started from the true relative pose moved ``offset`` metres along the axis the static
    geometry leaves unobservable (the largest translational direction of the true Cramér-Rao bound of the
    target frame: the road axis in a tunnel) and ``offset`` across it. A correct matcher has nothing to
    pull it back along the axis, and everything across it.

    Parameters
    ----------
    matcher : callable ``matcher(source_xy (N, 2), target_xy (M, 2), guess (3,)) -> (3,)``: the estimated
        pose x, y, yaw of the source frame in the target frame (``guess`` is the start).
    case : a degenerate :class:`simulator.scenarios.ScenarioCase` (``degenerate_case``).
    offset : metres the start is moved along and across the axis.
    share : fraction of the pairs that must show it.
    kept : on those pairs the error along the axis is at least ``kept * offset`` (the matcher did not
        invent a correction the scans cannot give).
    converged : and the error across is at most ``converged * offset``.

    Returns
    -------
    (along, across): (F - 1,) absolute errors along and across the axis, metres.
    """
    share = _check_share(share)
    along, across, _ = _offsets_run(matcher, case, offset)
    ok_along = along >= kept * offset
    ok_across = across <= converged * offset
    name = _name(matcher)
    if np.mean(ok_across) + 1e-12 < share:
        raise AssertionError(
            f"{name} does not converge across the road axis of {case.name}: error across it "
            f"{np.median(across):.3f} m (median) from a {offset:g} m offset, within "
            f"{converged * offset:.3f} m on {np.mean(ok_across):.0%} of the pairs; the kit asks {share:.0%}"
        )
    if np.mean(ok_along) + 1e-12 < share:
        raise AssertionError(
            f"{name} recovers the offset along the unobservable road axis of {case.name}: error along it "
            f"{np.median(along):.3f} m (median) from {offset:g} m, at least {kept * offset:.3f} m on only "
            f"{np.mean(ok_along):.0%} of the pairs (the kit asks {share:.0%}); the scans cannot give that "
            f"correction: does the matcher use odometry or a motion model?"
        )
    return along, across


def assert_matcher_recovers(
    matcher,
    case: ScenarioCase,
    offset: float = DEFAULT_OFFSET,
    share: float = DEFAULT_SHARE,
    converged: float = 0.1,
):
    """Assert that ``matcher`` recovers an ``offset`` along and across x on a salient case (errors at most
    ``converged * offset`` on at least ``share`` of the pairs); same matcher interface as
    :func:`assert_matcher_degenerate`. Returns (along, across)."""
    share = _check_share(share)
    along, across, _ = _offsets_run(matcher, case, offset, axis=(1.0, 0.0))
    ok = (along <= converged * offset) & (across <= converged * offset)
    if np.mean(ok) + 1e-12 < share:
        raise AssertionError(
            f"{_name(matcher)} does not recover a {offset:g} m offset on {case.name}: median errors "
            f"{np.median(along):.3f} m along x, {np.median(across):.3f} m across, within "
            f"{converged * offset:.3f} m on {np.mean(ok):.0%} of the pairs; the kit asks {share:.0%}"
        )
    return along, across
