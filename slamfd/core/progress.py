"""The one progress display of slamfd's long commands (``generate``, ``describe``, ``quickstart``, ...).

Every bar is drawn the same way: a tqdm bar on stderr when stderr is a terminal, and nothing when it is
a pipe or a log file (where a bar's carriage returns would fill the file with partial lines). A command's
``--quiet`` / ``--no-progress`` switches it off on a terminal too.
"""

from __future__ import annotations

import sys


def progress_bar(
    total: int, desc: str, enabled: bool = True, *, initial: int = 0, leave: bool = True, unit: str = "frame"
):
    """A tqdm bar of ``total`` units on stderr, or None when ``enabled`` is false or stderr is not a terminal.

    Parameters
    ----------
    total : the number of units (frames) to do.
    desc : the label before the bar.
    enabled : False: no bar (the command's quiet switch).
    initial : units already done (a resumed generation).
    leave : keep the finished bar on the screen.
    unit : the unit's name.

    Returns
    -------
    tqdm.tqdm or None
        Call ``update(n)`` and ``close()`` on it when it is not None.
    """
    stream = sys.stderr
    if not enabled or not _is_terminal(stream):
        return None
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        unit=unit,
        unit_scale=True,
        dynamic_ncols=True,
        desc=desc,
        leave=leave,
        file=stream,
    )


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or replaced by an object without isatty
        return False
