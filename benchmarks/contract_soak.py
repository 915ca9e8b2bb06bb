"""The CLI contract's property-based test (tests/test_contract.py) at 20 times its examples, freshly drawn.

Not a speed figure: a longer search for inputs that break the contract (a traceback, an exit
status other than 0, 1 or 2, a partial or stray file, an accepted model whose analytic linear
model disagrees with MuJoCo's). Prints Hypothesis's statistics (exit statuses per command) and
the wall time against the suite's own run of the same test (the baseline, scale 1); exits 1 if the
contract breaks. Run: python benchmarks/contract_soak.py [SCALE]
(--quick: the baseline at scale 0.05 and the soak at 0.1, a few examples of each test)
"""

import os
import subprocess
import sys
import time
from pathlib import Path

from _timing import arguments

ROOT = Path(__file__).resolve().parents[1]


def parser():
    p = arguments(__doc__)
    p.add_argument("scale", nargs="?", type=float, default=20.0, help="the soak's examples x SCALE (default 20)")
    return p


def run(scale: float) -> float:
    """Return the wall time of tests/test_contract.py at ``scale`` times its examples, s; exit 1 if it fails."""
    env = dict(os.environ, INVPEND_CONTRACT_SCALE=repr(scale))
    start = time.perf_counter()
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--hypothesis-show-statistics",
               str(ROOT / "tests" / "test_contract.py")]
    proc = subprocess.run(command, cwd=ROOT / "tests", env=env)
    if proc.returncode != 0:
        sys.exit(f"contract broken at scale {scale:g}: see above")
    return time.perf_counter() - start


if __name__ == "__main__":
    args = parser().parse_args()
    if not args.scale > 0:
        parser().error(f"SCALE {args.scale:g}: expected a number > 0")
    one, scale = (0.05, 0.1) if args.quick else (1.0, args.scale)
    base = run(one)
    soak = run(scale)
    print(f"contract at scale {one:g}: {base:.1f} s; at scale {scale:g}: {soak:.1f} s ({soak / base:.1f}x)")
