"""MP4 videos of recorded runs: frames drawn from the record (invpend_mj.io.frames), H.264 by imageio-ffmpeg.

Frames are drawn from recorded states (a run's record or its MCAP log), never during the
simulation: each frame sets the recorded qpos of every joint at its simulation time (linear
interpolation between the 1 ms samples; flags from the sample in force), so a video neither
slows nor changes a run, and a log and the run it came from give the same pixels. On the
frame: time, theta (every link's, for a chain), the cart's x, the force (or nozzle angle) and the reference, and
for PUSH_SHOWN_S after a push what it was (invpend_mj.io.frames draws the text, the set point's post and the push's
arrow). A run to a cart set point is filmed by a fixed wide camera that frames the whole travel, unless a
camera is named.
"""

from __future__ import annotations

import math
import os
import re
import signal
import struct
from collections.abc import Callable
from pathlib import Path
from typing import IO, cast

import numpy as np

from invpend_mj.errors import InputError
from invpend_mj.io.files import write_atomic
from invpend_mj.io.frames import FrameRenderer, Marks, check_camera, probe
from invpend_mj.model.plant import Plant
from invpend_mj.sim import record

TRACK_COLUMNS = (
    "t_s",
    "x_m",
    "theta_rad",
    "u_applied_N",
    "saturated",
    "rate_limited",
    "nozzle_angle_rad",
    "nozzle_setpoint_rad",
    "disturbance_cart_N",
    "disturbance_pendulum_N",
    "meas_theta_rad",
    "est_theta_rad",
)
"""Record columns a video reads besides qpos and a chain's link angles (the nozzle ones only for the aircraft,
the pushes only for a run with one, the measured and estimated theta only for a run with an estimator)."""
PUSH_SHOWN_S = 0.6
"""How long a push stays on the frame after it starts, s (a 10 ms push would fall between frames)."""
ANGLE = re.compile(r"theta([0-9]+)?_rad")
"""The record's angle columns: theta_rad, or a chain's theta<k>_rad (every one is in the overlay)."""


def angle_columns(track: dict[str, np.ndarray]) -> list[str]:
    """Return the angle columns of a track, in the record's order."""
    return [c for c in track if ANGLE.fullmatch(c)]


def even_size(width: int, height: int) -> tuple[int, int]:
    """Return (width, height) for H.264 with yuv420p: each rounded up to an even number of pixels.

    Raises InputError for sizes below 16 or above 8192.
    """
    for name, v in (("--width", width), ("--height", height)):
        if not 16 <= v <= 8192:
            raise InputError(f"{name} {v}: expected 16 to 8192 pixels")
    return width + width % 2, height + height % 2


MIN_FPS, MAX_FPS = 1.0, 240.0
"""Frame rates a video may have, frames/s (players handle these; 30 is the default)."""


def check_rate(fps: float, speed: float) -> None:
    """Raise InputError unless ``fps`` (frames/s) is within MIN_FPS..MAX_FPS and ``speed`` (simulated s
    per video s) is positive and finite."""
    for name, v in (("--fps", fps), ("--speed", speed)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{name} {v}: expected a positive finite number")
    if not MIN_FPS <= fps <= MAX_FPS:
        raise InputError(f"--fps {fps:g}: expected {MIN_FPS:g} to {MAX_FPS:g} frames/s")


def frame_times(duration: float, *, fps: float, speed: float) -> np.ndarray:
    """Return the simulation time of each frame, s: frame i shows t = i speed / fps, for t in [0, duration).

    A 10 s run at 30 frames/s and speed 1 is 300 frames, a video of exactly 10 s.
    """
    check_rate(fps, speed)
    n = max(1, int(math.ceil(duration * fps / speed - 1e-9)))
    return np.arange(n) * (speed / fps)


def sample_track(track: dict[str, np.ndarray], times: np.ndarray) -> dict[str, np.ndarray]:
    """Return the track at ``times``: positions interpolated linearly, flags and forces from the sample in force."""
    t = track["t_s"]
    held = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 1)
    out = {"t_s": np.asarray(times, dtype=float)}
    for name, values in track.items():
        if name in ("x_m", "nozzle_angle_rad") or name.startswith("qpos_") or ANGLE.fullmatch(name):
            out[name] = np.interp(times, t, values)
        elif name != "t_s":
            out[name] = values[held]
    return out


def overlay_text(
    plant: Plant, s: dict[str, np.ndarray], i: int, reference: tuple[str, np.ndarray] | None, push: str = ""
) -> tuple[str, str]:
    """Return the (labels, values) overlay of frame ``i``; ``push`` says the push on the frame, if any."""
    angles = angle_columns(s)
    labels = ["time", *(c.removesuffix("_rad").replace("theta", "θ") for c in angles), "cart x"]
    values = [f"{s['t_s'][i]:6.2f} s", *(f"{math.degrees(s[c][i]):+7.2f}°" for c in angles), f"{s['x_m'][i]:+7.3f} m"]
    for column, label in (("meas_theta_rad", "θ measured"), ("est_theta_rad", "θ estimated")):
        if column in s:  # a run with an estimator: what the law was told, beside the truth
            labels.append(label)
            values.append(f"{math.degrees(s[column][i]):+7.2f}°")
    if plant.drive == "nozzle":
        labels += ["nozzle φ", "lateral force"]
        values += [
            f"{math.degrees(s['nozzle_angle_rad'][i]):+6.1f}° (limit ±{math.degrees(plant.nozzle_limit):.0f}°)",
            f"{s['u_applied_N'][i]:+9.0f} N",
        ]
    else:
        labels.append("force")
        values.append(f"{s['u_applied_N'][i]:+8.2f} N (limit ±{plant.force_limit:g} N)")
    if reference is not None:
        unit = reference[0].replace("per_", "1/").replace("s2", "s²")
        labels.append("set point" if unit == "m" else "reference")
        values.append(f"{reference[1][i]:+.4g} {unit}")
    state = "SATURATED" if s["saturated"][i] else ("RATE-LIMITED" if s["rate_limited"][i] else "")
    if state:
        labels.append("limit")
        values.append(state)
    if push:
        labels.append("push")
        values.append(push)
    return "\n".join(labels), "\n".join(values)


def pushes(track: dict[str, np.ndarray]) -> list[tuple[float, str, float]]:
    """Return the pushes of a track: (start time s, target, impulse N s) of each run of non-zero force."""
    t = track["t_s"]
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    out = []
    for target in ("cart", "pendulum"):
        force = track.get(f"disturbance_{target}_N")
        if force is None:
            continue
        on = np.flatnonzero(force)
        for run in np.split(on, np.flatnonzero(np.diff(on) > 1) + 1) if len(on) else []:
            out.append((float(t[run[0]]), target, float(force[run].sum()) * dt))
    return sorted(out)


def track_of(columns: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], tuple[str, np.ndarray] | None]:
    """Return the video's track (TRACK_COLUMNS present) and the reference column (unit, values) of a record."""
    track = {
        c: np.asarray(columns[c]) for c in columns if c in TRACK_COLUMNS or c.startswith("qpos_") or ANGLE.fullmatch(c)
    }
    ref = next(((c[2:], np.asarray(columns[c])) for c in columns if c.startswith("r_")), None)
    return track, ref


def write_mp4(
    plant: Plant,
    columns: dict[str, np.ndarray],
    path: str | Path,
    *,
    width: int = 640,
    height: int = 480,
    fps: float = 30.0,
    speed: float = 1.0,
    camera: str = "follow",
    quality: str = "fast",
    progress: Callable[[float], None] | None = None,
) -> Path:
    """Render a recorded run (named columns, see TRACK_COLUMNS) to an H.264 MP4 at ``path``, atomically.

    yuv420p, ``+faststart`` (moov before mdat), ``fps`` frames per second of video, frame i
    at simulation time i speed / fps; encoded by imageio-ffmpeg's bundled ffmpeg while
    frames are drawn.
    """
    width, height = even_size(width, height)
    track, reference = track_of(columns)
    times = frame_times(float(track["t_s"][-1]), fps=fps, speed=speed)
    if reference is not None:
        reference = (reference[0], sample_track({"t_s": track["t_s"], "r": reference[1]}, times)["r"])
    s = sample_track(track, times)

    names = record.qpos_columns(plant.model)
    missing = [n for n in names if n not in s]
    if missing:
        raise InputError(f"record: no {missing[0]} column; a video replays the recorded qpos of every joint")
    qpos = np.column_stack([s[n] for n in names])

    # a cart set point other than 0
    set_point = reference[1] if reference is not None and reference[0] == "m" and reference[1].any() else None
    span = None
    if set_point is not None:  # a move to a set point: a fixed camera that frames start, travel and goal
        span = (
            min(float(track["x_m"].min()), float(set_point.min())),
            max(float(track["x_m"].max()), float(set_point.max())),
        )
    bodies = {"cart": plant.cart_body, "pendulum": plant.pendulum_body}
    shown = pushes(track)

    def encode(tmp: Path) -> None:
        with (
            FrameRenderer(plant, width=width, height=height, camera=camera, quality=quality, span=span) as r,
            _Encoder(tmp, width=width, height=height, fps=fps) as encoder,
        ):
            for i in range(len(times)):
                r.set_qpos(qpos[i])
                limit = "saturated" if s["saturated"][i] else ("rate_limited" if s["rate_limited"][i] else None)
                now = [p for p in shown if p[0] <= times[i] < p[0] + PUSH_SHOWN_S]
                push = now[-1] if now else None
                marks = Marks(
                    set_point_m=None if set_point is None else float(set_point[i]),
                    push_body=None if push is None else bodies[push[1]],
                    push_sign=1.0 if push is None or push[2] >= 0 else -1.0,
                )
                text = "" if push is None else f"{push[2]:+.3g} N s on the {'bob' if push[1] == 'pendulum' else 'cart'}"
                frame = r.render(overlay=overlay_text(plant, s, i, reference, text), limit=limit, marks=marks)
                encoder.put(frame.tobytes())
                if progress is not None:
                    progress((i + 1) / len(times))

    return write_atomic(path, encode)


class _Encoder:
    """imageio-ffmpeg's bundled ffmpeg encoding raw RGB frames to H.264/yuv420p MP4 with +faststart.

    Frames reach ffmpeg's stdin from a thread (the GIL is released while it writes), so
    the next frame is drawn meanwhile; ffmpeg runs one x264 thread at a lower priority
    (nice 10), so on a CPU-only machine it takes the cycles software GL leaves idle
    rather than stalling it. Up to ``depth`` frames wait in the queue.
    """

    def __init__(self, path: Path, *, width: int, height: int, fps: float, depth: int = 16):
        import queue
        import subprocess
        import threading

        import imageio_ffmpeg

        cmd = [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-y",
            "-loglevel",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{width}x{height}",
            "-r",
            repr(float(fps)),
            "-i",
            "-",
            "-c:v",
            "libx264",
            "-preset",
            "ultrafast",
            "-crf",
            "20",
            "-threads",
            "1",
            "-pix_fmt",
            "yuv420p",
            "-movflags",
            "+faststart",
            "-f",
            "mp4",
            str(path),
        ]
        nice = (lambda: os.nice(10)) if hasattr(os, "nice") else None
        self.path = path
        # its own session: a Ctrl-C at the terminal reaches this process, which ends ffmpeg by closing its input
        self._proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=nice, start_new_session=True
        )
        self._stdin = cast(IO[bytes], self._proc.stdin)  # both pipes exist: PIPE was asked for
        self._stderr_pipe = cast(IO[bytes], self._proc.stderr)
        self._queue: queue.Queue[bytes | None] = queue.Queue(maxsize=depth)
        self._error: OSError | None = None
        self._thread = threading.Thread(target=self._feed, daemon=True)
        self._thread.start()

    def _feed(self) -> None:
        try:
            while (frame := self._queue.get()) is not None:
                self._stdin.write(frame)
        except OSError as exc:  # ffmpeg stopped reading; its stderr says why
            self._error = exc
            while self._queue.get() is not None:
                pass

    def put(self, frame: bytes) -> None:
        """Queue one (height x width x 3) RGB frame's bytes."""
        if self._error is not None:
            raise self._failure(self._proc.wait())
        self._queue.put(frame)

    def _failure(self, code: int) -> OSError:
        """Return ffmpeg's failure as an OSError naming the file (a full disk, a size limit, a signal)."""
        if code < 0:
            how = (
                f"killed by {signal.Signals(-code).name}"
                if -code in signal.valid_signals()
                else f"killed by signal {-code}"
            )
        else:
            how = f"exited with status {code}"
        return OSError(None, f"ffmpeg {how}: {self._stderr() or 'no message'}", str(self.path))

    def _stderr(self) -> str:
        self._proc.wait()
        return " ".join(self._stderr_pipe.read().decode(errors="replace").split())

    def __enter__(self) -> _Encoder:
        return self

    def __exit__(self, kind, *exc) -> None:
        try:
            if kind is not None:  # an error or a signal: the video is not wanted, so ffmpeg ends now
                self._proc.kill()
            self._queue.put(None)
            self._thread.join()
            try:
                self._stdin.close()
            except OSError:
                pass
            code = self._proc.wait()
        except BaseException:  # a signal while ffmpeg finishes the file: end it before the file is removed, or
            self._proc.kill()  # its +faststart pass would write the file again after it was removed
            self._proc.wait()
            self._stderr_pipe.close()
            raise
        try:
            if kind is None and (code != 0 or self._error is not None):
                raise self._failure(code)
        finally:
            self._stderr_pipe.close()


def poster_png(path: str | Path, t: float) -> bytes:
    """Return the frame of the MP4 at ``path`` shown at ``t`` s, as PNG bytes (decoded by imageio-ffmpeg's ffmpeg)."""
    import subprocess

    import imageio_ffmpeg

    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-ss", f"{t:.3f}", "-i", str(path)]
    cmd += ["-frames:v", "1", "-c:v", "png", "-f", "image2pipe", "-"]
    done = subprocess.run(cmd, capture_output=True, check=False)
    if done.returncode != 0 or not done.stdout:
        why = done.stderr.decode(errors="replace").strip() or "no frame"
        raise OSError(None, f"ffmpeg could not decode a frame at {t:g} s: {why}", str(path))
    return done.stdout


def mp4_duration_s(path: str | Path) -> float:
    """Return an MP4's duration, s, from its movie header (moov/mvhd: duration over timescale)."""
    data = Path(path).read_bytes()

    def boxes(lo: int, hi: int):
        while lo + 8 <= hi:
            size, kind = struct.unpack(">I4s", data[lo : lo + 8])
            head = 8
            if size == 1:
                size, head = struct.unpack(">Q", data[lo + 8 : lo + 16])[0], 16
            yield kind, lo + head, lo + (size or hi - lo)
            lo += size or hi - lo

    moov = next((b, e) for k, b, e in boxes(0, len(data)) if k == b"moov")
    start = next(b for k, b, _ in boxes(*moov) if k == b"mvhd")
    if data[start] == 1:  # version 1: 64-bit times
        scale, length = struct.unpack(">IQ", data[start + 20 : start + 32])
    else:
        scale, length = struct.unpack(">II", data[start + 12 : start + 20])
    return length / scale


def check_options(plant: Plant, *, fps: float, speed: float, width: int, height: int, camera: str) -> None:
    """Raise InputError (or RenderError) now, before a run, if a video of it could not be made with these options."""
    check_rate(fps, speed)
    even_size(width, height)
    check_camera(plant.model, camera)
    probe()
