"""Detection and false-positive rates of the analysis on hidden-effect records of any length: prints the rates table.

Runs the hidden-effect tests' scoring (tests/test_analysis_hidden.py) on the open-loop generators of
tests/synthetic.py with record lengths drawn per seed from --length (default 5-15 s, shorter than the
suite's records), and prints the table per generator, length band and effect (tests/rates.py).
``--quick``: two seeds with effects and one clean seed per generator (run by the test suite).
"""

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))  # the generators and scoring live there
import numpy as np  # noqa: E402
import rates  # noqa: E402
import synthetic  # noqa: E402
import test_analysis_hidden as hidden  # noqa: E402

GENERATORS = {"generate": synthetic.generate, "generate_plant": synthetic.generate_plant,
              "generate_sensor": synthetic.generate_sensor}


def main():
    """Score the chosen generators over the seeds, print the rates table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generator", nargs="+", choices=sorted(GENERATORS), default=["generate", "generate_plant"])
    parser.add_argument("--length", nargs=2, type=float, default=(5.0, 15.0), metavar=("MIN_S", "MAX_S"))
    parser.add_argument("--seeds", type=int, default=40, help="records with hidden effects per generator")
    parser.add_argument("--clean", type=int, default=10, help="clean records per generator")
    parser.add_argument("--first-seed", type=int, default=40_000,
                        help="first seed with effects (clean seeds from first + 10000); the suite's short-record "
                             "sweep uses 20000, so the default scores records the suite never saw")
    parser.add_argument("--failures", action="store_true", help="also print each missed effect and false positive")
    parser.add_argument("--quick", action="store_true", help="two records with effects and one clean per generator")
    args = parser.parse_args()
    seeds, clean = (2, 1) if args.quick else (args.seeds, args.clean)
    for name in args.generator:
        generator = synthetic.with_length(GENERATORS[name], *args.length)
        for first, n, n_effects in ((args.first_seed, seeds, None), (args.first_seed + 10_000, clean, 0)):
            failures = hidden.score(range(first, first + n), n_effects, generator)[3]
            if args.failures:
                print("\n".join(f"{name} {line}" for line in failures))
    print("\n".join(rates.table()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
