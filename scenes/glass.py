"""Glass panes cut into walls, for the families and the random world (the material: :class:`Glass`)."""

from __future__ import annotations

import numpy as np

from .model import Glass, Polyline

#: Length of a pane cut into a wall segment, metres (a window or a glass partition module).
PANE_LENGTH = (1.0, 4.0)
#: Least wall left on either side of a pane, metres.
PANE_MARGIN = 0.1


def random_glass(rng: np.random.Generator) -> Glass:
    """A glass material drawn for one building: a pane return of 0.6-1 at normal incidence, halved at
    8-25 degrees, and a reflectance at normal incidence of 0.04 (float glass) to 0.3 (a coated pane)."""
    return Glass(
        pane_return=float(rng.uniform(0.6, 1.0)),
        pane_angle_deg=float(rng.uniform(8.0, 25.0)),
        reflectance=float(rng.uniform(0.04, 0.3)),
    )


def glaze(
    rng: np.random.Generator, static: list, share: float, glass: Glass | None = None, reflectivity=0.3
) -> list:
    """``static`` with glass panes cut into its walls: every segment of a polyline of kind ``wall`` long
    enough gets, with probability ``share``, one pane of :data:`PANE_LENGTH` at a random place along it.

    The wall is split around the pane (the same line, so a route planned against the walls stays clear).
    Nothing is drawn when ``share`` is 0: the list comes back as it was, and ``rng`` is untouched.

    Parameters
    ----------
    rng : the generator the panes are drawn from.
    static : list of static objects; only polylines of kind ``wall`` are glazed.
    share : float in [0, 1], probability that a wall segment holds a pane.
    glass : the panes' material; default :func:`random_glass`, drawn once for the call.
    reflectivity : remission of the panes' own returns.

    Returns
    -------
    list
        The static objects, each glazed wall replaced by its wall pieces and panes, in order along it.
    """
    if share <= 0.0:
        return list(static)
    if glass is None:
        glass = random_glass(rng)
    out = []
    for obj in static:
        if not isinstance(obj, Polyline) or obj.kind != "wall":
            out.append(obj)
            continue
        pts = obj.points
        current = [pts[0]]
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            length = float(np.hypot(*(b - a)))
            if length >= PANE_LENGTH[0] + 2 * PANE_MARGIN and rng.random() < share:
                pane = rng.uniform(PANE_LENGTH[0], min(PANE_LENGTH[1], length - 2 * PANE_MARGIN))
                s0 = rng.uniform(PANE_MARGIN, length - PANE_MARGIN - pane)
                u = (b - a) / length
                p0, p1 = a + s0 * u, a + (s0 + pane) * u
                current.append(p0)
                out.append(Polyline(np.array(current), obj.reflectivity, "wall"))
                out.append(Polyline(np.array([p0, p1]), reflectivity, "glass", glass))
                current = [p1]
            current.append(b)
        if len(current) >= 2:
            out.append(Polyline(np.array(current), obj.reflectivity, "wall"))
    return out
