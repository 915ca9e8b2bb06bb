"""Peak memory of a four-hour simulated run at 1 kHz with MCAP logging (issue 11: under 300 MiB and within
1.2x of a 10 s run: memory flat in duration; issue 4's bound for one hour was 1 GiB).

Runs ``invpend run`` (linear twin and summary included) in a child process and reads its peak
resident set size; as the baseline, the peak of a 10 s run in the same way. Prints both and their
ratio. Run: python benchmarks/memory_hour.py [HOURS]   (--quick: a 20 s run against the 10 s one)
"""

import os
import subprocess
import sys
import tempfile
import time

from _timing import arguments

CASES = [("cartpole_katupitiya", "pole-placement"), ("vectored_nozzle_aircraft", "pd-aircraft")]


def peak_rss(model: str, controller: str, duration_s: float, folder: str) -> tuple[float, float]:
    """Return (peak RSS in MiB, wall s) of a child ``invpend run`` of ``duration_s``."""
    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "invpend_mj", "run", model,
                             "--controller", controller, "--theta0-deg", "2", "--quiet",
                             "--duration-s", str(duration_s), "--mcap", os.path.join(folder, f"{duration_s:g}.mcap")],
                            cwd=folder, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    if status != 0:
        raise SystemExit(f"invpend run --duration-s {duration_s} failed with status {status}")
    return usage.ru_maxrss / 1024, time.perf_counter() - t  # ru_maxrss is in KiB on Linux


def parser():
    p = arguments(__doc__)
    p.add_argument("hours", nargs="?", type=float, default=4.0, help="the long run's simulated hours (default 4)")
    return p


def main(hours: float) -> None:
    for model, controller in CASES:
        with tempfile.TemporaryDirectory() as tmp:
            base, _ = peak_rss(model, controller, 10.0, tmp)
            long, wall = peak_rss(model, controller, hours * 3600.0, tmp)
            size = os.path.getsize(os.path.join(tmp, f"{hours * 3600.0:g}.mcap")) / 2**20
        print(f"{model}: {hours:g} h run at 1 kHz with MCAP: peak RSS {long:.0f} MiB (need < 300), 10 s run "
              f"{base:.0f} MiB, ratio {long / base:.2f} (need <= 1.2); wall {wall:.0f} s, log {size:.0f} MiB",
              flush=True)


if __name__ == "__main__":
    args = parser().parse_args()
    if not args.hours > 0:
        parser().error(f"HOURS {args.hours:g}: expected a duration > 0")
    main(20 / 3600 if args.quick else args.hours)
