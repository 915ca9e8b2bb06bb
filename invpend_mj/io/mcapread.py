"""Reading a run's MCAP log (docs/records.md) into arrays (a finished file, an interrupted run's too, through its
summary; the ``.part`` a killed run left by streaming its records up to the last whole one), and the plant it was
recorded on (its attached MJCF and ``run`` metadata)."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from glob import escape as glob_escape
from pathlib import Path

import mujoco
import numpy as np

from invpend_mj.errors import InputError
from invpend_mj.io.mcaplog import MAGIC
from invpend_mj.model import mjcf_policy
from invpend_mj.model.plant import Plant


@dataclass
class Log:
    """What a log holds: per-topic arrays, the metadata, the attachments, and whether it was complete.

    ``topics[topic][field]`` is the (messages,) float64 array of a field, in log-time order;
    ``log_time_ns[topic]`` the messages' log times.
    """

    topics: dict[str, dict[str, np.ndarray]]
    log_time_ns: dict[str, np.ndarray]
    metadata: dict[str, dict[str, str]]
    attachments: dict[str, bytes]
    complete: bool


def read_log(path: str | Path) -> Log:
    """Read an invpend MCAP log (or the ``.part`` of a killed run) into arrays.

    A complete file is read through its summary by the ``mcap`` package's reader; a file
    without one (truncated) is streamed record by record up to its last whole record.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        raise InputError(
            f"{path}: not a log file (it is not a regular file); expected an MCAP log that invpend run wrote"
        )
    if not path.is_file():
        parts = sorted(path.parent.glob(f"{glob_escape(path.name)}.*.part"), key=lambda p: p.stat().st_mtime)
        raise InputError(
            f"{path}: no such log file"
            + (f"; {parts[-1]} is what a killed run left (its flushed seconds): give it instead" if parts else "")
        )
    try:
        return _read(path)
    except OSError as exc:
        raise InputError(f"{path}: cannot read it as an MCAP log: {exc.strerror or exc}") from None


def _read(path: Path) -> Log:
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap.records import Attachment, Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: dict[int, list[tuple[int, bytes]]] = {}
    metadata: dict[str, dict[str, str]] = {}
    attachments: dict[str, bytes] = {}
    complete = True
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise InputError(f"{path}: not an MCAP file (no MCAP magic at its start)")
        f.seek(0)
        try:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                raise McapError("no summary")
            schemas, channels = dict(summary.schemas), dict(summary.channels)
            for _, channel, message in reader.iter_messages(log_time_order=True):
                messages.setdefault(channel.id, []).append((message.log_time, message.data))
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            attachments = {a.name: a.data for a in reader.iter_attachments()}
        except (McapError, struct.error, EOFError, ValueError):
            complete = False
            schemas, channels, messages, metadata, attachments = {}, {}, {}, {}, {}
            f.seek(0)
            try:
                for record in StreamReader(f, skip_magic=False, emit_chunks=False).records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                    elif isinstance(record, Message):
                        messages.setdefault(record.channel_id, []).append((record.log_time, record.data))
                    elif isinstance(record, Metadata):
                        metadata[record.name] = dict(record.metadata)
                    elif isinstance(record, Attachment):
                        attachments[record.name] = record.data
            except (McapError, struct.error, EOFError, ValueError):
                pass  # the truncated tail: keep every whole record before it
    topics, times = {}, {}
    for cid, channel in channels.items():
        fields = _fields(path, channel, schemas.get(channel.schema_id))
        rows = sorted(messages.get(cid, []), key=lambda m: m[0])
        payload = b"".join(d for _, d in rows)
        if len(payload) != 8 * len(fields) * len(rows):
            raise InputError(
                f"{path}: topic {channel.topic}: messages of {len(payload)} bytes in all do not hold "
                f"{len(fields)} float64 fields each; not an invpend log"
            )
        values = np.frombuffer(payload, dtype="<f8").reshape(len(rows), len(fields))
        topics[channel.topic] = {name: values[:, i].copy() for i, name in enumerate(fields)}
        times[channel.topic] = np.array([t for t, _ in rows], dtype=np.uint64)
    return Log(topics, times, metadata, attachments, complete)


def _fields(path: Path, channel, schema) -> list[str]:
    """Return the float64 field names of a channel's ros1msg schema, or raise InputError naming the file."""
    lines = [] if schema is None else schema.data.decode(errors="replace").splitlines()
    fields = [line.split() for line in lines if line.strip()]
    if (
        channel.message_encoding != "ros1"
        or schema is None
        or schema.encoding != "ros1msg"
        or not all(len(f) == 2 and f[0] == "float64" for f in fields)
    ):
        encoding = f"{channel.message_encoding} messages" + (f" ({schema.encoding} schema)" if schema else "")
        raise InputError(
            f"{path}: topic {channel.topic} has {encoding}, not an invpend log's ros1 float64 "
            f"fields; render reads logs of invpend run --mcap"
        )
    return [f[1] for f in fields]


def plant_of_log(log: Log, source: str | Path = "log") -> Plant:
    """Return the plant a log (read from ``source``, named in messages) was recorded on, from its
    attached MJCF and its ``run`` metadata (the joints its run picked: ``slider``, ``hinge``)."""
    from invpend_mj.model.plant import plant_from_model

    run = log.metadata.get("run")
    xml = next((data for name, data in log.attachments.items() if name.endswith(".xml")), None)
    if run is None or "model" not in run or xml is None:
        raise InputError(f"{source}: no 'run' metadata or no attached MJCF; is it a log of invpend run --mcap?")
    try:
        model = mujoco.MjModel.from_xml_string(xml.decode(errors="replace"))
    except Exception as exc:
        raise InputError(f"{source}: the attached MJCF does not compile: {' '.join(str(exc).split())}") from None
    mjcf_policy.check_model(model, f"{source}: its attached MJCF")  # a log by hand or by an earlier build
    return plant_from_model(model, run["model"], xml.decode(), slider=run.get("slider"), hinge=run.get("hinge"))


def recorded(path: str | Path) -> tuple[Plant, dict[str, np.ndarray]]:
    """Return the plant a log at ``path`` was recorded on and its record's columns (what ``invpend render`` draws)."""
    from invpend_mj.sim.record import from_log

    log = read_log(path)
    if not log.topics.get("/state", {}).get("t_s", np.empty(0)).size:
        raise InputError(f"{path}: no /state messages to render")
    return plant_of_log(log, path), from_log(log)
