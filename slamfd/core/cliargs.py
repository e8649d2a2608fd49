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
#: An integer >= 0 (a seed).
non_negative_int = int_at_least(0)
