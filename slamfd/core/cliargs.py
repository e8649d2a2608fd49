"""Argument types of the ``slamfd`` subcommands shared by the packages' ``commands`` modules: a bad value is
one argparse error line that says what was expected."""

from __future__ import annotations

import argparse


def int_at_least(minimum: int):
    """An argparse ``type``: an integer ``>= minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, but was {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, but was {value}")
        return value

    parse.__name__ = f"int>={minimum}"
    return parse


#: An integer >= 1 (a count, a batch size, a worker count).
positive_int = int_at_least(1)
#: An integer >= 0.
non_negative_int = int_at_least(0)

#: Seeds are integers in ``[0, SEED_LIMIT)``: what an HDF5 int64 attribute and numpy's ``SeedSequence`` hold
#: alike, in every command and spec file.
SEED_LIMIT = 2**63


def seed_problem(value: object) -> str | None:
    """Why ``value`` is not a seed (an integer in ``[0, 2**63)``), or None when it is one.

    Examples
    --------
    >>> seed_problem(2**63)
    'must be an integer from 0 to 2**63 - 1'
    >>> seed_problem(7) is None
    True
    """
    import numbers

    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 0 <= value < SEED_LIMIT:
        return "must be an integer from 0 to 2**63 - 1"
    return None


def seed(text: str) -> int:
    """An argparse ``type``: a seed, an integer in ``[0, 2**63)`` (see :data:`SEED_LIMIT`)."""
    try:
        value = int(text)
    except ValueError:
        value = text
    problem = seed_problem(value)
    if problem:
        raise argparse.ArgumentTypeError(f"{problem}, but was {text}")
    return value


seed.__name__ = "seed"
