"""The data-quality screen: the faults a field day really has, found before anything is concluded.

One result type, :class:`QualityFinding` (kind, channel, time span, measured value, threshold, unit,
a sentence for the test engineer), collected per recording in a :class:`QualityReport`. The
thresholds are a :class:`QualitySpec` (defaults here, a TOML ``[quality]`` table overrides them);
docs/quality.md gives the reasoning for each default and the detection / false-alarm rates measured
on the fault corpus of ``benchmarks/bench_quality.py``.

Per recording (:func:`screen_recording`):

- ``mains_hum``: 50/60 Hz lines and harmonics well above their neighbourhood (``toolkit.mains``);
- ``dc_offset`` and ``drift``: the mean, and the change of the least-squares line over the record, of
  an (AC-coupled) acceleration channel -- a true acceleration averages to Δv/T, practically zero;
- ``clipping``: samples exactly at the record's extreme value (a flat top), or beyond the channel's
  full scale when it is known;
- ``flat_line`` (a run of identical samples), ``repeated_samples`` (many samples equal to the one
  before: a stuttering recorder), ``nan_gap`` (missing samples);
- ``spike``: isolated samples many robust standard deviations from their neighbours (the second
  difference x[i] - (x[i-1] + x[i+1])/2 scaled by its MAD, the neighbours agreeing: not a step);
- ``sample_rate``: a length that is whole seconds at another standard rate (the 1280 Hz "1 kHz"
  case), and ``time_column``: the reader found the printed time column disagreeing with the rate
  (only known at ingest: the reader's warning is kept with the recording);
- ``units``: an RMS level that is plausible for the harvester only in the other unit (g vs m/s²);
- ``non_stationary``: the mean square of consecutive windows outside its chi-square band
  (Bendat & Piersol 8.5: ν = 2·B_e·T_w with the statistical bandwidth B_e of the record's PSD).

Across the recordings of one day (:func:`screen_day`): ``axes_swapped`` (the X/Y/Z levels fit the
day's much better after a permutation of the axes) and ``units`` (a level off the day's by about g).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harvib.base.errors import HarvibError
from harvib.base.units import ACCELERATION_TO_SI, STANDARD_GRAVITY
from ingest.metadata import QUALITY_KEY

METADATA_KEY = (
    QUALITY_KEY  # the reserved run-metadata key holding a recording's report as JSON (ingest.metadata)
)
KINDS = {
    "mains_hum": "mains hum",
    "dc_offset": "DC offset",
    "drift": "slow drift",
    "clipping": "clipping",
    "flat_line": "flat line",
    "repeated_samples": "repeated samples",
    "nan_gap": "missing samples",
    "spike": "spikes",
    "sample_rate": "sample rate",
    "time_column": "time column",
    "units": "implausible unit",
    "axes_swapped": "axes swapped",
    "non_stationary": "non-stationary",
}
# Findings that make a comparison with the (stationary, linear) model unsafe: the measured RMS and
# spectrum are not the vibration's.
UNSAFE_KINDS = frozenset(
    {"clipping", "flat_line", "repeated_samples", "nan_gap", "time_column", "non_stationary"}
)


class QualitySpecError(HarvibError):
    """A quality spec (file or value) is malformed; the message names the file and the key."""


@dataclass(frozen=True, kw_only=True)
class QualitySpec:
    """Thresholds of the screen (docs/quality.md: the reasoning for each, and the measured error rates)."""

    mains_resolution_hz: float = 0.1
    mains_min_prominence_db: float = 10.0
    mains_min_amplitude_m_s2: float = 0.005
    dc_offset_max_m_s2: float = 0.1
    drift_max_m_s2: float = 0.1
    clip_min_samples: int = 3
    flat_min_s: float = 0.05
    repeated_max_fraction: float = 0.01
    nan_max_samples: int = 0
    spike_z: float = 8.0
    plausible_rms_min_m_s2: float = 0.02
    plausible_rms_max_m_s2: float = 20.0
    day_units_ratio: float = 4.0
    axes_min_gain: float = 2.0
    stationarity_window_s: float = 5.0
    stationarity_false_alarm: float = 1e-3

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v < 0:
                raise QualitySpecError(f"{f.name} = {v!r}: expected a number >= 0")
        if not 0 < self.stationarity_false_alarm < 1:
            raise QualitySpecError(
                f"stationarity_false_alarm = {self.stationarity_false_alarm!r}: expected 0 < p < 1"
            )
        for name in ("day_units_ratio", "axes_min_gain"):
            if getattr(self, name) <= 1:
                raise QualitySpecError(f"{name} = {getattr(self, name)!r}: expected a ratio > 1")
        if self.stationarity_window_s <= 0:
            raise QualitySpecError("stationarity_window_s = 0: expected a window length > 0 s")

    def with_overrides(self, **values) -> QualitySpec:
        """A copy with some keys replaced (unknown keys raise QualitySpecError naming them)."""
        known = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise QualitySpecError(f"unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        return dataclasses.replace(self, **values)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def load_quality_spec(path, *, base: QualitySpec | None = None) -> QualitySpec:
    """The defaults overridden by a TOML file's ``[quality]`` table (or its top-level keys)."""
    from toolkit.spec_files import read_spec_table

    p = Path(path)
    table = read_spec_table(p, "quality", QualitySpecError, "quality spec")
    try:
        return (base or QualitySpec()).with_overrides(**table)
    except QualitySpecError as exc:
        raise QualitySpecError(f"{p}: quality: {exc}") from None


@dataclass(frozen=True, kw_only=True)
class QualityFinding:
    """One fault: what, on which channel ('' for the whole recording), when (s from the record's start),
    the measured value against its threshold (both in ``unit``), and a sentence saying what it means."""

    kind: str
    channel: str
    start_s: float
    end_s: float
    value: float
    threshold: float
    unit: str
    message: str

    @property
    def unsafe(self) -> bool:
        """True when the finding makes a comparison of this record with the model unsafe."""
        return self.kind in UNSAFE_KINDS

    def to_json(self) -> dict:
        return {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in dataclasses.asdict(self).items()
        }

    @classmethod
    def from_json(cls, d: Mapping) -> QualityFinding:
        return cls(
            kind=str(d["kind"]),
            channel=str(d.get("channel", "")),
            unit=str(d.get("unit", "")),
            message=str(d.get("message", "")),
            **{
                k: float("nan") if d.get(k) is None else float(d[k])
                for k in ("start_s", "end_s", "value", "threshold")
            },
        )


@dataclass(frozen=True, kw_only=True)
class QualityReport:
    """The findings of one recording, and the per-channel levels the day-level checks compare."""

    recording: str
    findings: tuple[QualityFinding, ...] = ()
    levels: dict[str, dict] = field(default_factory=dict)  # channel -> {"axis", "unit", "rms_m_s2"}

    @property
    def count(self) -> int:
        return len(self.findings)

    @property
    def kinds(self) -> list[str]:
        return sorted({f.kind for f in self.findings})

    @property
    def unsafe(self) -> list[QualityFinding]:
        return [f for f in self.findings if f.unsafe]

    def of_kind(self, kind: str) -> list[QualityFinding]:
        return [f for f in self.findings if f.kind == kind]

    def with_findings(self, findings: Iterable[QualityFinding]) -> QualityReport:
        return dataclasses.replace(self, findings=tuple(findings))

    def to_json(self) -> dict:
        return {
            "recording": self.recording,
            "count": self.count,
            "kinds": self.kinds,
            "findings": [f.to_json() for f in self.findings],
            "levels": self.levels,
        }

    def to_metadata(self) -> str:
        """The compact JSON stored under the run-metadata key ``quality``."""
        return json.dumps(
            {"findings": [f.to_json() for f in self.findings], "levels": self.levels},
            ensure_ascii=False,
            separators=(",", ":"),
        )

    @classmethod
    def from_metadata(cls, recording: str, text: str) -> QualityReport | None:
        """The report stored with a recording, or None when it was never screened (or the text is not ours)."""
        if not text:
            return None
        try:
            d = json.loads(text)
            return cls(
                recording=recording,
                findings=tuple(QualityFinding.from_json(f) for f in d["findings"]),
                levels=dict(d.get("levels", {})),
            )
        except (ValueError, KeyError, TypeError):
            return None


def stored_report(info) -> QualityReport | None:
    """The report stored in a ``RecordingInfo``'s metadata (None when the recording was not screened)."""
    md = getattr(info, "metadata", None)
    return QualityReport.from_metadata(info.name, (md.extra.get(METADATA_KEY, "") if md is not None else ""))


# -- one channel -----------------------------------------------------------------------------------


def _si_factor(unit: str) -> float | None:
    """m/s² per unit of an acceleration channel (a channel without a unit is taken as m/s²), else None."""
    key = unit.strip().lower().replace(" ", "")
    if not key:
        return 1.0
    return {k.lower(): v for k, v in ACCELERATION_TO_SI.items()}.get(key)


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(starts, lengths) of the runs of True in a boolean array."""
    if not mask.any():
        return np.zeros(0, int), np.zeros(0, int)
    d = np.diff(np.concatenate(([0], mask.view(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    return starts, np.flatnonzero(d == -1) - starts


def _fmt(v: float, unit: str = "") -> str:
    return f"{v:.3g} {unit}".rstrip()


class _Channel:
    """What the checks of one channel share: finite samples, their time base and the unit factor."""

    def __init__(self, name: str, unit: str, x: np.ndarray, fs: float):
        self.name, self.unit, self.fs = name, unit, float(fs)
        self.x = np.asarray(x, dtype=float)
        self.finite = np.isfinite(self.x)
        self.n_bad = int(self.x.size - self.finite.sum())
        self.xf = self.x if self.n_bad == 0 else np.where(self.finite, self.x, 0.0)
        self.si = _si_factor(unit)
        self.duration_s = self.x.size / self.fs

    def t(self, i: float) -> float:
        return float(i) / self.fs

    def finding(self, kind, i0, i1, value, threshold, unit, message) -> QualityFinding:
        return QualityFinding(
            kind=kind,
            channel=self.name,
            start_s=self.t(i0),
            end_s=self.t(i1),
            value=float(value),
            threshold=float(threshold),
            unit=unit,
            message=message,
        )


def _nan_gaps(c: _Channel, spec: QualitySpec) -> list[QualityFinding]:
    if c.n_bad <= spec.nan_max_samples:
        return []
    starts, lengths = _runs(~c.finite)
    k = int(np.argmax(lengths))
    return [
        c.finding(
            "nan_gap",
            starts[0],
            starts[-1] + lengths[-1],
            c.n_bad,
            spec.nan_max_samples,
            "samples",
            f"{c.name}: {c.n_bad} samples are missing (NaN) in {starts.size} gap(s), the longest "
            f"{lengths[k] / c.fs:.3g} s at {starts[k] / c.fs:.3g} s: the recorder lost data; statistics "
            "skip the gap, spectra across it are not the vibration's.",
        )
    ]


def _clipping(
    c: _Channel, spec: QualitySpec, full_scale: float | None
) -> tuple[list[QualityFinding], np.ndarray]:
    out = []
    x = c.x[c.finite]
    at_extreme = np.zeros(c.x.size, bool)
    if x.size < 2:
        return out, at_extreme
    n_at, spans, sides = 0, [], []
    for side, value in (("maximum", float(x.max())), ("minimum", float(x.min()))):
        at = c.x == value  # a vibration reaches its extreme once; a saturated channel many times (flat tops)
        idx = np.flatnonzero(at)
        if idx.size < 2 or (idx.size >= 3 and np.ptp(np.diff(idx)) == 0):
            continue  # once, or at exactly equal spacing: a periodic signal sampled in step with its period
        at_extreme |= at
        starts, lengths = _runs(at)
        n_at += idx.size
        spans += [idx[0], idx[-1] + 1]
        sides.append(
            f"{idx.size} at the {side} {_fmt(value, c.unit)} (longest flat top {int(lengths.max())})"
        )
    if n_at >= spec.clip_min_samples:
        out.append(
            c.finding(
                "clipping",
                min(spans),
                max(spans),
                n_at,
                spec.clip_min_samples,
                "samples",
                f"{c.name}: {n_at} samples sit exactly at the record's extremes ({'; '.join(sides)}): "
                "the channel saturated (range too small or the sensor overloaded); peaks and RMS are "
                "underestimated.",
            )
        )
    else:
        at_extreme[:] = False
    if full_scale is not None and full_scale > 0:
        over = np.abs(c.xf) >= 0.98 * full_scale
        if over.any():
            idx = np.flatnonzero(over)
            out.append(
                c.finding(
                    "clipping",
                    idx[0],
                    idx[-1] + 1,
                    float(np.abs(x).max()),
                    full_scale,
                    c.unit,
                    f"{c.name}: {idx.size} samples reach 98 % of the channel's full scale "
                    f"{_fmt(full_scale, c.unit)}: the range was too small for this run.",
                )
            )
    return out, at_extreme


def _flat_and_repeated(c: _Channel, spec: QualitySpec, exclude: np.ndarray) -> list[QualityFinding]:
    out = []
    if c.x.size < 3:
        return out
    same = (np.diff(c.x) == 0) & c.finite[1:] & c.finite[:-1] & ~exclude[1:]
    starts, lengths = _runs(same)
    min_len = max(int(round(spec.flat_min_s * c.fs)) - 1, 1)
    long = lengths >= min_len
    if long.any():
        total = int(lengths[long].sum() + long.sum())
        k = int(np.argmax(lengths))
        out.append(
            c.finding(
                "flat_line",
                starts[long][0],
                starts[long][-1] + lengths[long][-1] + 1,
                (lengths[k] + 1) / c.fs,
                spec.flat_min_s,
                "s",
                f"{c.name}: the signal is constant at {_fmt(c.x[starts[k]], c.unit)} for "
                f"{(lengths[k] + 1) / c.fs:.3g} s from {starts[k] / c.fs:.3g} s "
                f"({total / c.fs:.3g} s flat in all): a loose cable or a dead sensor, not vibration.",
            )
        )
    short = ~long
    n_rep = int(lengths[short].sum())
    n = int(c.finite.sum())
    if n and n_rep / n > spec.repeated_max_fraction:
        idx = starts[short]
        out.append(
            c.finding(
                "repeated_samples",
                idx[0],
                idx[-1] + 2,
                n_rep / n,
                spec.repeated_max_fraction,
                "",
                f"{c.name}: {100 * n_rep / n:.3g} % of the samples repeat the one before "
                "(a stuttering recorder or a too coarse resolution): the spectrum above a few Hz "
                "is distorted.",
            )
        )
    return out


def _spikes(c: _Channel, spec: QualitySpec, exclude: np.ndarray) -> list[QualityFinding]:
    """Samples whose second difference d = x[i] - (x[i-1] + x[i+1])/2 stands ``spike_z`` robust σ (1.4826·MAD
    of d) out while their neighbours agree with each other (|x[i+1] - x[i-1]| < |d|: a spike, not a step)."""
    if c.x.size < 5:
        return []
    x = c.xf
    d = x[1:-1] - 0.5 * (x[:-2] + x[2:])
    ok = c.finite[1:-1] & c.finite[:-2] & c.finite[2:] & ~exclude[1:-1]
    r = d[ok]
    scale = 1.4826 * float(np.median(np.abs(r - np.median(r)))) if r.size else 0.0
    if not scale > 0:
        return []
    z = np.abs(d) / scale
    hit = np.flatnonzero(ok & (z > spec.spike_z) & (np.abs(x[2:] - x[:-2]) < np.abs(d)))
    if hit.size == 0:
        return []
    k = int(hit[np.argmax(z[hit])])
    return [
        c.finding(
            "spike",
            hit[0] + 1,
            hit[-1] + 2,
            float(z[k]),
            spec.spike_z,
            "robust σ",
            f"{c.name}: {hit.size} isolated sample(s) stand up to {z[k]:.3g} robust standard deviations "
            f"from their neighbours, the largest {_fmt(c.x[k + 1], c.unit)} at {(k + 1) / c.fs:.4g} s: "
            "electrical interference or a knock on the cable; they inflate the peak and the crest factor.",
        )
    ]


def _offset_and_drift(c: _Channel, spec: QualitySpec) -> list[QualityFinding]:
    if c.si is None or c.finite.sum() < 2:
        return []
    out = []
    t = np.flatnonzero(c.finite) / c.fs
    x = c.x[c.finite] * c.si
    mean = float(x.mean())
    tc = t - t.mean()
    slope = float(np.sum(tc * (x - mean)) / np.sum(tc * tc))  # least squares (no BLAS: it spins under load)
    change = slope * (t[-1] - t[0])
    if abs(mean) > spec.dc_offset_max_m_s2:
        out.append(
            c.finding(
                "dc_offset",
                0,
                c.x.size,
                mean,
                spec.dc_offset_max_m_s2,
                "m/s²",
                f"{c.name}: the mean is {mean:.3g} m/s²; an AC-coupled accelerometer on a moving "
                f"machine averages to ~0 (limit ±{spec.dc_offset_max_m_s2:g} m/s²): a sensor offset or "
                "a DC-coupled channel; remove the mean (detrend) before peaks or RMS.",
            )
        )
    if abs(change) > spec.drift_max_m_s2:
        out.append(
            c.finding(
                "drift",
                0,
                c.x.size,
                change,
                spec.drift_max_m_s2,
                "m/s²",
                f"{c.name}: the baseline drifts by {change:.3g} m/s² over the {c.duration_s:.3g} s "
                f"(limit ±{spec.drift_max_m_s2:g} m/s²): a sensor warming up or a failing cable; "
                "high-pass the record before using its low frequencies.",
            )
        )
    return out


def _psd(c: _Channel, spec: QualitySpec) -> tuple[np.ndarray, np.ndarray] | None:
    """(freqs_hz, one-sided Welch PSD) of the channel (in m/s² when an acceleration) at ``mains_resolution_hz``
    (Hann, 50 % overlap, as toolkit.spectra.welch_psd without its confidence bounds: the screen needs speed),
    or None when the record is too short for two segments or has gaps."""
    from scipy.signal import welch

    nperseg = int(round(c.fs / spec.mains_resolution_hz))
    if c.n_bad or c.x.size < 2 * nperseg:
        return None
    f, p = welch(
        c.x * (1.0 if c.si is None else c.si),
        c.fs,
        window="hann",
        nperseg=nperseg,
        noverlap=nperseg // 2,
        detrend="constant",
    )
    return f, p


def _hum_lines(c: _Channel, spec: QualitySpec, psd) -> list:
    """The ``toolkit.mains.HumLine``s the screen attributes to hum: prominent and at least
    ``mains_min_amplitude_m_s2`` (strongest first)."""
    from toolkit.mains import hum_lines

    if psd is None:
        return []
    return [
        line
        for line in hum_lines(psd[0], psd[1], fs=c.fs, min_prominence_db=spec.mains_min_prominence_db)
        if line.amplitude >= spec.mains_min_amplitude_m_s2
    ]


def hum_frequencies_hz(channels, fs: float, spec: QualitySpec | None = None) -> list[float]:
    """Frequencies of the lines the screen's ``mains_hum`` check attributes to hum on any of ``channels``
    (``ingest.Channel``s sampled at ``fs``): what an FRF peak table must not call a resonance."""
    spec = spec or QualitySpec()
    found = set()
    for ch in channels:
        c = _Channel(ch.name, ch.unit, ch.data, fs)
        found.update(round(line.frequency_hz, 6) for line in _hum_lines(c, spec, _psd(c, spec)))
    return sorted(found)


def _hum(c: _Channel, spec: QualitySpec, psd) -> list[QualityFinding]:
    lines = _hum_lines(c, spec, psd)
    if not lines:
        return []
    top = lines[0]
    names = ", ".join(
        f"{line.frequency_hz:.2f} Hz" for line in sorted(lines, key=lambda line: line.frequency_hz)
    )
    return [
        c.finding(
            "mains_hum",
            0,
            c.x.size,
            top.prominence_db,
            spec.mains_min_prominence_db,
            "dB",
            f"{c.name}: mains hum at {names} (the {top.mains_hz:g} Hz grid; strongest "
            f"{top.amplitude:.3g} m/s² at {top.frequency_hz:.2f} Hz, {top.prominence_db:.0f} dB above its "
            "neighbours): a ground loop or an unshielded cable; these lines are not machine sources or "
            "resonances.",
        )
    ]


def _units(c: _Channel, spec: QualitySpec) -> list[QualityFinding]:
    if c.si is None or not c.unit or c.finite.sum() < 2:
        return []
    level = float(np.std(c.x[c.finite])) * c.si
    lo, hi = spec.plausible_rms_min_m_s2, spec.plausible_rms_max_m_s2
    if lo <= level <= hi or level == 0:
        return []
    g_unit = c.si > 1.0
    other = level / STANDARD_GRAVITY if g_unit else level * STANDARD_GRAVITY
    if not lo <= other <= hi:
        return []
    alt = "m/s²" if g_unit else "g"
    return [
        c.finding(
            "units",
            0,
            c.x.size,
            level,
            hi if level > hi else lo,
            "m/s²",
            f"{c.name}: an RMS of {level:.3g} m/s² (as {c.unit}) is implausible for the harvester "
            f"({lo:g}–{hi:g} m/s²); read as {alt} it would be {other:.3g} m/s²: check the channel's unit "
            f"(harvib relabel --unit).",
        )
    ]


def _stationarity(c: _Channel, spec: QualitySpec, psd) -> list[QualityFinding]:
    """Window mean squares against their chi-square band (Bendat & Piersol 8.5), Bonferroni over the windows."""
    from scipy import stats

    nw = int(round(spec.stationarity_window_s * c.fs))
    n_windows = c.x.size // nw if nw > 0 else 0
    if n_windows < 4 or psd is None:
        return []
    x = c.x[: n_windows * nw] - float(np.mean(c.x))
    ms = np.mean(x.reshape(n_windows, nw) ** 2, axis=1)
    p = psd[1][1:]  # without DC: the mean is removed
    if not p.sum() > 0:
        return []
    be = float(p.sum() ** 2 / np.sum(p**2) * (psd[0][1] - psd[0][0]))  # (∫S)²/∫S², Hz
    nu = max(2.0 * be * spec.stationarity_window_s, 1.0)
    ref = float(np.median(ms)) * nu / stats.chi2.ppf(0.5, nu)  # the median of χ²_ν/ν is below 1
    alpha = spec.stationarity_false_alarm / n_windows
    lo, hi = stats.chi2.ppf(alpha / 2, nu) / nu, stats.chi2.ppf(1 - alpha / 2, nu) / nu
    ratio = ms / ref
    out_of = np.flatnonzero((ratio < lo) | (ratio > hi))
    if out_of.size == 0:
        return []
    k = int(out_of[np.argmax(np.abs(np.log(ratio[out_of])))])
    rms_ratio = float(np.sqrt(ratio[k]))
    return [
        c.finding(
            "non_stationary",
            out_of[0] * nw,
            (out_of[-1] + 1) * nw,
            rms_ratio,
            float(np.sqrt(hi if ratio[k] > 1 else lo)),
            "× RMS",
            f"{c.name}: the RMS of {out_of.size} of {n_windows} windows of {spec.stationarity_window_s:g} s "
            f"lies outside its {100 * (1 - spec.stationarity_false_alarm):.4g} % chi-square band "
            f"({np.sqrt(lo):.2f}–{np.sqrt(hi):.2f} × the record's); the worst is {rms_ratio:.2f} × at "
            f"{k * spec.stationarity_window_s:.3g} s: speed or ground changed during the run, so one RMS "
            "does not describe it and the comparison with the (stationary) model is unsafe.",
        )
    ]


def screen_channel(
    name: str, unit: str, x, fs: float, spec: QualitySpec | None = None, *, full_scale: float | None = None
) -> list[QualityFinding]:
    """Every single-channel check of one channel (``x`` in ``unit``, sampled at ``fs`` Hz)."""
    spec = spec or QualitySpec()
    c = _Channel(name, unit, x, fs)
    out = _nan_gaps(c, spec)
    clip, at_extreme = _clipping(c, spec, full_scale)
    out += clip
    out += _flat_and_repeated(c, spec, at_extreme)
    held = np.zeros(c.x.size, bool)  # samples equal to a neighbour: the median filter passes them unchanged
    held[1:] = np.diff(c.x) == 0
    held[:-1] |= held[1:]
    out += _spikes(c, spec, held | at_extreme)
    out += _offset_and_drift(c, spec)
    psd = _psd(c, spec)
    out += _hum(c, spec, psd)
    out += _units(c, spec)
    if not any(f.kind in ("clipping", "flat_line", "nan_gap", "spike") for f in out):
        out += _stationarity(c, spec, psd)  # a dropout or clipping is already the reason the RMS varies
    return out


# -- one recording ---------------------------------------------------------------------------------


def _rate_findings(n: int, fs: float, warnings: Sequence[str], duration_s: float) -> list[QualityFinding]:
    from ingest.checks import length_warnings

    out = []
    for text in length_warnings(n, fs):
        m = re.search(r"at ([0-9.]+) Hz: check", text)
        other = float(m.group(1)) if m else float("nan")
        out.append(
            QualityFinding(
                kind="sample_rate",
                channel="",
                start_s=0.0,
                end_s=duration_s,
                value=n / fs,
                threshold=float("nan"),
                unit="s",
                message=f"{text}: a recorder set to {other:g} Hz but exported as {fs:g} Hz "
                "shifts every frequency by their ratio.",
            )
        )
    for text in warnings:
        if "time column" in text:
            m = re.search(r"by up to ([0-9.eE+-]+) s", text)
            out.append(
                QualityFinding(
                    kind="time_column",
                    channel="",
                    start_s=0.0,
                    end_s=duration_s,
                    value=float(m.group(1)) if m else float("nan"),
                    threshold=float("nan"),
                    unit="s",
                    message=f"at ingest: {text}: samples may be missing or repeated "
                    "(a jump in the time column).",
                )
            )
    return out


def channel_levels(rec) -> dict[str, dict]:
    """channel -> {"axis", "unit", "rms_m_s2"} (the standard deviation in m/s², None if not an acceleration)."""
    out = {}
    for ch in rec.channels:
        si = _si_factor(ch.unit)
        x = ch.data[np.isfinite(ch.data)]
        level = float(np.std(x)) * si if si is not None and x.size > 1 else None
        out[ch.name] = {"axis": ch.axis, "unit": ch.unit, "rms_m_s2": level}
    return out


def screen_recording(
    rec, spec: QualitySpec | None = None, *, name: str = "", full_scale: Mapping[str, float] | None = None
) -> QualityReport:
    """Every single-recording check of an ``ingest.Recording`` (``full_scale``: channel -> range, when known)."""
    spec = spec or QualitySpec()
    full_scale = full_scale or {}
    findings = _rate_findings(rec.n_samples, rec.fs, rec.warnings, rec.duration_s)
    for ch in rec.channels:
        findings += screen_channel(
            ch.name, ch.unit, ch.data, rec.fs, spec, full_scale=full_scale.get(ch.name)
        )
    return QualityReport(
        recording=name or rec.source_path, findings=tuple(findings), levels=channel_levels(rec)
    )


# -- the day ---------------------------------------------------------------------------------------

DAY_UNIT = "× the day's"  # the unit of a day-level ``units`` finding (a ratio to the other recordings)


def _axis_levels(report: QualityReport) -> dict[str, float]:
    out = {}
    for lv in report.levels.values():
        if lv.get("axis") in ("X", "Y", "Z") and lv.get("rms_m_s2"):
            out.setdefault(lv["axis"], float(lv["rms_m_s2"]))
    return out


def screen_day(reports: Sequence[QualityReport], spec: QualitySpec | None = None) -> list[QualityReport]:
    """The reports with the day-level findings (``axes_swapped``, ``units``) replaced by a fresh check
    of each recording against the median levels of the *other* recordings of the day (needs >= 3)."""
    spec = spec or QualitySpec()
    levels = [_axis_levels(r) for r in reports]
    out = []
    for i, report in enumerate(reports):
        kept = [f for f in report.findings if not (f.kind == "axes_swapped" or f.unit == DAY_UNIT)]
        others = [lv for j, lv in enumerate(levels) if j != i]
        if len(others) >= 2:
            kept += _day_units(report, levels[i], others, spec) + _day_axes(report, levels[i], others, spec)
        out.append(report.with_findings(kept))
    return out


def _median_levels(others: list[dict[str, float]]) -> dict[str, float]:
    axes = {a for lv in others for a in lv}
    return {
        a: float(np.median([lv[a] for lv in others if a in lv]))
        for a in axes
        if sum(a in lv for lv in others) >= 2
    }


def _day_units(report, mine, others, spec) -> list[QualityFinding]:
    day = _median_levels(others)
    out = []
    for ch, lv in report.levels.items():
        a = lv.get("axis")
        if a not in day or a not in mine or not lv.get("rms_m_s2") or _si_factor(lv.get("unit", "")) is None:
            continue
        ratio = mine[a] / day[a]
        if max(ratio, 1 / ratio) < spec.day_units_ratio:
            continue
        corrected = ratio / STANDARD_GRAVITY if ratio > 1 else ratio * STANDARD_GRAVITY
        if max(corrected, 1 / corrected) >= spec.day_units_ratio:
            continue  # not a g/m/s² mix-up: some other fault (a dead sensor, a wrong gain)
        alt = "m/s²" if ratio > 1 else "g"
        out.append(
            QualityFinding(
                kind="units",
                channel=ch,
                start_s=0.0,
                end_s=float("nan"),
                value=ratio,
                threshold=spec.day_units_ratio,
                unit=DAY_UNIT,
                message=f"{ch}: its level is {ratio:.3g} × the day's median for axis {a} "
                f"({mine[a]:.3g} vs {day[a]:.3g} m/s²); in {alt} it would be "
                f"{corrected:.2f} ×: the unit looks wrong (harvib relabel --unit).",
            )
        )
    return out


def _day_axes(report, mine, others, spec) -> list[QualityFinding]:
    day = _median_levels(others)
    axes = sorted(a for a in mine if a in day)
    if len(axes) < 2:
        return []
    ref = {a: math.log(day[a]) for a in axes}
    own = {a: math.log(mine[a]) for a in axes}

    def cost(perm) -> float:
        return sum(abs(own[p] - ref[a]) for a, p in zip(axes, perm, strict=True))

    identity = cost(axes)
    best = min(itertools.permutations(axes), key=cost)
    gain = math.exp(identity - cost(best))
    if list(best) == axes or gain < spec.axes_min_gain:
        return []
    moved = ", ".join(f"{p} looks like {a}" for a, p in zip(axes, best, strict=True) if a != p)
    return [
        QualityFinding(
            kind="axes_swapped",
            channel="",
            start_s=0.0,
            end_s=float("nan"),
            value=gain,
            threshold=spec.axes_min_gain,
            unit="× fit",
            message=f"the X/Y/Z levels fit the day's {gain:.3g} × better with the axes permuted "
            f"({moved}): the sensor may be mounted turned or the channels plugged in swapped "
            "(harvib relabel --axis).",
        )
    ]


def _days(infos) -> dict[str, str]:
    """recording -> its day: the date of its start; a recording without a start (MAT and UFF exports lose it)
    belongs to the store's only day when every dated recording has the same, else to a day of its own ('')."""
    dated = {i.name: (getattr(i, "start", "") or "")[:10] for i in infos}
    known = {d for d in dated.values() if d}
    only = known.pop() if len(known) == 1 else ""
    return {name: d or only for name, d in dated.items()}


# -- a store ---------------------------------------------------------------------------------------

FULL_SCALE_PREFIX = "full_scale_"  # run metadata full_scale_<channel> = the channel's range, in its unit


def stated_full_scale(info, rec) -> dict[str, float]:
    """channel -> full scale from a stored recording's run metadata ``full_scale_<channel>`` (set with
    ``harvib meta STORE REC --set full_scale_Z=50`` or in campaign.toml: no supported export states it)."""
    md = getattr(info, "metadata", None)
    names = list(rec.channel_names)
    out = {}
    for key, value in md.extra.items() if md is not None else ():
        if not key.startswith(FULL_SCALE_PREFIX):
            continue
        ch = key[len(FULL_SCALE_PREFIX) :]
        try:
            v = float(value)
        except (TypeError, ValueError):
            v = math.nan
        if ch not in names or not (math.isfinite(v) and v > 0):
            raise HarvibError(
                f"recording {info.name!r}: run metadata {key} = {value!r}: expected {FULL_SCALE_PREFIX}<channel> "
                f"(channels: {', '.join(names)}) = the channel's full scale in its unit, a number > 0 "
                f"(harvib meta STORE {info.name} --set {key}=VALUE, or '' to unset)"
            )
        out[ch] = v
    return out


def screen_stored(store, info, spec: QualitySpec | None = None) -> QualityReport:
    """:func:`screen_recording` of a stored recording, with the full scale its run metadata states."""
    rec = store.read_recording(info.name)
    return screen_recording(rec, spec, name=info.name, full_scale=stated_full_scale(info, rec))


def screen_store(
    store, names: Sequence[str] | None = None, spec: QualitySpec | None = None, *, save: bool = False
) -> list[QualityReport]:
    """Screen recordings ``names`` of an ``ingest.Store`` (all when None), then the day-level checks of
    every recording of their days; with ``save`` each report that changed is stored under the run-metadata
    key ``quality`` (one commit each, recorded in the store's history). Returns the reports of ``names``."""
    spec = spec or QualitySpec()
    infos = [i for i in store.list_recordings() if not i.problem]
    by_name = {i.name: i for i in infos}
    wanted = list(by_name) if names is None else list(names)
    for name in wanted:
        if name not in by_name:
            raise HarvibError(
                f"{store.path}: no recording {name!r} (recordings: {', '.join(by_name) or 'none'})"
            )
    fresh = {name: screen_stored(store, by_name[name], spec) for name in wanted}
    day = _days(infos)
    stored = {i.name: stored_report(i) for i in infos}
    result = dict(fresh)
    for d in {day[n] for n in wanted}:
        members = [i.name for i in infos if day[i.name] == d]
        reports = []
        for name in members:
            rep = fresh.get(name) or stored.get(name)
            if rep is None:
                rep = screen_stored(store, by_name[name], spec)
            reports.append(rep)
        for rep in screen_day(reports, spec):
            if rep.recording in fresh or stored.get(rep.recording) is not None:
                result[rep.recording] = rep
    if save:
        for name, rep in result.items():
            old = stored.get(name)
            if old is None or old.to_metadata() != rep.to_metadata():
                store.set_metadata(name, **{METADATA_KEY: rep.to_metadata()})
    return [result[n] for n in wanted]


# -- what the findings change ----------------------------------------------------------------------


def mains_terms(fit) -> list[tuple[float, int] | None]:
    """Per component of a ``toolkit.sines.SineFit``: (mains_hz, harmonic) when its frequency is a mains
    line (within ``toolkit.mains.TOL_HZ`` of 50/60 Hz or a harmonic), else None."""
    from toolkit.mains import near_mains

    return [near_mains(c.frequency_hz) for c in fit.components]


def without_mains(fit):
    """The fit without its mains-frequency components (what may be saved as a machine source)."""
    keep = tuple(c for c, m in zip(fit.components, mains_terms(fit), strict=True) if m is None)
    return dataclasses.replace(fit, components=keep)


def unsafe_summary(report: QualityReport | None) -> str:
    """'' when nothing makes a comparison unsafe, else a sentence naming the findings that do."""
    if report is None or not report.unsafe:
        return ""
    parts = sorted({f"{KINDS[f.kind]}{' on ' + f.channel if f.channel else ''}" for f in report.unsafe})
    return (
        f"{report.recording}: {', '.join(parts)} — the measured RMS and spectrum are not the vibration's, so "
        "this verdict is unsafe (harvib quality shows the findings)"
    )


def report_of(store, name: str) -> QualityReport | None:
    """The report stored with recording ``name`` (None when it was never screened)."""
    md = store.recording_metadata(name)
    return QualityReport.from_metadata(name, md.extra.get(METADATA_KEY, ""))
