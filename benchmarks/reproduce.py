"""`invpend reproduce` against issue 13's bounds, and what converging its searches costs, in the same run:

* `invpend reproduce --no-video` (issue 13: under 60 s) and with its videos (under 3 minutes), wall time of the
  command, into a new temporary folder;
* the searches converged in the step (doc 000's regions of attraction at 4, 2 and 1 ms, doc 001's largest pushes
  at 0.5, 0.25 and 0.125 ms: roa.converged_largest) against the same searches at the finest of their steps alone
  (one step: what a search without an error estimate costs), each timed in this process.

Run: python benchmarks/reproduce.py
"""

import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from invpend_mj import roa
from invpend_mj.documents.doc000 import MODEL as AIRCRAFT
from invpend_mj.documents.doc000.claims import ROA_RESOLUTION
from invpend_mj.documents.doc001 import sentences
from invpend_mj.scenario import design_law


def wall(*args: str) -> float:
    """Return the wall time of an `invpend` command, s."""
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "invpend_mj", *args], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def timed(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


with tempfile.TemporaryDirectory() as tmp:
    quick = wall("reproduce", "--no-video", "--quiet", "--out", str(Path(tmp) / "a"))
    full = wall("reproduce", "--quiet", "--out", str(Path(tmp) / "b"))
print(f"reproduce --no-video {quick:.1f} s (need < 60 s: {quick / 60:.2f} of it); "
      f"with videos {full:.1f} s (need < 180 s: {full / 180:.2f} of it)")

law = design_law(AIRCRAFT, "pd-aircraft", {})
cases = roa.sweep_plants(AIRCRAFT)
certificates = roa.certify_cases(cases, law)
h = cases[roa.PAPER_CASE].model.opt.timestep
converged = timed(lambda: roa.converged_largest(
    lambda step: roa.sweep_plants(AIRCRAFT, timestep=step), law, roa.along_theta,
    roa.theta_brackets(cases, certificates), (4 * h, 2 * h, h), resolution=ROA_RESOLUTION))
alone = timed(lambda: roa.roa_along_theta(cases, law, resolution=ROA_RESOLUTION, certificates=certificates))
print(f"regions of attraction to {math.degrees(ROA_RESOLUTION):g} deg: converged (4, 2, 1 ms) {converged:.2f} s, "
      f"at 1 ms alone {alone:.2f} s: {converged / alone:.2f}x")

cart_law = design_law(sentences.MODEL, "three-state", {})
converged = timed(lambda: sentences.largest_pushes(cart_law))
fine = min(sentences.PUSH_STEPS) * h
plants = sentences.push_plants(fine)
alone = timed(lambda: roa.largest_brought_back(
    plants, cart_law, sentences.impulses(plants, cart_law), sentences.push_brackets(plants, cart_law),
    resolution=sentences.PUSH_RESOLUTION, certificates=roa.certify_cases(plants, cart_law)))
print(f"largest pushes to {sentences.PUSH_RESOLUTION:g} N s: converged "
      f"({', '.join(f'{f * h * 1e3:g}' for f in sentences.PUSH_STEPS)} ms) {converged:.2f} s, at {fine * 1e3:g} ms "
      f"alone {alone:.2f} s: {converged / alone:.2f}x")
