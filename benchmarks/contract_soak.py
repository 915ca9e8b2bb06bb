"""The CLI contract's property-based test (tests/test_contract.py) at 20 times its examples, freshly drawn.

Not a speed figure: a longer search for inputs that break the contract (a traceback, an exit
status other than 0, 1 or 2, a partial or stray file, an accepted model whose analytic linear
model disagrees with MuJoCo's). Prints Hypothesis's statistics (exit statuses per command) and
the wall time against the suite's own run of the same test (the baseline, scale 1).
Run: python benchmarks/contract_soak.py [SCALE]
"""

import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(scale: int) -> float:
    env = dict(os.environ, INVPEND_CONTRACT_SCALE=str(scale))
    start = time.perf_counter()
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--hypothesis-show-statistics",
               str(ROOT / "tests" / "test_contract.py")]
    proc = subprocess.run(command, cwd=ROOT / "tests", env=env)
    if proc.returncode != 0:
        sys.exit(f"contract broken at scale {scale}: see above")
    return time.perf_counter() - start


if __name__ == "__main__":
    scale = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    base = run(1)
    soak = run(scale)
    print(f"contract at scale 1: {base:.1f} s; at scale {scale}: {soak:.1f} s ({soak / base:.1f}x)")
