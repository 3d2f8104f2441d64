"""Network kernel time per step for 1500 robots against the simulator step, and the kernel's share.

    .venv/bin/python benchmarks/network_kernel.py [--robots 1500] [--ticks 100] [--repeats 5]

The same measurement as `neatnav bench network` (neatnav.bench.network): medians, with the engine step
measured in the same run as the baseline.
"""

from __future__ import annotations

import argparse
import sys

from neatgru_controller import bench


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    bench.add_arguments(parser)
    return bench.run(parser.parse_args())


if __name__ == "__main__":
    sys.exit(main())
