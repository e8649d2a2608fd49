"""``slamfd fit-noise``: a thin handler over :mod:`realdata.noisefit`."""

from __future__ import annotations

import argparse
import math


def _mm(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{1000 * x:.1f} mm"


def _fit(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .noisefit import fit_log, fit_logs_table, write_profile, write_table

    if len(args.log) == 1:
        fit = fit_log(args.log[0])
        out = write_profile(fit, args.out, source=Path(args.log[0]).name)
        print(
            f"{out}: range noise {_mm(fit.range_noise)} (quantization {_mm(fit.quantization)}), dropout "
            f"{fit.dropout:.4f}, mixed pixels at {fit.mixed_pixel_rate:.1%} of {fit.edges} depth edges; "
            f"from {fit.samples} returns on surfaces in {fit.scans} scans"
        )
        return 0
    table = fit_logs_table(args.log)
    out = write_table(table, args.out)
    lo, hi = table["ranges"]["range_noise"]
    dlo, dhi = table["ranges"]["dropout"]
    print(
        f"{out}: {len(table['logs'])} logs, range noise {_mm(lo)} to {_mm(hi)}, "
        f"dropout {dlo:.4f} to {dhi:.4f}"
    )
    return 0


def register(subparsers) -> None:
    """Add ``fit-noise`` to the ``slamfd`` subcommands."""
    p = subparsers.add_parser(
        "fit-noise",
        help="fit a scanner's range noise, dropouts and mixed pixels to real CARMEN logs",
        description="Fit a scanner's range noise (residuals against line fits on surfaces), its dropout rate "
        "(beams without a return amid a surface) and its mixed pixels (at depth edges) to the scans of a "
        "CARMEN log, by range and incidence. One log: write a sensor profile (a scene's sensor: block and "
        "the statistics). Several logs: write the table of their fits and the ranges they span (the form of "
        "scenes/data/fitted_noise.yaml, which the random indoor world draws from). See docs/real-logs.md.",
    )
    p.add_argument("log", nargs="+", metavar="LOG", help="CARMEN log(s) (plain, .gz or a one-file .zip)")
    p.add_argument("--out", required=True, metavar="OUT.yaml", help="the YAML file to write")
    p.set_defaults(func=_fit)
