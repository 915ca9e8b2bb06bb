"""MP4 export speed (issue 5): a 10 s run at 30 frames/s, 640 x 480, default profile.

Prints, measured in this process: the whole export's wall time against the clip's duration
(need <= 0.35), encoding's share over rendering the same frames alone (need <= 25 %), and
the default profile's frames/s against MuJoCo's default scene settings for the same model
and size (need >= 8x); medians of 5 alternating trials.
Run: python benchmarks/render.py (--quick: one trial of a 1 s clip, 5 frames of MuJoCo's defaults)
"""

import math
import statistics
import tempfile
import time
from pathlib import Path

from _timing import arguments

from invpend_mj.app import scenario
from invpend_mj.io import video
from invpend_mj.io.frames import FrameRenderer
from invpend_mj.sim.record import qpos_columns
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.simulate import RunConfig

CASES = [("vectored_nozzle_aircraft", "pd-aircraft", dict(reference=Reference(50932.0))),
         ("cartpole_katupitiya", "pole-placement", dict(initial={"theta": math.radians(2)}))]


def render_only(plant, columns, quality: str, frames: int | None = None) -> tuple[float, int]:
    """Draw the export's frames (same setup, qpos replay, overlay and pixel copy) without encoding.

    Return (s, frames)."""
    t = time.perf_counter()
    track, reference = video.track_of(columns)
    times = video.frame_times(float(track["t_s"][-1]), fps=30.0, speed=1.0)[:frames]
    s = video.sample_track(track, times)
    qpos = [[s[c][i] for c in qpos_columns(plant.model)] for i in range(len(times))]
    with FrameRenderer(plant, width=640, height=480, quality=quality) as r:
        for i in range(len(times)):
            r.set_qpos(qpos[i])
            r.render(overlay=video.overlay_text(plant, s, i, None)).tobytes()
        return time.perf_counter() - t, len(times)


def parser():
    return arguments(__doc__)


def main(duration: float, trials: int, high_frames: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for model, controller, kwargs in CASES:
            config = RunConfig(duration=duration, **kwargs)
            out = scenario.execute(scenario.Scenario(model, controller, config=config), with_twin=False)
            columns = {c: out.result[c] for c in out.result.columns}
            render_only(out.plant, columns, "fast", 10)  # warm-up
            exports, alones = [], []
            for _ in range(trials):  # alternating trials; medians
                t = time.perf_counter()
                video.write_mp4(out.plant, columns, Path(tmp) / f"{model}.mp4")
                exports.append(time.perf_counter() - t)
                alone, n = render_only(out.plant, columns, "fast")
                alones.append(alone)
            # last: the high profile's 4096^2 shadow map stays out of the rest
            high, m = render_only(out.plant, columns, "high", high_frames)
            export, alone = statistics.median(exports), statistics.median(alones)
            print(f"{model}: export {export:.2f} s for a {duration:g} s clip, ratio {export / duration:.3f} "
                  f"(need <= 0.35); rendering alone {alone:.2f} s, encoding adds {100 * (export / alone - 1):.1f} % "
                  f"(need <= 25 %); fast {n / alone:.0f} frames/s vs MuJoCo defaults {m / high:.1f} frames/s, "
                  f"ratio {(n / alone) / (m / high):.1f} (need >= 8)")


if __name__ == "__main__":
    quick = parser().parse_args().quick
    main(1.0 if quick else 10.0, 1 if quick else 5, 5 if quick else 45)
