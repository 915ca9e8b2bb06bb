"""`invpend reproduce` against issue 13's bounds, and what converging its searches costs, in the same run:

* `invpend reproduce --no-video` (issue 13: under 60 s) and with its videos (under 3 minutes), wall time of the
  command, into a new temporary folder;
* the searches converged in the step (doc 000's regions of attraction at 4, 2 and 1 ms, doc 001's largest pushes
  at 0.5, 0.25 and 0.125 ms: roa.converged_largest) against the same searches at the finest of their steps alone
  (one step: what a search without an error estimate costs), each timed in this process.

Run: python benchmarks/reproduce.py
(--quick: `invpend reproduce --only 002`, the cheapest document, with and without videos; the searches to 5 deg
and 1 N s)
"""

import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _timing import arguments

from invpend_mj.analysis import roa, roa_sweep
from invpend_mj.app.reproduce.doc000.regions import ROA_RESOLUTION
from invpend_mj.app.reproduce.doc001 import sentences
from invpend_mj.design.laws import design_law
from invpend_mj.documents.doc000 import MODEL as AIRCRAFT
from invpend_mj.model.plant import load_plant


def parser():
    return arguments(__doc__)


def wall(*args: str) -> float:
    """Return the wall time of an `invpend` command, s."""
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "invpend_mj", *args], check=True, stdout=subprocess.DEVNULL,
                   cwd=tempfile.gettempdir())  # the installed package, not the source tree in the current folder
    return time.perf_counter() - t


def timed(f) -> float:
    """Return the wall time of ``f()``, s."""
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main(only: tuple[str, ...], roa_resolution: float, push_resolution: float) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        no_video = wall("reproduce", *only, "--no-video", "--quiet", "--out", str(Path(tmp) / "a"))
        full = wall("reproduce", *only, "--quiet", "--out", str(Path(tmp) / "b"))
    print(f"reproduce {' '.join(only)} --no-video {no_video:.1f} s (need < 60 s: {no_video / 60:.2f} of it); "
          f"with videos {full:.1f} s (need < 180 s: {full / 180:.2f} of it)")

    law = design_law(AIRCRAFT, "pd-aircraft", {})
    cases = roa_sweep.sweep_plants(AIRCRAFT)
    certificates = roa.certify_cases(cases, law)
    h = cases[roa.PAPER_CASE].model.opt.timestep
    converged = timed(lambda: roa.converged_largest(
        lambda step: roa_sweep.sweep_plants(AIRCRAFT, timestep=step), law, roa.along_theta,
        roa.theta_brackets(cases, certificates), (4 * h, 2 * h, h), resolution=roa_resolution))
    alone = timed(lambda: roa.roa_along_theta(cases, law, resolution=roa_resolution, certificates=certificates))
    print(f"regions of attraction to {math.degrees(roa_resolution):g} deg: converged (4, 2, 1 ms) {converged:.2f} s, "
          f"at 1 ms alone {alone:.2f} s: {converged / alone:.2f}x")

    cart_law = design_law(sentences.MODEL, "three-state", {})
    h = load_plant(sentences.MODEL).model.opt.timestep
    steps = tuple(f * h for f in sentences.PUSH_STEPS)  # as sentences.largest_pushes, to the given resolution
    converged = timed(lambda: roa.converged_largest(
        sentences.push_plants, cart_law, lambda plants: sentences.impulses(plants, cart_law),
        sentences.push_brackets(sentences.push_plants(h), cart_law), steps, resolution=push_resolution))
    plants = sentences.push_plants(min(steps))
    alone = timed(lambda: roa.largest_brought_back(
        plants, cart_law, sentences.impulses(plants, cart_law), sentences.push_brackets(plants, cart_law),
        resolution=push_resolution, certificates=roa.certify_cases(plants, cart_law)))
    print(f"largest pushes to {push_resolution:g} N s: converged ({', '.join(f'{s * 1e3:g}' for s in steps)} ms) "
          f"{converged:.2f} s, at {min(steps) * 1e3:g} ms alone {alone:.2f} s: {converged / alone:.2f}x")


if __name__ == "__main__":
    if parser().parse_args().quick:
        main(("--only", "002"), math.radians(5.0), 1.0)
    else:
        main((), ROA_RESOLUTION, sentences.PUSH_RESOLUTION)
