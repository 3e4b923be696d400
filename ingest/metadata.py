"""What a run was: measurement point, forward speed, field, condition, notes (``RunMetadata``), and the
per-channel labels (name, unit, axis, sensitivity) -- validated here, stored by ``ingest.store``.

The point is written ``BODY:LONGITUDINAL_M:LATERAL_M`` as ``harvib compare --point`` takes it; only the
syntax is checked here (ingest cannot know the model), the body name is checked against the model by
``toolkit.model.parse_point`` users when they compare.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, fields, replace
from dataclasses import field as _field

from harvib.base.errors import HarvibError

KNOWN_KEYS = ("point", "speed_m_s", "field", "condition", "notes")
CHANNEL_KEYS = ("name", "unit", "axis", "sensitivity")
AXES = ("X", "Y", "Z", "")
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
# bounds at write time (docs/store.md): a campaign.toml or --set cannot make the index, and every reader of it, huge
MAX_VALUE_CHARS = 16384  # one metadata value (notes are a paragraph, not a file)
MAX_LABEL_CHARS = 256  # a channel's name or unit, a point
MAX_KEY_CHARS = 64
MAX_EXTRA_KEYS = 64  # keys besides point, speed_m_s, field, condition, notes
QUALITY_KEY = "quality"  # the data-quality screen's report (JSON, toolkit.quality), written by harvib itself
MAX_QUALITY_CHARS = 1 << 20  # a report of a 32-channel record with every kind of fault stays far below
CHANNEL_POINT_PREFIX = "point."  # point.<CHANNEL>=BODY[:LONG_M:LAT_M]: that channel's point (issue 23)


@dataclass(frozen=True, kw_only=True)
class RunMetadata:
    """A recording's run metadata; ``None``/'' means not set. ``extra`` holds any other ``KEY=VALUE``."""

    point: str | None = None
    speed_m_s: float | None = None
    field: str = ""
    condition: str = ""
    notes: str = ""
    extra: dict[str, str] = _field(default_factory=dict)

    def to_json(self) -> dict:
        return {
            "point": self.point,
            "speed_m_s": self.speed_m_s,
            "field": self.field,
            "condition": self.condition,
            "notes": self.notes,
            "extra": dict(self.extra),
        }

    def value(self, key: str) -> str:
        """The value of ``key`` as text ('' when unset), as the history records it."""
        if key in ("point", "speed_m_s", "field", "condition", "notes"):
            v = getattr(self, key)
            return "" if v is None else (format_speed(v) if key == "speed_m_s" else str(v))
        return self.extra.get(key, "")

    def with_changes(self, changes: dict[str, str | float | None]) -> RunMetadata:
        """A copy with ``changes`` applied (each validated by ``check_value``; '' or None unsets)."""
        known = {f.name for f in fields(self)} - {"extra"}
        extra = dict(self.extra)
        direct = {}
        for key, value in changes.items():
            value = check_value(key, value)
            if key in known:
                direct[key] = value if key in ("point", "speed_m_s") else (value or "")
            elif value in (None, ""):
                extra.pop(key, None)
            else:
                extra[key] = value
        grows = len(extra) > len(self.extra)  # a store written before the bound may still shrink
        if len(extra) > MAX_EXTRA_KEYS and grows:
            raise HarvibError(
                f"{len(extra)} metadata keys besides {', '.join(KNOWN_KEYS)}: more than the "
                f"{MAX_EXTRA_KEYS} a recording may have"
            )
        return replace(self, extra=extra, **direct)


def format_speed(value: float) -> str:
    return repr(float(value))


def check_point(text: str, key: str = "point") -> str:
    """``BODY:LONG:LAT`` with a non-empty body and two finite numbers (the rule of toolkit.model.parse_point)."""
    parts = str(text).strip().split(":")
    try:
        if len(parts) != 3 or not parts[0].strip():
            raise ValueError
        long_m, lat_m = float(parts[1]), float(parts[2])
        if not (math.isfinite(long_m) and math.isfinite(lat_m)):
            raise ValueError
    except ValueError:
        raise HarvibError(
            f"{key} {text!r}: expected BODY:LONGITUDINAL_M:LATERAL_M, e.g. frame:3.5:0"
        ) from None
    return f"{parts[0].strip()}:{parts[1].strip()}:{parts[2].strip()}"


def check_channel_point(text: str, key: str) -> str:
    """A channel's point ``BODY[:LONG_M:LAT_M]`` (a bare body is its reference point, BODY:0:0)."""
    text = str(text).strip()
    return check_point(text if ":" in text else f"{text}:0:0", key)


def channel_points(metadata: RunMetadata) -> dict[str, str]:
    """``{channel: point}`` of the ``point.<channel>`` keys of a recording's metadata."""
    return {
        k[len(CHANNEL_POINT_PREFIX) :]: v
        for k, v in metadata.extra.items()
        if k.startswith(CHANNEL_POINT_PREFIX) and v
    }


def check_channel_point_keys(run: dict, channels: list[tuple[str, str]], where: str) -> None:
    """Each ``point.<CHANNEL>`` set in ``run`` (unsetting is always allowed) must name one of ``channels``
    ((name, axis) pairs) by name or, when unique, by axis -- a typo would be a point nobody reads."""
    for key, value in run.items():
        if not key.startswith(CHANNEL_POINT_PREFIX) or value is None or str(value).strip() == "":
            continue
        channel = key[len(CHANNEL_POINT_PREFIX) :]
        by_axis = [n for n, axis in channels if axis and axis == channel.upper()]
        if not any(n == channel for n, _ in channels) and len(by_axis) != 1:
            raise HarvibError(
                f"{where}: metadata {key!r}: the recording has no channel {channel!r}; its channels are "
                f"{', '.join(n for n, _ in channels)} (point.<CHANNEL> takes a name or a unique axis)"
            )


def check_key(key: str) -> str:
    if (
        isinstance(key, str)
        and key.startswith(CHANNEL_POINT_PREFIX)
        and len(key) > len(CHANNEL_POINT_PREFIX)
        and len(key) <= MAX_KEY_CHARS
        and not set(key) & set("/=\n\0")
    ):
        return key
    if not isinstance(key, str) or not _KEY.match(key) or len(key) > MAX_KEY_CHARS:
        shown = key if not isinstance(key, str) or len(key) <= MAX_KEY_CHARS else f"{key[:MAX_KEY_CHARS]}…"
        raise HarvibError(
            f"metadata key {shown!r}: expected a name of at most {MAX_KEY_CHARS} letters, digits, '_' "
            "or '-' (e.g. speed_m_s)"
        )
    return key


def check_text(key: str, value, limit: int = MAX_VALUE_CHARS) -> str:
    """``value`` as text, refused when it holds a NUL (HDF5 text cannot) or is longer than ``limit`` characters."""
    text = str(value)
    if "\0" in text:
        raise HarvibError(f"{key} {text[:40]!r}: holds a NUL character, which a store cannot hold")
    if len(text) > limit:
        raise HarvibError(
            f"{key}: {len(text)} characters, more than the {limit} a value may have (starts {text[:40]!r})"
        )
    return text


def check_value(key: str, value) -> str | float | None:
    """The validated value of one metadata ``key``: point syntax, speed a finite number >= 0 (m/s)."""
    check_key(key)
    if value is None or (isinstance(value, str) and value.strip() == ""):
        return None if key in ("point", "speed_m_s") else ""
    if key == "point":
        return check_point(check_text(key, value, MAX_LABEL_CHARS), key)
    if key.startswith(CHANNEL_POINT_PREFIX):
        return check_channel_point(check_text(key, value, MAX_LABEL_CHARS), key)
    if key == "speed_m_s":
        try:
            speed = float(value)
        except (TypeError, ValueError):
            raise HarvibError(f"speed_m_s {value!r}: expected a forward speed in m/s, e.g. 1.2") from None
        if not math.isfinite(speed) or speed < 0:
            raise HarvibError(f"speed_m_s {value!r}: expected a finite speed >= 0 m/s")
        return speed
    if not isinstance(value, (str, int, float)):
        raise HarvibError(f"{key} {value!r}: expected text")
    return check_text(key, value, MAX_QUALITY_CHARS if key == QUALITY_KEY else MAX_VALUE_CHARS)


def check_channel_value(key: str, value, channel: str = ""):
    """A channel label: ``name`` non-empty, ``axis`` X/Y/Z/'', ``unit`` text, ``sensitivity`` a finite number or unset."""
    where = f"channel {channel!r} " if channel else ""
    if key == "name":
        value = check_text(f"{where}name", value, MAX_LABEL_CHARS).strip()
        if not value or "/" in value:
            raise HarvibError(f"{where}name {value!r}: expected a non-empty name without '/'")
        return value
    if key == "axis":
        value = str(value or "").strip().upper()
        if value not in AXES:
            raise HarvibError(f"{where}axis {value!r}: expected X, Y, Z or '' (none)")
        return value
    if key == "unit":
        return check_text(f"{where}unit", value or "", MAX_LABEL_CHARS).strip()
    if key == "sensitivity":
        if value is None or (isinstance(value, str) and not value.strip()):
            return None
        try:
            s = float(value)
        except (TypeError, ValueError):
            raise HarvibError(
                f"{where}sensitivity {value!r}: expected a number (e.g. 10.2, mV per unit)"
            ) from None
        if not math.isfinite(s) or s == 0:
            raise HarvibError(f"{where}sensitivity {value!r}: expected a finite non-zero number")
        return s
    raise HarvibError(f"channel key {key!r}: expected one of {', '.join(CHANNEL_KEYS)}")


def check_changes(changes: dict[str, str]) -> None:
    """Check every ``KEY=VALUE`` change (run metadata and ``unit.Z``-style channel labels) without applying it."""
    run, channels = split_changes(changes)
    for key, value in run.items():
        check_value(key, value)
    for channel, labels in channels.items():
        for label, value in labels.items():
            check_channel_value(label, value, channel)


def parse_assignments(items: list[str] | None, what: str = "--meta") -> dict[str, str]:
    """``KEY=VALUE`` strings -> {key: value} (the last one wins); ``KEY.CHANNEL=VALUE`` keeps its dot."""
    out: dict[str, str] = {}
    for item in items or []:
        key, sep, value = str(item).partition("=")
        key = key.strip()
        if not sep or not key:
            raise HarvibError(f"{what} {item!r}: expected KEY=VALUE, e.g. point=frame:3.5:0 or speed_m_s=1.2")
        out[key] = value.strip()
    return out


def split_changes(changes: dict[str, str]) -> tuple[dict[str, str], dict[str, dict[str, str]]]:
    """Split ``KEY=VALUE`` changes into run metadata and per-channel labels (``unit.Z``, ``sensitivity.1-03``)."""
    run: dict[str, str] = {}
    channels: dict[str, dict[str, str]] = {}
    for key, value in changes.items():
        head, dot, channel = key.partition(".")
        if dot and head in CHANNEL_KEYS:
            if not channel:
                raise HarvibError(f"metadata key {key!r}: expected {head}.CHANNEL, e.g. {head}.Z")
            channels.setdefault(channel, {})[head] = value
        elif key in CHANNEL_KEYS:
            raise HarvibError(
                f"metadata key {key!r}: a channel label, expected {key}.CHANNEL (e.g. {key}.Z)"
                + ("; a recording is renamed with harvib rename" if key == "name" else "")
            )
        else:
            check_key(key)
            run[key] = value
    return run, channels


def apply_to_recording(rec, changes: dict[str, str]):
    """(``rec`` with the per-channel labels of ``changes`` applied, its ``RunMetadata``) for an ingest;
    a channel is named by its name or, when unique, its axis. NULs in its labels are replaced (``without_nul``)."""
    rec, _ = without_nul(rec)
    run, per_channel = split_changes(changes)
    metadata = RunMetadata().with_changes(run)
    channels = list(rec.channels)
    for channel, labels in per_channel.items():
        hits = [i for i, c in enumerate(channels) if c.name == channel]
        hits = hits or [i for i, c in enumerate(channels) if c.axis and c.axis == channel.upper()]
        if len(hits) != 1:
            raise HarvibError(
                f"{rec.source_path}: no channel {channel!r} for {'/'.join(labels)}.{channel} "
                f"(channels: {', '.join(c.name for c in channels)})"
            )
        i = hits[0]
        channels[i] = replace(
            channels[i], **{k: check_channel_value(k, v, channel) for k, v in labels.items()}
        )
    names = [c.name for c in channels]
    if len(set(names)) != len(names):
        raise HarvibError(f"{rec.source_path}: channel names would repeat: {', '.join(names)}")
    check_channel_point_keys(run, [(c.name, c.axis) for c in channels], rec.source_path)
    if not per_channel:
        return rec, metadata
    warnings = list(rec.warnings)
    for label, phrase in (("name", "carries no channel names"), ("unit", "carries no units")):
        if sum(label in labels for labels in per_channel.values()) == len(
            channels
        ):  # all given: the note is moot
            warnings = [w for w in warnings if phrase not in w]
    return replace(rec, channels=tuple(channels), warnings=tuple(warnings)), metadata


NUL_SUBSTITUTE = "\ufffd"  # HDF5 text cannot hold NUL; the Unicode replacement character takes its place


def clean(text: str) -> str:
    return text.replace("\0", NUL_SUBSTITUTE)


def without_nul(rec):
    """``rec`` with NUL characters in its channel labels, header and source name replaced by U+FFFD (HDF5
    strings cannot hold NUL, a damaged export header can), and a note saying where; ``""`` when none."""
    fixed = [("channel name", c.name) for c in rec.channels if "\0" in c.name]
    fixed += [
        (f"channel {clean(c.name)!r} {label}", getattr(c, label))
        for c in rec.channels
        for label in ("unit", "description")
        if "\0" in getattr(c, label)
    ]
    if not fixed and "\0" not in rec.raw_header + rec.source_path:
        return rec, ""

    channels = tuple(
        replace(c, name=clean(c.name), unit=clean(c.unit), description=clean(c.description))
        for c in rec.channels
    )
    where = ", ".join(f"{what} {clean(text)!r}" for what, text in fixed) or "the file header"
    note = f"NUL characters (not storable in HDF5) replaced by U+FFFD in {where}"
    return replace(
        rec,
        channels=channels,
        raw_header=clean(rec.raw_header),
        source_path=clean(rec.source_path),
        warnings=(*rec.warnings, note),
    ), note
