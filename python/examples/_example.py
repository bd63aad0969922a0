"""Shared by the examples: the output directory argument, --small (or
GRAINWAVE_EXAMPLE_SMALL=1), and a case text at either size."""

import argparse
import os


def arguments(description):
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("output", help="directory for the figures (created)")
    parser.add_argument("--small", action="store_true",
                        help="small sizes (seconds; what the test suite runs); also GRAINWAVE_EXAMPLE_SMALL=1")
    args = parser.parse_args()
    args.small = args.small or os.environ.get("GRAINWAVE_EXAMPLE_SMALL", "") == "1"
    os.makedirs(args.output, exist_ok=True)
    return args


def case_text(small, extra=""):
    """The paper's Da = 2 delta_bar packing: 4 x 4 x 200 (or x 20 when small)."""
    nz = 20 if small else 200
    return ("[case]\nname = \"example\"\n[packing]\nnz = %d\nradius_spread_overlaps = 2.0\nseed = 1\n" % nz) + extra


def saved(fig, path):
    fig.savefig(path, dpi=110)
    print("figure: " + path)
