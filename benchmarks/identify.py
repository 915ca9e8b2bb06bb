"""What identification costs (issue 32 asks 8 s of a 1 kHz record, four parameters, in at most 30 s on 2 cores):
``identify.identify`` of doc 001's rig fitted to a closed-loop record of the rig with its masses, length and
friction changed by 20-30 % (pole placement to a 1 m set point from 15 deg, x and theta measured with 0.1 mm and
0.2 mrad noise), against one forward simulation of the same record (``mujoco.rollout`` of its steps with the
recorded force, from its first state). The record is made first and not timed; the fit's wall time includes
reading it. Run: python benchmarks/identify.py (--quick: a 2 s record). With --seeds N it also fits N records of
other noise seeds and prints how often the true values fall within 1 and 3 reported std (the coverage).
"""

import contextlib
import io
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from _timing import arguments
from mujoco import rollout

from invpend_mj.analysis import identify, identify_data
from invpend_mj.app.cli import main as invpend
from invpend_mj.model import extract, variants
from invpend_mj.model.plant import load_plant

START = "cartpole_hamidi1973"
CHANGE = {"M_kg": 0.8, "m_kg": 1.3, "l_m": 1.2, "b_Nspm": 1.3}


def parser():
    p = arguments(__doc__)
    p.add_argument("--seeds", type=int, default=0, help="also fit this many seeds and print the coverage")
    return p


def record(folder: Path, duration: float, seed: int = 3) -> Path:
    """Write the changed rig and its closed-loop MCAP record into ``folder``; return the log."""
    plant = load_plant(START)
    start = extract.find_cartpole(plant.model, plant.source).params.as_dict()
    xml = folder / "true.xml"
    truth = {n: start[n] * k for n, k in CHANGE.items()}
    xml.write_text(variants.variant(START, plant, truth, nozzle="servo", limits="position_rate").xml)
    log = folder / f"run{seed}.mcap"
    with contextlib.redirect_stdout(io.StringIO()):  # the run's summary: not this benchmark's
        code = invpend(["run", str(xml), "--controller", "pole-placement", "--setpoint-m", "1.0", "--theta0-deg", "15",
                        "--duration-s", str(duration), "--measure", "x,theta", "--noise",
                        "x=0.0001,theta=0.0002", "--seed", str(seed), "--mcap", str(log), "--quiet"])
    assert code == 0
    return log


def forward(plant, rec) -> float:
    """Return the wall time of one rollout of the whole record on ``plant`` with its force, s."""
    data = mujoco.MjData(plant.model)
    plant.reset(data)
    state = np.empty(mujoco.mj_stateSize(plant.model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(plant.model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    ctrl = np.tile(data.ctrl, (1, len(rec.force), 1))
    ctrl[0, :, plant.actuator] = plant.ctrl(rec.force)
    t = time.perf_counter()
    rollout.rollout(plant.model, data, state[None], ctrl)
    return time.perf_counter() - t


def main(duration: float) -> None:
    with tempfile.TemporaryDirectory() as folder:
        log = record(Path(folder), duration)
        plant = load_plant(START)
        t = time.perf_counter()
        rec = identify_data.read(log)
        result = identify.identify(rec, START, plant)
        fit = time.perf_counter() - t
        base = forward(plant, rec)
    print(f"{duration:g} s record at 1 kHz ({len(rec.t)} rows), {len(result.names)} parameters "
          f"({', '.join(result.names)}):")
    print(f"  one forward simulation of the record: {base * 1e3:.0f} ms")
    print(f"  identify (reading the log included): {fit:.1f} s, {fit / base:.0f} x the forward simulation "
          f"(issue 32 asks <= 30 s for 8 s)")


def coverage(duration: float, seeds: int) -> None:
    """Fit ``seeds`` records (seeds 100, 101, ...) and print the fraction of true values within 1 and 3 std."""
    plant = load_plant(START)
    start = extract.find_cartpole(plant.model, plant.source).params.as_dict()
    within = {1: 0, 3: 0}
    with tempfile.TemporaryDirectory() as folder:
        for seed in range(100, 100 + seeds):
            result = identify.identify(identify_data.read(record(Path(folder), duration, seed)), START, plant)
            for name, value, std in zip(result.names, result.value, result.std):
                err = abs(value - start[name] * CHANGE[name]) / std
                within[1] += err < 1
                within[3] += err < 3
    n = seeds * len(CHANGE)
    print(f"coverage over {seeds} seeds x {len(CHANGE)} parameters: within 1 std {within[1] / n:.0%} (Gaussian 68 %), "
          f"within 3 std {within[3] / n:.1%} (Gaussian 99.7 %; issue 32 asks >= 95 %)")


if __name__ == "__main__":
    args = parser().parse_args()
    main(2.0 if args.quick else 8.0)
    if args.seeds:
        coverage(2.0 if args.quick else 8.0, args.seeds)
