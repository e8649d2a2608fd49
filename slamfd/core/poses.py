"""SE(2) pose maths: the one home of pose composition, point transforms and angle wrapping.

A pose is (x, y, yaw), a float64 array of shape (3,), metres and radians, yaw counter-clockwise. Every
function here wraps yaw to (-pi, pi], the project's one convention.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["compose", "inverse", "inverse_transform", "matrix", "planar", "relative", "transform", "wrap"]


def wrap(a):
    """Wrap angles (radians) to (-pi, pi]."""
    w = np.mod(np.asarray(a, dtype=np.float64) + np.pi, 2.0 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


_TWO_PI = 2.0 * math.pi


def _wrap1(a) -> float:
    """:func:`wrap` of one angle, as a float: the same operations on Python floats (float ``%`` is
    ``np.mod``'s remainder, both Python's convention), the same bits, without numpy's per-call cost (a
    labeled frame wraps some 20 angles through the functions below)."""
    w = (float(a) + math.pi) % _TWO_PI - math.pi
    return math.pi if w == -math.pi else w


def transform(pose, xy) -> np.ndarray:
    """Map points ``xy`` (N, 2) from the frame of ``pose`` (3,) to its parent frame."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return xy @ np.array([[c, s], [-s, c]]) + (pose[0], pose[1])


def inverse_transform(pose, xy) -> np.ndarray:
    """Map points ``xy`` (N, 2) from the parent frame into the frame of ``pose`` (3,)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2) - (pose[0], pose[1])
    return xy @ np.array([[c, -s], [s, c]])


def relative(a, b) -> np.ndarray:
    """Pose of ``b`` in the frame of ``a`` (both (3,) in the same parent frame): ``a^-1 * b``."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    d = inverse_transform(a, b[None, :2])[0]
    return np.array([d[0], d[1], _wrap1(b[2] - a[2])])


def compose(a, b) -> np.ndarray:
    """Pose ``a * b``: ``b`` (3,) given in the frame of ``a`` (3,), expressed in ``a``'s parent frame."""
    p = transform(a, np.asarray(b, dtype=np.float64)[None, :2])[0]
    return np.array([p[0], p[1], _wrap1(a[2] + b[2])])


def inverse(a) -> np.ndarray:
    """The pose ``a^-1`` (3,): the parent frame's origin seen from ``a``."""
    a = np.asarray(a, dtype=np.float64)
    d = inverse_transform(a, np.zeros((1, 2)))[0]
    return np.array([d[0], d[1], _wrap1(-a[2])])


def matrix(pose) -> np.ndarray:
    """The 4x4 rigid transform of a planar pose (3,): rotation about z by yaw, translation (x, y, 0)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = pose[:2]
    return T


def planar(T) -> np.ndarray:
    """The (x, y, yaw) (3,) of a 4x4 (or 3x3) rigid transform: its projection onto the ground plane."""
    T = np.asarray(T, dtype=np.float64)
    return np.array([T[0, -1], T[1, -1], _wrap1(np.arctan2(T[1, 0], T[0, 0]))])
