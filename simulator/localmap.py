"""The local map M_{t-1} that the ``ambiguity`` and ``match`` label signals score a scan against.

M_{t-1} holds every return of the previous ``K`` frames (:data:`MAP_FRAMES`), placed with their TRUE
poses: the map a SLAM that has been right so far would have. Mobile objects and vegetation stay in it,
as they would in a real map (so moving traffic and random foliage hurt the matcher, as they should).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .match import inverse_transform, relative, transform

#: Number of previous frames in the local map M_{t-1}. At 12.5 Hz and 10 m/s, 5 frames cover 4 m of
#: road: enough overlap for matching, short enough that a label stays local to its frame.
MAP_FRAMES = 5


class LocalMap:
    """A sliding window of the last ``frames`` scans in the world frame, placed at their true poses.

    Parameters
    ----------
    frames : int >= 1, the window length K.
    """

    def __init__(self, frames: int = MAP_FRAMES):
        if int(frames) < 1:
            raise ValueError(f"local map frames must be >= 1, but was {frames!r}")
        self.frames = int(frames)
        self._scans: deque = deque(maxlen=self.frames)
        self._poses: deque = deque(maxlen=self.frames)
        self._clouds: deque = deque(maxlen=self.frames)
        self._last_pose: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self._scans)

    @property
    def last_pose(self) -> np.ndarray | None:
        """True world pose (3,) of the newest frame in the map (frame t-1), or None when empty."""
        return self._last_pose

    def add(self, pose, xy, cloud=None) -> None:
        """Add a scan: ``xy`` (N, 2) in its vehicle frame, taken at the true world ``pose`` (3,).

        ``cloud`` is the scan's matcher cloud (:func:`simulator.match.prepare`), kept to build the
        matcher's target without preparing the map again.
        """
        pose = np.asarray(pose, dtype=np.float64)
        self._scans.append(transform(pose, xy))
        self._poses.append(pose.copy())
        self._clouds.append(cloud)
        self._last_pose = pose.copy()

    def points_world(self) -> np.ndarray:
        """All map points (M, 2), world frame."""
        if not self._scans:
            return np.zeros((0, 2))
        return np.concatenate(list(self._scans))

    def clouds(self) -> list:
        """(cloud, pose) of every frame: its matcher cloud (or None) and its pose (3,) in frame t-1."""
        return [(c, relative(self._last_pose, p)) for c, p in zip(self._clouds, self._poses, strict=True)]

    def points(self) -> np.ndarray:
        """All map points (M, 2) in the vehicle frame of the newest frame (t-1)."""
        if self._last_pose is None:
            return np.zeros((0, 2))
        return inverse_transform(self._last_pose, self.points_world())
