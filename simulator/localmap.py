"""The local map M_{t-1} that the ``ambiguity`` and ``match`` label signals score a scan against.

M_{t-1} holds the returns of ``K`` previous frames (:data:`MAP_FRAMES`), placed with their TRUE poses: the
map a SLAM that has been right so far would have. Mobile objects and vegetation stay in it, as they would
in a real map (so moving traffic and random foliage hurt the matcher, as they should).

The map covers a DISTANCE, not a frame count. It always holds the newest frame t-1; the other ``K - 1``
are the frames nearest to ``j * spacing`` metres of travel behind it (``j = 1 .. K - 1``, default
:data:`MAP_SPACING`), each older than the one before. A car at 10 m/s and 12.5 Hz moves 0.8 m a frame, so
its map is its last five frames, 3.2 m of road behind t-1; a robot at 1 m/s gets the same 3.2 m from every
tenth frame. A map of the last five frames would cover 0.3 m there: a displaced scan would lose the map at
its ends, and a repetitive scene (a rack aisle) would look unique only because the map was short. The
keyframes are chosen from the frames themselves (their travel along the true path), so a frame's map does
not depend on where a shard of frames began once the buffer (:attr:`LocalMap.buffer`) is full.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from slam.match import inverse_transform, relative, transform
from slamfd.core.errors import InputError

#: Number of frames in the local map M_{t-1}.
MAP_FRAMES = 5

#: Travel between the map's frames, metres: a car's step at 10 m/s and 12.5 Hz.
MAP_SPACING = 0.8

#: Most frames a local map keeps to choose its keyframes from: a robot at 0.1 m/s still gets a map
#: reaching back ``MAP_BUFFER_MAX`` frames.
MAP_BUFFER_MAX = 64


def map_buffer(step: float, frames: int = MAP_FRAMES, spacing: float = MAP_SPACING) -> int:
    """Frames to keep so that ``frames`` keyframes ``spacing`` m apart are available at ``step`` m a frame
    (at least ``frames``, at most :data:`MAP_BUFFER_MAX`)."""
    if not step > 0:
        return MAP_BUFFER_MAX
    need = int(math.ceil((frames - 1) * spacing / step - 1e-9)) + 2
    return int(min(max(need, frames), MAP_BUFFER_MAX))


class LocalMap:
    """The last scans in the world frame, placed at their true poses; ``frames`` of them spread over
    ``spacing`` m of travel each.

    Parameters
    ----------
    frames : int >= 1, the number of frames K in the map.
    spacing : float >= 0, metres of travel between the map's frames (0: the last ``frames`` frames).
    buffer : int >= frames, how many recent frames to choose them from (default ``frames``: the last K).
    """

    def __init__(self, frames: int = MAP_FRAMES, spacing: float = MAP_SPACING, buffer: int | None = None):
        if int(frames) < 1:
            raise InputError(f"local map frames must be >= 1, but was {frames!r}")
        if not (math.isfinite(spacing) and spacing >= 0):
            raise InputError(f"local map spacing must be a number >= 0 m, but was {spacing!r}")
        buffer = int(frames) if buffer is None else int(buffer)
        if buffer < int(frames):
            raise InputError(f"local map buffer must be >= frames ({frames}), but was {buffer!r}")
        self.frames, self.spacing, self.buffer = int(frames), float(spacing), buffer
        self._scans: deque = deque(maxlen=buffer)
        self._poses: deque = deque(maxlen=buffer)
        self._clouds: deque = deque(maxlen=buffer)
        self._travel: deque = deque(maxlen=buffer)
        self._last_pose: np.ndarray | None = None
        self._chosen: list[int] | None = None
        self._points: np.ndarray | None = None  # points() until the next add

    def __len__(self) -> int:
        """Number of frames in the map (at most ``frames``)."""
        return len(self._selection())

    @property
    def last_pose(self) -> np.ndarray | None:
        """True world pose (3,) of the newest frame in the map (frame t-1), or None when empty."""
        return self._last_pose

    def add(self, pose, xy, cloud=None) -> None:
        """Add a scan: ``xy`` (N, 2) in its vehicle frame, taken at the true world ``pose`` (3,).

        ``cloud`` is the scan's matcher cloud (:func:`slam.match.prepare`), kept to build the
        matcher's target without preparing the map again.
        """
        pose = np.asarray(pose, dtype=np.float64)
        travel = 0.0
        if self._last_pose is not None:
            travel = self._travel[-1] + math.hypot(pose[0] - self._last_pose[0], pose[1] - self._last_pose[1])
        self._scans.append(transform(pose, xy))
        self._poses.append(pose.copy())
        self._clouds.append(cloud)
        self._travel.append(travel)
        self._last_pose = pose.copy()
        self._chosen = None
        self._points = None

    def _selection(self) -> list[int]:
        """Buffer indices of the map's frames, oldest first: the newest frame, then for each ``j`` the
        frame nearest ``j * spacing`` m of travel behind it among those older than the last chosen (keeping
        enough older frames for the picks to come, so the map has ``min(frames, buffered)`` frames)."""
        if self._chosen is None:
            n = len(self._travel)
            if n == 0:
                self._chosen = []
            else:
                s = np.asarray(self._travel)
                chosen = [n - 1]
                for j in range(1, min(self.frames, n)):
                    # leave at least one older frame for each pick still to come
                    lo, older = min(self.frames, n) - 1 - j, chosen[-1]
                    gap = np.abs((s[-1] - s[lo:older]) - j * self.spacing)
                    chosen.append(int(older - 1 - np.argmin(gap[::-1])))  # ties: the newer frame
                self._chosen = chosen[::-1]
        return self._chosen

    def points_world(self) -> np.ndarray:
        """All map points (M, 2), world frame."""
        chosen = self._selection()
        if not chosen:
            return np.zeros((0, 2))
        return np.concatenate([self._scans[i] for i in chosen])

    def clouds(self) -> list:
        """(cloud, pose) of every map frame: its matcher cloud (or None) and its pose (3,) in frame t-1."""
        return [(self._clouds[i], relative(self._last_pose, self._poses[i])) for i in self._selection()]

    def points(self) -> np.ndarray:
        """All map points (M, 2) in the vehicle frame of the newest frame (t-1); read-only (made once
        between two :meth:`add` calls)."""
        if self._last_pose is None:
            return np.zeros((0, 2))
        if self._points is None:
            self._points = inverse_transform(self._last_pose, self.points_world())
            self._points.setflags(write=False)
        return self._points
