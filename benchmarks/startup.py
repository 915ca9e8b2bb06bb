"""The command line's start-up (issue 31): ``invpend --help`` and ``invpend models`` against
``python -c "import mujoco, numpy"`` (what any command needs before it can start), in the same run.

Each is a fresh process of this Python's ``invpend`` script (the one ``pip install`` puts beside it), timed from
start to exit; trials alternate between the three, medians of 5. Prints each median and its excess over the
baseline (issue 31 asks within 0.25 s for ``--help``, 0.35 s for ``models``).
Run: python benchmarks/startup.py (--quick: medians of 2)
"""

import statistics
import subprocess
import sys
import time
from pathlib import Path

from _timing import arguments

INVPEND = Path(sys.executable).parent / "invpend"


def parser():
    return arguments(__doc__)


def seconds(command: list[str]) -> float:
    """Return the wall time of ``command``, s (its output discarded; exit non-zero if it fails)."""
    t = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(trials: int) -> None:
    if not INVPEND.is_file():
        sys.exit(f"no invpend script beside {sys.executable}: install the package (pip install .)")
    commands = {
        'python -c "import mujoco, numpy"': [sys.executable, "-c", "import mujoco, numpy"],
        "invpend --help": [str(INVPEND), "--help"],
        "invpend models": [str(INVPEND), "models"],
    }
    for command in commands.values():  # warm-up: the files in the page cache, the bytecode written
        seconds(command)
    times: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(trials):
        for name, command in commands.items():
            times[name].append(seconds(command))
    base, *rest = (statistics.median(v) for v in times.values())
    print(f'python -c "import mujoco, numpy": {base:.3f} s (median of {trials})')
    for (name, bound), median in zip((("invpend --help", 0.25), ("invpend models", 0.35)), rest):
        print(f"{name}: {median:.3f} s, {median - base:+.3f} s over the baseline (need <= {bound:g} s)")


if __name__ == "__main__":
    main(2 if parser().parse_args().quick else 5)
