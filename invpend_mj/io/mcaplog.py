"""MCAP logs of runs (docs/records.md): the bulk writer (the reader: invpend_mj.io.mcapread).

Encoding: each topic is a ROS 1 message definition of flat ``float64`` fields ("ros1msg"
schema, "ros1" message encoding), which Foxglove's Plot panel reads field by field. ROS 1
rather than ROS 2: ROS 2 field names must be lower case, and the field names carry their
units (``u_cmd_N``). A ROS 1 message of n float64s is exactly 8 n little-endian bytes, so a
whole block of samples is encoded at once with a numpy structured array: one message per sample
per topic, ``log_time`` = ``publish_time`` = simulation time in ns, without a Python call
per message (the ``mcap`` package's writer costs about 3.6 us per message, more than a
physics step). Records follow the MCAP specification: one chunk per block the run hands
over (a simulated second, at most ``simulate.BLOCK_ROWS`` rows) with its message indexes, the file flushed after each;
``close`` writes the summary (schemas, channels, statistics, chunk, attachment and metadata
indexes), the summary offsets and the footer.

The writer writes ``FILE.<random>.part`` (a name unique to the writer, beside the file a
symbolic link points to) and renames it to ``FILE`` when closed, so concurrent runs to one path
leave the last complete log. Interrupted by SIGINT or SIGTERM (a KeyboardInterrupt leaving its
``with`` block), it is closed all the same, with the run's last rows and a metadata record
``interrupted`` (``signal``, ``interrupted_at_s``: the last row's time), and names ``FILE`` on the
exception (``log``); one interrupted before its first row is removed. Only a run killed part-way
(SIGKILL) leaves its ``.part``, holding every chunk flushed so far, which ``mcapread.read_log``
reads without its summary. A path that is not a regular file (a FIFO, a device) is written in place.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import struct
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from invpend_mj import interrupts
from invpend_mj.io.files import check_writable, is_special, naming, real_target, temporary_beside

MAGIC = b"\x89MCAP0\r\n"
_OP = {
    "header": 0x01,
    "footer": 0x02,
    "schema": 0x03,
    "channel": 0x04,
    "message": 0x05,
    "chunk": 0x06,
    "message_index": 0x07,
    "chunk_index": 0x08,
    "attachment": 0x09,
    "attachment_index": 0x0A,
    "statistics": 0x0B,
    "metadata": 0x0C,
    "metadata_index": 0x0D,
    "summary_offset": 0x0E,
    "data_end": 0x0F,
}
_MESSAGE_FIXED = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log and publish time


def _s(text: str) -> bytes:
    b = text.encode()
    return struct.pack("<I", len(b)) + b


def _map(pairs: dict, key=_s, value=_s) -> bytes:
    body = b"".join(key(k) + value(v) for k, v in pairs.items())
    return struct.pack("<I", len(body)) + body


def _record(op: str, body: bytes) -> bytes:
    return struct.pack("<BQ", _OP[op], len(body)) + body


def message_definition(fields: tuple[str, ...]) -> str:
    """Return the ros1msg definition of a topic of float64 fields."""
    return "\n".join(f"float64 {f}" for f in fields)


class McapWriter:
    """Write record blocks of a run as MCAP messages on topics of named float64 fields.

    Parameters
    ----------
    path
        Output file; written as ``path.<random>.part`` and renamed by :meth:`close`
        (in place, without a ``.part``, if it is not a regular file).
    columns
        Names of the columns of the blocks given to :meth:`write`; must include "t_s".
    topics
        Topic -> the columns it carries (e.g. "/state" -> ("t_s", "x_m", ...)).
    metadata
        Name -> (key -> value) string maps, written as MCAP Metadata records ("run").
    attachments
        (name, media type, bytes) written as MCAP Attachments (the compiled MJCF).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        columns: tuple[str, ...],
        topics: dict[str, tuple[str, ...]],
        metadata: dict[str, dict[str, str]] | None = None,
        attachments: Sequence[tuple[str, str, bytes]] = (),
        library: str = "invpend-mj",
    ):
        missing = {c for fields in topics.values() for c in fields} - set(columns)
        if missing:
            raise ValueError(f"topic fields {sorted(missing)} are not record columns")
        self._t = columns.index("t_s")
        self._topics = [
            (i + 1, topic, [columns.index(c) for c in fields], fields)
            for i, (topic, fields) in enumerate(topics.items())
        ]
        self._pos = 0
        self._schemas: list[bytes] = []
        self._channels: list[bytes] = []
        self._chunk_index: list[bytes] = []
        self._attachment_index: list[bytes] = []
        self._metadata_index: list[bytes] = []
        self._counts = {cid: 0 for cid, *_ in self._topics}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._last_s: float | None = None
        self.path = check_writable(path)
        self.part = None if is_special(self.path) else temporary_beside(real_target(self.path), hidden=False)
        try:
            self._file = open(self.part or self.path, "wb")
        except BaseException:
            if self.part is not None:
                self.part.unlink(missing_ok=True)
            raise
        try:
            self._begin(library, metadata or {}, attachments)
        except BaseException:  # an error or a signal before the first row: no file left
            self.abort()
            raise

    def _begin(
        self, library: str, metadata: dict[str, dict[str, str]], attachments: Sequence[tuple[str, str, bytes]]
    ) -> None:
        """Write the header, schemas, channels, metadata and attachments; flush."""
        self._write(MAGIC + _record("header", _s("") + _s(library)))
        for cid, topic, _, fields in self._topics:
            schema = _record(
                "schema",
                struct.pack("<H", cid)
                + _s(f"invpend_mj/{topic.strip('/').capitalize()}")
                + _s("ros1msg")
                + _s(message_definition(fields)),
            )
            channel = _record("channel", struct.pack("<HH", cid, cid) + _s(topic) + _s("ros1") + _map({}))
            self._schemas.append(schema)
            self._channels.append(channel)
            self._write(schema + channel)
        for name, pairs in metadata.items():
            self._metadata(name, pairs)
        for name, media_type, data in attachments:
            body = struct.pack("<QQ", 0, 0) + _s(name) + _s(media_type) + struct.pack("<Q", len(data)) + data
            rec = _record("attachment", body + struct.pack("<I", zlib.crc32(body)))
            self._attachment_index.append(
                _record(
                    "attachment_index",
                    struct.pack("<QQQQQ", self._pos, len(rec), 0, 0, len(data)) + _s(name) + _s(media_type),
                )
            )
            self._write(rec)
        self._file.flush()

    def _metadata(self, name: str, pairs: dict[str, str]) -> None:
        rec = _record("metadata", _s(name) + _map(pairs))
        self._metadata_index.append(_record("metadata_index", struct.pack("<QQ", self._pos, len(rec)) + _s(name)))
        self._write(rec)

    def _write(self, b: bytes) -> None:
        self._file.write(b)
        self._pos += len(b)

    def write(self, block: np.ndarray) -> None:
        """Write a (rows x columns) block as one chunk: one message per row per topic; flush."""
        if len(block) == 0:
            return
        with interrupts.deferred():  # a signal never cuts a chunk
            self._write_chunk(block)

    def _write_chunk(self, block: np.ndarray) -> None:
        ns = np.round(block[:, self._t] * 1e9).astype("<u8")
        records, indexes = io.BytesIO(), []
        offset = 0
        for cid, _, cols, fields in self._topics:
            n, size = len(block), 8 * len(fields)
            msg = np.empty(
                n,
                dtype=np.dtype(
                    [
                        ("op", "u1"),
                        ("len", "<u8"),
                        ("ch", "<u2"),
                        ("seq", "<u4"),
                        ("log", "<u8"),
                        ("pub", "<u8"),
                        ("f", "<f8", (len(fields),)),
                    ]
                ),
            )
            msg["op"], msg["len"], msg["ch"] = _OP["message"], _MESSAGE_FIXED - 9 + size, cid
            msg["seq"] = (np.arange(n) + self._counts[cid]) & 0xFFFFFFFF
            msg["log"] = msg["pub"] = ns
            msg["f"] = block[:, cols]
            entries = np.empty(n, dtype=np.dtype([("t", "<u8"), ("o", "<u8")]))
            entries["t"], entries["o"] = ns, offset + np.arange(n, dtype="<u8") * (_MESSAGE_FIXED + size)
            records.write(msg.tobytes())
            offset += n * (_MESSAGE_FIXED + size)
            indexes.append((cid, entries.tobytes()))
            self._counts[cid] += n
        data = records.getvalue()
        t0, t1 = int(ns[0]), int(ns[-1])
        self._start_ns = t0 if self._start_ns is None else self._start_ns
        self._end_ns, self._last_s = t1, float(block[-1, self._t])
        chunk = _record(
            "chunk",
            struct.pack("<QQQI", t0, t1, len(data), zlib.crc32(data)) + _s("") + struct.pack("<Q", len(data)) + data,
        )
        chunk_start = self._pos
        self._write(chunk)
        index_start, index_offsets = self._pos, {}
        for cid, index in indexes:
            index_offsets[cid] = self._pos
            self._write(_record("message_index", struct.pack("<H", cid) + struct.pack("<I", len(index)) + index))
        self._chunk_index.append(
            _record(
                "chunk_index",
                struct.pack("<QQQQ", t0, t1, chunk_start, len(chunk))
                + _map(index_offsets, key=lambda k: struct.pack("<H", k), value=lambda v: struct.pack("<Q", v))
                + struct.pack("<Q", self._pos - index_start)
                + _s("")
                + struct.pack("<QQ", len(data), len(data)),
            )
        )
        self._file.flush()

    def close(self, *, stopped: str | None = None) -> Path:
        """Write the summary and footer, close, and rename the ``.part`` to ``FILE``.

        ``stopped``: the name of the signal that ended the run ("SIGINT"); a metadata record ``interrupted``
        then says so, with ``interrupted_at_s``, the time of the last row written, s.
        """
        with interrupts.deferred():
            return self._close(stopped)

    def _close(self, stopped: str | None) -> Path:
        if stopped is not None:
            self._metadata("interrupted", string_map(signal=stopped, interrupted_at_s=self._last_s))
        self._write(_record("data_end", struct.pack("<I", 0)))
        summary_start = self._pos
        groups = []
        stats = _record(
            "statistics",
            struct.pack(
                "<QHIIII",
                sum(self._counts.values()),
                len(self._schemas),
                len(self._channels),
                len(self._attachment_index),
                len(self._metadata_index),
                len(self._chunk_index),
            )
            + struct.pack("<QQ", self._start_ns or 0, self._end_ns)
            + _map(self._counts, key=lambda k: struct.pack("<H", k), value=lambda v: struct.pack("<Q", v)),
        )
        summary = io.BytesIO()
        for op, recs in (
            ("schema", self._schemas),
            ("channel", self._channels),
            ("statistics", [stats]),
            ("chunk_index", self._chunk_index),
            ("attachment_index", self._attachment_index),
            ("metadata_index", self._metadata_index),
        ):
            if recs:
                groups.append((op, summary_start + summary.tell(), sum(map(len, recs))))
                summary.write(b"".join(recs))
        offsets_start = summary_start + summary.tell()
        for op, start, length in groups:
            summary.write(_record("summary_offset", struct.pack("<BQQ", _OP[op], start, length)))
        footer_head = struct.pack("<BQ", _OP["footer"], 8 + 8 + 4) + struct.pack("<QQ", summary_start, offsets_start)
        body = summary.getvalue() + footer_head
        self._write(body + struct.pack("<I", zlib.crc32(body)) + MAGIC)
        self._file.close()
        if self.part is not None:
            os.replace(self.part, real_target(self.path))
        return self.path

    def abort(self) -> None:
        """Close and delete the partial file (a run that failed with an error)."""
        try:
            self._file.close()
        except OSError:  # its last buffered bytes cannot be written either; the file goes anyway
            pass
        if self.part is not None:
            self.part.unlink(missing_ok=True)

    def _finish_interrupted(self, exc: KeyboardInterrupt) -> None:
        """Close the log of an interrupted run as a finished file, or remove it if it holds no row yet."""
        if self._last_s is None:
            self.abort()
            return
        try:
            while not self._file.closed:  # a second signal is held until the log is whole, or comes before it
                with contextlib.suppress(interrupts.Interrupted):
                    self.close(stopped=interrupts.signal_of(exc).name)
        except OSError as err:
            self.abort()
            raise naming(err, self.path) from None
        if isinstance(exc, interrupts.Interrupted):
            exc.log = self.path

    def __enter__(self) -> McapWriter:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if isinstance(value, KeyboardInterrupt):  # SIGINT / SIGTERM: a finished log of the rows so far
            self._finish_interrupted(value)
            return
        if kind is None:
            try:
                self.close()
            except OSError as exc:
                self.abort()
                raise naming(exc, self.path) from None
        else:
            self.abort()
            if isinstance(value, OSError) and value.filename is None:
                raise naming(value, self.path) from None


def string_map(**fields) -> dict[str, str]:
    """Return a metadata map with each value as JSON text (numbers, lists, dicts keep their structure)."""
    from invpend_mj.io.files import to_jsonable

    return {k: v if isinstance(v, str) else json.dumps(to_jsonable(v)) for k, v in fields.items()}
