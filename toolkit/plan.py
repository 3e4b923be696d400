"""Test plan: where to put the accelerometers, and for how long to record, to pin down model parameters.

For a set of sensor points the calibration's likelihood is the vector Whittle likelihood of the
channels' Welch cross-spectral matrices (``toolkit.whittle_vector``) with the model's matrix
S = G_r H S_q H^H + diag(n): the road level G_r of each run and each channel's white sensor noise n
are nuisance parameters. The Fisher information of the model parameters (unit coordinates of their
ranges, as ``toolkit.calibrate``) with the nuisances profiled out is the Schur complement
I_uu - I_uz I_zz^-1 I_zu (Cox & Reid, Parameter orthogonality, 1987, section 2); the predicted
covariance is r I^-1, with r the bin redundancy of the Welch ordinates (``whittle.bin_redundancy``),
as ``toolkit.calibrate`` and ``toolkit.calibrate_joint`` compute their intervals. The predicted 95 %
half-width is 1.96 sd; identifiability is ``toolkit.identifiability``'s rule, the one of the calibrations
(here on the expected information at the planned values: no data, so no bound or profile checks). Sets are
ranked by log det of the profiled
information (D-optimality; Atkinson & Donev, Optimum Experimental Designs, 10.1). The information
grows with the Welch dof nu of each run, so the record length for a target follows from nu.
The measurement model the plan assumes, and what breaks it: docs/test_plan.md.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from harvib.base.errors import HarvibError
from toolkit import identifiability, response, whittle, whittle_vector
from toolkit.calibrate import check_ranges
from toolkit.defaults import FS_HZ, PLAN_NOISE_RMS_M_S2, ROAD_CLASS, SPEED_M_S
from toolkit.excitation import RoadExcitation
from toolkit.model import Model
from toolkit.ranges import ParameterRange
from toolkit.spectra import _segment_plan, _window, welch_dof
from toolkit.whittle_vector import RunBlock, profiled_information  # noqa: F401 (the plan's information)

Z95 = 1.959963984540054
FD_STEP = 1e-3  # central-difference step in unit coordinates
MAX_SETS = 20_000


@dataclass(frozen=True, kw_only=True)
class PlanSettings:
    """What a test day would record: per run duration, runs, speed, road class, fs, band, sensor noise."""

    duration_s: float = 60.0
    runs: int = 3
    speed_m_s: float = SPEED_M_S
    road_class: str = ROAD_CLASS
    fs: float = FS_HZ
    band_hz: tuple[float, float] = (0.5, 25.0)
    resolution_hz: float = 0.1
    noise_rms_m_s2: float = PLAN_NOISE_RMS_M_S2
    tracks: str = "same"
    window: str = "hann"

    def check(self) -> None:
        for name in ("duration_s", "speed_m_s", "fs", "resolution_hz"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise HarvibError(f"{name} {v!r}: expected a positive number")
        if not (isinstance(self.runs, int) and self.runs >= 1):
            raise HarvibError(f"runs {self.runs!r}: expected a whole number >= 1")
        if not (math.isfinite(self.noise_rms_m_s2) and self.noise_rms_m_s2 > 0):
            raise HarvibError(
                f"noise {self.noise_rms_m_s2!r} m/s^2: expected a positive RMS (a noise-free "
                "sensor makes the single-road cross-spectral matrix singular)"
            )
        if self.duration_s * self.resolution_hz < 1:
            raise HarvibError(
                f"duration {self.duration_s:g} s: expected >= 1/resolution = "
                f"{1 / self.resolution_hz:g} s (one Welch segment)"
            )

    def to_json(self) -> dict:
        return {
            "duration_s": self.duration_s,
            "runs": self.runs,
            "speed_m_s": self.speed_m_s,
            "road_class": self.road_class,
            "fs": self.fs,
            "band_hz": list(self.band_hz),
            "resolution_hz": self.resolution_hz,
            "noise_rms_m_s2": self.noise_rms_m_s2,
            "tracks": self.tracks,
        }


@dataclass(frozen=True, kw_only=True)
class BinPlan:
    """The Welch bins of a planned run (the attributes ``whittle.fine_grid``/``expected_welch`` read)."""

    freq_hz: np.ndarray
    resolution_hz: float
    window: str
    nperseg: int
    step: int
    n_segments: int
    dof: float
    mask: np.ndarray

    @property
    def redundancy(self) -> float:
        return whittle.bin_redundancy(self.window, self.nperseg, self.step, self.n_segments)


def bin_plan(
    settings: PlanSettings, lines_hz: Sequence[float] = (), duration_s: float | None = None
) -> BinPlan:
    """The bins, dof and sine-line mask a run of ``duration_s`` would have (``whittle.measured_spectrum``)."""
    n = int(round((duration_s or settings.duration_s) * settings.fs))
    nperseg, step, n_seg = _segment_plan(n, settings.fs, settings.resolution_hz, 0.5)
    f = np.fft.rfftfreq(nperseg, 1.0 / settings.fs)
    lo, hi = settings.band_hz
    if not 0 < lo < hi or hi * 2 > settings.fs:
        raise HarvibError(f"band {lo:g}:{hi:g} Hz: expected 0 < fmin < fmax <= fs/2 = {settings.fs / 2:g} Hz")
    if lo < (whittle.HALF_WIDTH_BINS + 1) * settings.resolution_hz:
        raise HarvibError(
            f"band lower edge {lo:g} Hz: expected >= {(whittle.HALF_WIDTH_BINS + 1) * settings.resolution_hz:g} Hz"
        )
    f = f[(f >= lo) & (f <= hi)]
    res = settings.fs / nperseg
    mask = np.ones(f.size, bool)
    for fl in lines_hz:
        mask &= np.abs(f - fl) > 2 * res
    return BinPlan(
        freq_hz=f,
        resolution_hz=res,
        window=settings.window,
        nperseg=nperseg,
        step=step,
        n_segments=n_seg,
        dof=welch_dof(_window(settings.window, nperseg), step, n_seg),
        mask=mask,
    )


def unit_csd(
    model: Model,
    points: Sequence[str],
    bins,
    *,
    speed_m_s: float,
    fs: float | None,
    tracks: str,
    grid: np.ndarray | None = None,
) -> np.ndarray:
    """Expected Welch cross-spectral matrix (nb, P, P) of the points for G_q(n0) = 1 m^3."""
    grid = whittle.fine_grid(bins) if grid is None else grid
    road = RoadExcitation(speed_m_s=speed_m_s, tracks=tracks)
    fine = response.road_csd_matrix(model, points, grid, road, fs=fs, gq_n0_m3=1.0)
    return whittle_vector.expected_welch_matrix(bins, fine)


def unit_csd_derivatives(
    model: Model,
    points: Sequence[str],
    ranges: Sequence[ParameterRange],
    u0: np.ndarray,
    bins,
    *,
    speed_m_s: float,
    fs: float | None,
    tracks: str,
) -> tuple[np.ndarray, list[np.ndarray]]:
    """(U(u0), [dU/du_a]) by central differences of step ``FD_STEP`` in the unit coordinates (kept inside [0, 1])."""
    grid = whittle.fine_grid(bins)

    def at(u):
        m = model.with_params({r.name: float(r.from_unit(x)) for r, x in zip(ranges, u, strict=True)})
        return unit_csd(m, points, bins, speed_m_s=speed_m_s, fs=fs, tracks=tracks, grid=grid)

    return whittle_vector.unit_derivatives(at, u0, FD_STEP)


@dataclass(frozen=True, kw_only=True)
class Prediction:
    """Predicted 95 % intervals of one sensor set: half-widths (relative to the value, log ranges: of log theta),
    unit standard deviations, correlation, log det of the profiled information, unidentifiable parameters."""

    points: tuple[str, ...]
    halfwidth: dict[str, float | None]
    std_unit: dict[str, float]
    correlation: np.ndarray
    log_det: float | None
    unidentifiable: tuple[str, ...]
    reasons: dict[str, str]
    notes: dict[str, str]
    duration_s: float

    def to_json(self) -> dict:
        return {
            "points": list(self.points),
            "halfwidth": self.halfwidth,
            "log_det": self.log_det,
            "unidentifiable": list(self.unidentifiable),
            "reasons": self.reasons,
            "notes": self.notes,
            "std_unit": self.std_unit,
        }


def predict(
    info_u: np.ndarray,
    ranges: Sequence[ParameterRange],
    u0: np.ndarray,
    redundancy: float,
    points: Sequence[str],
    duration_s: float,
) -> Prediction:
    """Half-widths and identifiability from the profiled information (cov = r I^-1; ``toolkit.calibrate``'s rule)."""
    pd_ok, cov, sd, corr, logdet = whittle_vector.information_covariance(info_u, redundancy)
    half, std, reasons, notes = {}, {}, {}, {}
    for i, r in enumerate(ranges):
        std[r.name] = float(sd[i]) if pd_ok else math.inf
        j = identifiability.judge(
            r,
            u0[i],
            [("", (u0[i] - Z95 * sd[i], u0[i] + Z95 * sd[i]))],
            pd_ok=pd_ok,
            correlation_max=_max_other(corr, i),
        )
        if j.note:
            notes[r.name] = j.note
        if j.reason:
            reasons[r.name] = j.reason
            half[r.name] = None
        else:
            half[r.name] = float(relative_halfwidth(r, u0[i], Z95 * sd[i]))
    return Prediction(
        points=tuple(points),
        halfwidth=half,
        std_unit=std,
        correlation=corr,
        log_det=logdet,
        unidentifiable=tuple(n for n in half if half[n] is None),
        reasons=reasons,
        notes=notes,
        duration_s=duration_s,
    )


def _max_other(corr: np.ndarray, i: int) -> float | None:
    """The largest |correlation| of parameter i with another (None for one parameter)."""
    others = [abs(corr[i, j]) for j in range(corr.shape[0]) if j != i]
    return float(max(others)) if others else None


def relative_halfwidth(r: ParameterRange, u: float, half_unit: float) -> float:
    """Half-width relative to the value: of log theta on a log range (d theta/theta), else of theta / theta."""
    if r.scale == "log":
        return half_unit * math.log(r.high / r.low)
    return half_unit * (r.high - r.low) / float(r.from_unit(u))


@dataclass(frozen=True, kw_only=True)
class PlanResult:
    """Every candidate set's prediction, the best sets and the record length for the target."""

    candidates: tuple[Prediction, ...]
    d_optimal: Prediction | None
    fewest_for_target: Prediction | None
    duration_for_target_s: float | None
    blind: dict[str, tuple[str, ...]]  # "frame": parameters no single sensor on that body identifies
    reference_points: tuple[str, ...]
    target: float
    settings: PlanSettings
    params: tuple[str, ...]
    values: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict:
        return {
            "params": list(self.params),
            "values": self.values,
            "target": self.target,
            "settings": self.settings.to_json(),
            "candidates": [c.to_json() for c in self.candidates],
            "best": {
                "d_optimal": self.d_optimal.to_json() if self.d_optimal else None,
                "fewest_for_target": self.fewest_for_target.to_json() if self.fewest_for_target else None,
            },
            "duration_for_target_s": self.duration_for_target_s,
            "blind": {k: list(v) for k, v in self.blind.items()},
            "reference_points": list(self.reference_points),
        }


class Planner:
    """The expected Welch matrices of every candidate point once, then any subset's information by slicing."""

    def __init__(
        self, model: Model, points: Sequence[str], ranges: Sequence[ParameterRange], settings: PlanSettings
    ):
        check_ranges(model, ranges)
        settings.check()
        self.model, self.ranges, self.settings = model, list(ranges), settings
        self.points = list(dict.fromkeys(response.point_label(p) for p in points))
        for r in self.ranges:
            v = float(model.parameters[r.name].value)
            if not r.low <= v <= r.high:
                raise HarvibError(
                    f"parameter {r.name}: its value {v:g} lies outside the range "
                    f"{r.low:g}:{r.high:g}; give a range around it"
                )
        self.u0 = np.array([float(r.to_unit(model.parameters[r.name].value)) for r in self.ranges])
        lines = tuple(t.frequency_hz for s in model.sources for t in s.terms if t.frequency_hz > 0)
        self.bins = bin_plan(settings, lines)
        self.gain = RoadExcitation(road_class=settings.road_class, speed_m_s=settings.speed_m_s).gq_n0
        self.noise = whittle_vector.white_noise_psd(settings.noise_rms_m_s2, settings.fs)
        self.U, self.dU = unit_csd_derivatives(
            model,
            self.points,
            self.ranges,
            self.u0,
            self.bins,
            speed_m_s=settings.speed_m_s,
            fs=settings.fs,
            tracks=settings.tracks,
        )

    def information(self, subset: Sequence[str], dof: float | None = None) -> np.ndarray:
        """Profiled information (unit coordinates, not yet divided by the redundancy) of ``subset`` over the runs."""
        idx = [self.points.index(response.point_label(p)) for p in subset]
        sl = np.ix_(range(self.U.shape[0]), idx, idx)
        noise = np.full(len(idx), self.noise)
        blocks = [
            RunBlock(
                U=self.U[sl],
                dU=[d[sl] for d in self.dU],
                gain=self.gain,
                noise_psd=noise,
                noise_index=tuple(range(len(idx))),
                dof=dof or self.bins.dof,
                mask=self.bins.mask,
            )
            for _ in range(self.settings.runs)
        ]
        return profiled_information(blocks, len(idx))[1]

    def predict(self, subset: Sequence[str], duration_s: float | None = None) -> Prediction:
        d = duration_s or self.settings.duration_s
        bins = self.bins if duration_s is None else bin_plan(self.settings, (), d)
        return predict(
            self.information(subset, bins.dof),
            self.ranges,
            self.u0,
            bins.redundancy,
            [response.point_label(p) for p in subset],
            d,
        )

    def duration_for_target(
        self, subset: Sequence[str], target: float, max_duration_s: float = 24 * 3600.0
    ) -> float | None:
        """Shortest run length (s, each of ``runs`` runs) at which every half-width is <= ``target``; None when a
        parameter stays unidentifiable for any length (correlation) or needs more than ``max_duration_s``."""

        def ok(d):
            pr = self.predict(subset, d)
            return all(h is not None and h <= target for h in pr.halfwidth.values())

        seg = 1.0 / self.settings.resolution_hz
        lo, hi = seg, max(self.settings.duration_s, seg)
        while not ok(hi):
            if hi >= max_duration_s:
                return None
            lo, hi = hi, min(hi * 2, max_duration_s)
        if ok(lo):
            return float(lo)
        while hi - lo > max(0.5 * seg, 0.01 * hi):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if ok(mid) else (mid, hi)
        return float(math.ceil(hi))


def default_candidates(model: Model) -> list[str]:
    """Every body's reference point (BODY:0:0)."""
    return [f"{b.name}:0:0" for b in model.bodies]


def body_points(model: Model, body: str) -> list[str]:
    """A body's reference point and the attachment points of its connections (where a sensor can be bolted)."""
    pts = [f"{body}:0:0"]
    for c in model.connections:
        for end in (c.a, c.b):
            if end.body == body:
                pts.append(response.point_label((body, end.longitudinal_m, end.lateral_m)))
    return list(dict.fromkeys(pts))


def plan(
    model: Model,
    ranges: Sequence[ParameterRange],
    *,
    candidates: Sequence[str] = (),
    sensors: int = 2,
    settings: PlanSettings | None = None,
    target: float = 0.1,
    reference_body: str | None = None,
    max_sensors_for_target: int | None = None,
) -> PlanResult:
    """Predicted intervals for every set of ``sensors`` points among the model's bodies and ``candidates``;
    the D-optimal set, the fewest-sensor set meeting ``target`` (up to ``max_sensors_for_target``, default
    ``sensors``) and its record length; which parameters no single sensor on ``reference_body`` (default the
    model's first body, the frame) identifies, over its reference and attachment points and the candidates."""
    settings = settings or PlanSettings()
    if not (math.isfinite(target) and target > 0):
        raise HarvibError(f"target {target!r}: expected a positive relative half-width, e.g. 0.1 for +-10 %")
    pool = list(
        dict.fromkeys([response.point_label(p) for p in list(default_candidates(model)) + list(candidates)])
    )
    reference_body = reference_body or model.bodies[0].name
    model.body(reference_body)
    ref = [
        p
        for p in dict.fromkeys(body_points(model, reference_body) + pool)
        if p.split(":")[0] == reference_body
    ]
    if not (isinstance(sensors, int) and 1 <= sensors <= len(pool)):
        raise HarvibError(f"sensors {sensors!r}: expected 1..{len(pool)} (the candidate points)")
    kmax = max_sensors_for_target or sensors
    if math.comb(len(pool), max(sensors, kmax)) > MAX_SETS:
        raise HarvibError(
            f"{math.comb(len(pool), sensors)} sets of {sensors} among {len(pool)} points: "
            f"more than {MAX_SETS}; give fewer --candidates or --sensors"
        )
    planner = Planner(model, list(dict.fromkeys(pool + ref)), ranges, settings)
    preds = tuple(planner.predict(s) for s in itertools.combinations(pool, sensors))
    finite = [c for c in preds if c.log_det is not None]
    d_opt = max(finite, key=lambda c: c.log_det) if finite else None
    fewest = None
    for k in range(1, kmax + 1):
        sets = preds if k == sensors else [planner.predict(s) for s in itertools.combinations(pool, k)]
        meet = [
            c
            for c in sets
            if c.log_det is not None and all(h is not None and h <= target for h in c.halfwidth.values())
        ]
        if meet:
            fewest = max(meet, key=lambda c: c.log_det)
            break
    singles = [planner.predict([p]) for p in ref]
    blind = tuple(r.name for r in ranges if all(s.halfwidth[r.name] is None for s in singles))
    best = fewest or d_opt
    duration = planner.duration_for_target(best.points, target) if best is not None else None
    return PlanResult(
        candidates=preds,
        d_optimal=d_opt,
        fewest_for_target=fewest,
        duration_for_target_s=duration,
        blind={reference_body: blind},
        reference_points=tuple(ref),
        target=target,
        settings=settings,
        params=tuple(r.name for r in ranges),
        values={r.name: float(model.parameters[r.name].value) for r in ranges},
    )


def body_layout(model: Model) -> dict[str, tuple[float, float]]:
    """Plan-view position (longitudinal_m, lateral_m) of each body for a sketch: the first body at its origin,
    every other body at the mean of the first body's ends of the connections that hold it (its mounts)."""
    first = model.bodies[0].name
    out = {first: (0.0, 0.0)}
    for b in model.bodies[1:]:
        ends = [
            (o.longitudinal_m, o.lateral_m)
            for c in model.connections
            for e, o in ((c.a, c.b), (c.b, c.a))
            if e.body == b.name and o.body == first
        ]
        out[b.name] = tuple(np.mean(ends, axis=0)) if ends else (0.0, 0.0)
    return out


def point_position(model: Model, point: str) -> tuple[float, float]:
    """Where a sensor point sits in the sketch of :func:`body_layout`: at its offsets on a body that pitches or
    rolls (the first body's axes), at the body's position on a heave-only body (every point reads the same)."""
    from toolkit.model import parse_point

    body, lon, lat = parse_point(response.point_label(point), "point")
    b = model.body(body)
    if b.pitch or b.roll:
        return lon, lat
    return body_layout(model)[body]
