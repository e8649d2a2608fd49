"""The one progress display of slamfd's long commands (``generate``, ``describe``, ``quickstart``, ...).

Every display is made the same way, by :func:`progress_bar`:

- on a terminal (stderr is a TTY): a tqdm bar on stderr;
- anywhere else (a pipe, a log file, CI, a notebook's captured stderr): one plain line at most every
  :data:`LINE_INTERVAL` seconds, ``generate: 500/2000 frames (25 %), 12 s``, and a last line when the work
  ends, so that a log shows the work advancing without a bar's carriage returns filling it with partial
  lines.

A command's ``--quiet`` / ``--no-progress`` switches both off.
"""

from __future__ import annotations

import sys
import time

#: Seconds between two progress lines off a terminal.
LINE_INTERVAL = 5.0


def progress_bar(
    total: int, desc: str, enabled: bool = True, *, initial: int = 0, leave: bool = True, unit: str = "frame"
):
    """A progress display of ``total`` units on stderr (see the module docstring), or None when ``enabled``
    is false.

    Parameters
    ----------
    total : the number of units (frames) to do.
    desc : the label before the bar.
    enabled : False: no display (the command's quiet switch).
    initial : units already done (a resumed generation).
    leave : keep the finished bar on the screen (a terminal's bar only).
    unit : the unit's name.

    Returns
    -------
    tqdm.tqdm, LineProgress or None
        Call ``update(n)`` and ``close()`` on it when it is not None.
    """
    stream = sys.stderr
    if not enabled:
        return None
    if not _is_terminal(stream):
        return LineProgress(total, desc, stream, initial=initial, unit=unit)
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit=unit,
        unit_scale=False,  # counts as they are: "23/372 frame", never "23.0/372"
        dynamic_ncols=True,
        desc=desc,
        leave=leave,
        file=stream,
    )


class LineProgress:
    """Progress as plain lines (off a terminal): ``update(n)`` prints ``DESC: DONE/TOTAL UNITs (P %), S s``
    when :data:`LINE_INTERVAL` seconds have passed since the start or the last line; ``close()`` prints
    the last one, ``DESC: DONE/TOTAL UNITs in S s``, if any line was printed or the work took that long.

    Parameters
    ----------
    total, desc, initial, unit : as :func:`progress_bar`.
    stream : where the lines go (stderr).
    interval : seconds between lines (default :data:`LINE_INTERVAL`).
    clock : the time source, seconds (``time.monotonic``).
    """

    def __init__(self, total: int, desc: str, stream, *, initial: int = 0, unit: str = "frame",
                 interval: float | None = None, clock=time.monotonic):  # fmt: skip
        self.total, self.desc, self.stream, self.unit = int(total), desc, stream, unit
        self.n = int(initial)
        self.interval = float(LINE_INTERVAL if interval is None else interval)
        self.clock = clock
        self.start = self.last = clock()
        self.lines = 0
        self.closed = False

    def update(self, n: int = 1) -> None:
        """Count ``n`` more items; print a line when ``interval`` seconds passed since the last."""
        self.n += int(n)
        now = self.clock()
        if now - self.last >= self.interval:
            share = f" ({100 * self.n / self.total:.0f} %)" if self.total > 0 else ""
            self._say(f"{self._count()}{share}, {now - self.start:.0f} s")
            self.last = now

    def close(self) -> None:
        """Print the final count and time (once)."""
        if self.closed:
            return
        self.closed = True
        seconds = self.clock() - self.start
        if self.lines or seconds >= self.interval:
            self._say(f"{self._count()} in {seconds:.0f} s")

    def _count(self) -> str:
        plural = "" if self.total == 1 else "s"
        return f"{self.n}/{self.total} {self.unit}{plural}"

    def _say(self, text: str) -> None:
        print(f"{self.desc}: {text}", file=self.stream, flush=True)
        self.lines += 1


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or replaced by an object without isatty
        return False
