"""A run's context -- measurement point, forward speed, road, sample rate -- from one source.

The run's own metadata (``harvib meta STORE REC --set point=... speed_m_s=... road_class=C``) comes first.
A value the user gives (a CLI flag, a field on a page) overrides it, and every override is said in
``RunContext.overrides`` so a page or report shows it. The road is an ISO 8608 class (the metadata's
``road_class``, docs/store.md) or a level G_q(n0) fitted from the run (``toolkit.roughness``); only when
neither is known does the paper's default (``toolkit.defaults``) stand in, and that is said too.
Every command (``harvib.cli.run_metadata``), report (``reports.inputs``) and page
(``dashboard.views.model``) asks this module, so they agree on what a run was.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from harvib.base.errors import HarvibError
from toolkit.defaults import ROAD_CLASS, SPEED_M_S
from toolkit.road import road_coefficient

ROAD_CLASS_KEY = (
    "road_class"  # the metadata key of a run's ISO 8608 road class (stored with the free-text keys)
)
# how to set a run's point, speed, road class: the one home of these hints (how_to_set), CLI, reports and pages
HOW_TO_SET = {
    "point": "point=frame:3.5:0",
    "speed_m_s": f"speed_m_s={SPEED_M_S:g}",
    "road_class": f"road_class={ROAD_CLASS}",
}


def how_to_set(key: str, store: str | None = None, recording: str | None = None) -> str:
    """The command that stores ``key`` in a recording's metadata."""
    return f"harvib meta {store or 'STORE'} {recording or 'REC'} --set {HOW_TO_SET[key]}"


def _meta_get(metadata, key: str):
    """``key`` of a ``RunMetadata``, its ``to_json()`` dict or a flat dict; free-text keys from ``extra``."""
    if metadata is None:
        return None
    if isinstance(metadata, dict):
        value = metadata.get(key)
        return value if value not in (None, "") else (metadata.get("extra") or {}).get(key) or None
    value = getattr(metadata, key, None)
    return value if value not in (None, "") else (getattr(metadata, "extra", None) or {}).get(key) or None


def check_road_class(value, where: str = "road_class") -> str:
    """An ISO 8608 class A..H (any case, spaces trimmed)."""
    text = str(value).strip().upper()
    try:
        road_coefficient(text)
    except HarvibError:
        raise HarvibError(f"{where} {value!r}: expected an ISO 8608 road class A..H") from None
    return text


@dataclass(frozen=True, kw_only=True)
class RunContext:
    """What a run was and where each value came from (``sources``: metadata, override, fitted, default or unset)."""

    recording: str | None = None
    fs_hz: float | None = None
    point: str | None = None
    speed_m_s: float | None = None
    road_class: str | None = None
    gq_n0_m3: float | None = None  # the road level: a fitted one, else the class's geometric mean
    sources: dict[str, str] = field(default_factory=dict)
    overrides: tuple[str, ...] = ()

    def road_label(self) -> str:
        if self.sources.get("road") == "fitted":
            return f"G_q(n0) = {self.gq_n0_m3 * 1e6:.3g}·10⁻⁶ m³ (fitted from the run)"
        return f"ISO 8608 class {self.road_class}"

    def describe(self) -> str:
        """One line: each value with where it came from, e.g. ``point frame:3.5:0 (metadata), 0.4 m/s (metadata), ...``."""

        def src(key):
            return {
                "metadata": "the run's metadata",
                "override": "given",
                "fitted": "fitted",
                "default": "default, not in the run's metadata",
                "unset": "not set",
            }[self.sources.get(key, "unset")]

        parts = [
            f"point {self.point or '-'} ({src('point')})",
            f"speed {self.speed_m_s:g} m/s ({src('speed_m_s')})"
            if self.speed_m_s is not None
            else f"speed - ({src('speed_m_s')})",
            f"road {self.road_label()} ({src('road')})"
            if self.gq_n0_m3 is not None
            else f"road - ({src('road')})",
        ]
        if self.fs_hz is not None:
            parts.append(f"{self.fs_hz:g} Hz")
        return ", ".join(parts)

    def excitation(self):
        """The road excitation of this run (``toolkit.excitation.RoadExcitation``); refused without a speed."""
        from toolkit.excitation import RoadExcitation

        if self.speed_m_s is None or not self.speed_m_s > 0:
            raise HarvibError(
                f"recording {self.recording!r} has no forward speed: give one, or set it with "
                f"{how_to_set('speed_m_s', recording=self.recording)}"
            )
        if self.sources.get("road") == "fitted":
            return RoadExcitation(speed_m_s=float(self.speed_m_s), gq_n0_m3=float(self.gq_n0_m3))
        return RoadExcitation(road_class=self.road_class or ROAD_CLASS, speed_m_s=float(self.speed_m_s))


def _pick(stored, given, same, label) -> tuple[object, str, str | None]:
    """(value, source, override note) of one item: the given value overrides the stored one, and says so."""
    if given is not None and given != "":
        if stored is not None and not same(stored, given):
            return given, "override", f"{label(given)} given (the run's metadata says {label(stored)})"
        return given, ("metadata" if stored is not None else "override"), None
    if stored is not None:
        return stored, "metadata", None
    return None, "unset", None


def run_context(
    metadata=None,
    *,
    recording: str | None = None,
    fs_hz: float | None = None,
    point: str | None = None,
    speed_m_s: float | None = None,
    road_class: str | None = None,
    fitted_gq_n0_m3: float | None = None,
    default_road: bool = True,
) -> RunContext:
    """The context of a run: its ``metadata`` (``RunMetadata`` or its JSON dict), overridden by any value given.

    The road: ``road_class`` given, else ``fitted_gq_n0_m3`` (a level fitted from the run), else the
    metadata's ``road_class``, else (``default_road``) the default class, marked ``default``."""
    sources: dict[str, str] = {}
    notes: list[str] = []
    p, sources["point"], note = _pick(_meta_get(metadata, "point"), point, lambda a, b: str(a) == str(b), str)
    notes += [note] if note else []
    stored_speed = _meta_get(metadata, "speed_m_s")
    stored_speed = float(stored_speed) if stored_speed is not None else None
    v, sources["speed_m_s"], note = _pick(
        stored_speed,
        None if speed_m_s is None else float(speed_m_s),
        lambda a, b: abs(a - b) <= 1e-9 * max(abs(a), 1.0),
        lambda x: f"{x:g} m/s",
    )
    notes += [note] if note else []
    stored_class = _meta_get(metadata, ROAD_CLASS_KEY)
    stored_class = (
        check_road_class(stored_class, f"recording {recording!r} {ROAD_CLASS_KEY}") if stored_class else None
    )
    gq = None
    if road_class:
        cls, sources["road"], note = _pick(
            stored_class, check_road_class(road_class), str.__eq__, lambda c: f"class {c}"
        )
        notes += [note] if note else []
    elif fitted_gq_n0_m3 is not None:
        cls, gq, sources["road"] = None, float(fitted_gq_n0_m3), "fitted"
        from toolkit.road import iso8608_class

        cls = iso8608_class(gq)
        if stored_class and stored_class != cls:
            notes.append(
                f"road fitted from the run (class {cls}; the run's metadata says class {stored_class})"
            )
    elif stored_class:
        cls, sources["road"] = stored_class, "metadata"
    elif default_road:
        cls, sources["road"] = ROAD_CLASS, "default"
    else:
        cls, sources["road"] = None, "unset"
    if gq is None and cls is not None:
        gq = road_coefficient(cls)
    return RunContext(
        recording=recording,
        fs_hz=None if fs_hz is None else float(fs_hz),
        point=p,
        speed_m_s=v,
        road_class=cls,
        gq_n0_m3=gq,
        sources=sources,
        overrides=tuple(notes),
    )
