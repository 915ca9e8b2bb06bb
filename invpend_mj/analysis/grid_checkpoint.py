"""A ``sweep grid``'s checkpoint folder beside its table: the shards done so far, what ``--resume`` reads back and
refuses when the sweep it would continue differs, and the rule that it never overwrites a file it did not make.
"""

from __future__ import annotations

import json
from pathlib import Path

from invpend_mj import interrupts
from invpend_mj.errors import InputError
from invpend_mj.io import files


class Checkpoint:
    """The finished shards of a sweep, kept beside its output (``OUT.checkpoint``): the definition and one JSON
    file per shard (floats exactly, nan as NaN), each written whole (files.write_atomic)."""

    def __init__(self, out: Path, definition: dict, *, resume: bool, points: int):
        self.folder = checkpoint_folder(out)
        self.definition = definition
        self.rows: dict[int, dict] = {}
        self.created = False
        exists = self.folder.exists() or self.folder.is_symlink()
        if exists and (self.folder.is_symlink() or not self.folder.is_dir()):
            raise InputError(f"--out {out}: {self.folder}, where its checkpoint goes, is not one; move it away")
        if exists and not resume:
            raise InputError(f"{self.folder}: an interrupted sweep's checkpoint; --resume finishes it (or remove it)")
        if resume and not exists:
            raise InputError(f"--resume: no checkpoint {self.folder} to resume")
        if resume:
            kept = _read_json(self.folder / "definition.json", self.folder)
            if kept != definition:
                raise InputError(f"--resume: {self.folder} holds another sweep ({_difference(kept, definition)})")
            stranger = next((p for p in sorted(self.folder.iterdir()) if not _ours(p)), None)
            if stranger is not None:
                raise InputError(f"--resume: {stranger} is not the sweep's; move it out of {self.folder}")
            for path in sorted(self.folder.glob("shard-*.json")):
                shard = _read_json(path, self.folder)
                ids, rows = shard.get("points"), shard.get("rows")
                if not (
                    isinstance(ids, list)
                    and isinstance(rows, list)
                    and len(ids) == len(rows)
                    and all(isinstance(i, int) and 0 <= i < points for i in ids)
                    and all(isinstance(r, dict) for r in rows)
                ):
                    raise InputError(f"--resume: {path} is not a shard of this sweep's {points} points; {_DAMAGED}")
                self.rows.update(zip(ids, rows))
        else:
            self.folder.mkdir()
            self.created = True
            files.write_json(self.folder / "definition.json", definition)

    def keep(self, points: list[int], rows: list[dict]) -> None:
        with interrupts.deferred():
            text = json.dumps({"points": points, "rows": rows})  # NaN kept as NaN: the rows read back are the same
            files.write_atomic(self.folder / f"shard-{points[0]:09d}.json", lambda tmp: _write_text(tmp, text))
            self.rows.update(zip(points, rows))

    def remove(self) -> None:
        """Remove the checkpoint's files (this sweep's own) and its folder."""
        for path in self.folder.glob("shard-*.json"):
            path.unlink()
        (self.folder / "definition.json").unlink()
        self.folder.rmdir()


def checkpoint_folder(out: Path) -> Path:
    """Return where the checkpoint of a sweep writing ``out`` goes (``OUT.checkpoint``)."""
    return out.with_name(out.name + ".checkpoint")


def check_clear(out: Path, outputs: dict[str, str | None]) -> None:
    """Refuse an output (flag -> path) at or inside the checkpoint of ``out``, links followed."""
    folder = files.real_target(checkpoint_folder(out))
    for flag, path in outputs.items():
        if path and folder in (real := files.real_target(path), *real.parents):
            raise InputError(f"{flag} {path}: is where --out {out} keeps its checkpoint; give another file")


def _ours(path: Path) -> bool:
    """Whether a checkpoint's entry is one it writes: its definition or a shard, a regular file."""
    name = path.name
    shard = name.startswith("shard-") and name.endswith(".json") and name[6:-5].isdigit()
    return (name == "definition.json" or shard) and path.is_file() and not path.is_symlink()


_DAMAGED = "remove the checkpoint folder to run the sweep again from the start (without --resume)"


def _read_json(path: Path, folder: Path) -> dict:
    """Return a checkpoint file's JSON object, or refuse a file that is missing, truncated or not an object."""
    try:
        value = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"--resume: {path} cannot be read ({' '.join(str(exc).split())}); {_DAMAGED}") from None
    if not isinstance(value, dict):
        raise InputError(f"--resume: {path} is not a JSON object; {_DAMAGED}")
    return value


def _write_text(path: Path, text: str) -> None:
    path.write_text(text)


def _difference(kept: dict, now: dict) -> str:
    """Name the first entry where two definitions differ (inside ``vary``: the varied name)."""
    key = next(k for k in sorted(set(kept) | set(now)) if kept.get(k) != now.get(k))
    there, here = kept.get(key), now.get(key)
    if isinstance(there, dict) and isinstance(here, dict):
        return f"{key} {_difference(there, here)}"
    return f"{key}: {short(there)} there, {short(here)} now"


def short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:57]}..."
