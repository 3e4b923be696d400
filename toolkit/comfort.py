"""Whole-body vibration per ISO 2631-1:1997 (+ Amd 1:2010) and the EU directive 2002/44/EC.

From the three translational accelerations (m/s²) at a seat surface or a standing floor: the
frequency-weighted RMS a_w per axis (clause 6.1, weightings of ``toolkit.weighting``), its crest
factor (6.2.1), the running RMS and its maximum MTVV (6.3.1, linear integration, tau = 1 s), the
fourth-power vibration dose value VDV (6.3.2), the vector sum a_v with the multiplying factors k
(6.5 and 8.2), the daily exposure A(8) and the daily VDV against the directive's action and limit
values (0.5 / 1.15 m/s², 9.1 / 21 m/s^1.75; Art. 3 and Annex A, with the 1.4 factors on x, y), and
the health guidance caution zone of Annex B (Figure B.1, eqs. B.1 and B.2). Health and exposure are a
person's: they are named so only when the record is declared a seat (or standing-floor) measurement;
otherwise the same numbers are labelled as those of a point that is not a seat.
The numbers and clauses are collected in ``docs/iso2631.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from harvib.base.errors import HarvibError
from harvib.base.numeric import rms
from toolkit.weighting import apply_weighting

__all__ = ["AxisSpec", "POSTURES", "AxisComfort", "ComfortResult", "weighted_rms", "crest_factor", "running_rms",
           "mtvv", "vdv", "vector_sum", "daily_exposure_a8", "daily_vdv", "axis_comfort", "comfort_metrics",
           "comfort_reaction", "EU_A8_ACTION_M_S2", "EU_A8_LIMIT_M_S2", "EU_VDV_ACTION_M_S175",
           "EU_VDV_LIMIT_M_S175", "HealthZone", "health_guidance_zone", "caution_zone_bounds", "is_seat_label",
           "seat_declared_over",
           "NOT_A_SEAT"]  # fmt: skip

# Directive 2002/44/EC, Article 3(2): whole-body daily exposure values.
EU_A8_ACTION_M_S2 = 0.5
EU_A8_LIMIT_M_S2 = 1.15
EU_VDV_ACTION_M_S175 = 9.1
EU_VDV_LIMIT_M_S175 = 21.0
REFERENCE_DURATION_H = 8.0  # T0 of A(8)

# ISO 2631-1 Annex B, Figure B.1: the health guidance caution zone's lower and upper boundaries at 8 h,
# continued to other durations by eq. B.1 (a_w T^1/2 constant; 3 and 6 m/s² at 10 min) and by eq. B.2
# (a_w T^1/4 constant; the VDV-like 8.5-17 m/s^1.75 band). Figure B.1 spans 10 min to 24 h.
CAUTION_ZONE_8H_M_S2 = {"B.1": (0.43, 0.87), "B.2": (0.45, 0.90)}
CAUTION_ZONE_EXPONENT = {"B.1": 0.5, "B.2": 0.25}
CAUTION_ZONE_SPAN_H = (10.0 / 60.0, 24.0)
NOT_A_SEAT = "not a seat"
SEAT_WORDS = ("seat", "座椅", "座垫", "坐垫")  # a channel name or description naming a seat


@dataclass(frozen=True, kw_only=True)
class AxisSpec:
    """One measured axis: its weighting, the comfort factor k (clause 8.2) and the health factor
    (clause 7.2.3 / directive Annex A.1: 1.4 on x and y, 1 on z)."""

    axis: str
    weighting: str
    k_comfort: float
    k_health: float


# Clause 8.2.2.1 (seated, seat surface) and 8.2.3 (standing, floor): x, y with Wd, z with Wk, k = 1.
POSTURES: dict[str, tuple[AxisSpec, ...]] = {
    posture: (AxisSpec(axis="X", weighting="Wd", k_comfort=1.0, k_health=1.4),
              AxisSpec(axis="Y", weighting="Wd", k_comfort=1.0, k_health=1.4),
              AxisSpec(axis="Z", weighting="Wk", k_comfort=1.0, k_health=1.0))
    for posture in ("seated", "standing")
}  # fmt: skip

# Annex C.2.3: approximate reactions to a_v in public transport (the ranges overlap on purpose).
COMFORT_SCALE = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)


# ------------------------------------------------------------------------------- one signal
def weighted_rms(aw) -> float:
    """a_w = [1/T ∫ a_w²(t) dt]^(1/2) (ISO 2631-1 clause 6.1)."""
    return rms(aw)


def crest_factor(aw) -> float:
    """Peak |a_w| over a_w RMS (clause 6.2.1); above 9 the basic method may underestimate (6.2.1)."""
    a = np.asarray(aw, dtype=float)
    r = weighted_rms(a)
    return float(np.max(np.abs(a)) / r) if r > 0 else math.nan


def running_rms(aw, fs: float, tau_s: float = 1.0) -> np.ndarray:
    """a_w(t0) = [1/tau ∫_{t0-tau}^{t0} a_w²(t) dt]^(1/2), linear integration (clause 6.3.1).

    Before t0 = tau the integral runs from the record start (the signal is zero before it).
    """
    n = max(1, int(round(tau_s * fs)))
    return _running_from_cumsum(np.cumsum(np.square(np.asarray(aw, dtype=float))), n)


def _running_from_cumsum(c: np.ndarray, n: int) -> np.ndarray:
    """The running RMS over n samples from the cumulative sum ``c`` of the squares (windows before n samples
    start at the record start)."""
    window = c.copy()
    window[n:] -= c[:-n]
    np.maximum(window, 0.0, out=window)
    window /= n
    return np.sqrt(window, out=window)


def _max_window_sum(c: np.ndarray, n: int, scratch: np.ndarray | None = None) -> float:
    """Largest sum of n consecutive squares, from their cumulative sum ``c`` (windows before n
    samples start at the record start); ``scratch`` (len(c) - n floats) avoids an allocation."""
    first = float(c[min(n, c.size) - 1])
    if c.size <= n:
        return first
    d = np.subtract(c[n:], c[:-n], out=None if scratch is None else scratch[: c.size - n])
    return max(first, float(d.max()))


def mtvv(aw, fs: float, tau_s: float = 1.0) -> float:
    """Maximum transient vibration value, the largest running RMS (clause 6.3.1)."""
    n = max(1, int(round(tau_s * fs)))
    c = np.cumsum(np.square(np.asarray(aw, dtype=float)))
    return math.sqrt(max(_max_window_sum(c, n), 0.0) / n)


def vdv(aw, fs: float) -> float:
    """Vibration dose value VDV = [∫_0^T a_w⁴(t) dt]^(1/4), in m/s^1.75 (clause 6.3.2)."""
    a = np.asarray(aw, dtype=float)
    sq = a * a
    return float((np.dot(sq, sq) / fs) ** 0.25)


# ------------------------------------------------------------------------------- results
@dataclass(frozen=True, kw_only=True)
class AxisComfort:
    """Metrics of one axis (m/s², m/s^1.75); ``aw_m_s2`` etc. are before the factor k."""

    axis: str
    weighting: str
    k_comfort: float
    k_health: float
    aw_m_s2: float
    crest: float
    peak_m_s2: float
    mtvv_m_s2: float
    vdv_m_s175: float
    duration_s: float
    # the running RMS a_w(t0) at every sample (clause 6.3.1; its maximum is mtvv_m_s2), kept only when asked
    # (``comfort_metrics(..., keep_running=True)``: a full-rate array, 29 MB an axis for an hour at 1 kHz)
    running_m_s2: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def mtvv_ratio(self) -> float:
        """MTVV / a_w; above 1.5 the additional methods apply (clause 6.3.3)."""
        return self.mtvv_m_s2 / self.aw_m_s2 if self.aw_m_s2 > 0 else math.nan

    @property
    def vdv_ratio(self) -> float:
        """VDV / (a_w T^(1/4)); above 1.75 the additional methods apply (clause 6.3.3)."""
        d = self.aw_m_s2 * self.duration_s**0.25
        return self.vdv_m_s175 / d if d > 0 else math.nan

    def to_dict(self) -> dict:
        return {"weighting": self.weighting, "k": self.k_comfort, "k_health": self.k_health, "aw": self.aw_m_s2,
                "crest": self.crest, "peak": self.peak_m_s2, "mtvv": self.mtvv_m_s2, "vdv": self.vdv_m_s175,
                "mtvv_ratio": self.mtvv_ratio, "vdv_ratio": self.vdv_ratio}  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class HealthZone:
    """ISO 2631-1 Annex B.3.1: the highest k·a_w on the seat (k = 1.4 on x, y; clause 7.2.3) against the
    health guidance caution zone for the daily exposure time, by eq. B.1 and by eq. B.2."""

    axis: str
    aw_m_s2: float
    exposure_h: float
    bounds_m_s2: Mapping[str, tuple[float, float]]

    def status(self, equation: str) -> str:
        lo, hi = self.bounds_m_s2[equation]
        if self.aw_m_s2 > hi:
            return "above the caution zone (health risks likely)"
        if self.aw_m_s2 >= lo:
            return "in the caution zone (caution: potential health risks)"
        return "below the caution zone"

    @property
    def outside_figure(self) -> bool:
        """True when the exposure time lies outside Figure B.1's 10 min to 24 h."""
        return not (CAUTION_ZONE_SPAN_H[0] <= self.exposure_h <= CAUTION_ZONE_SPAN_H[1])

    def to_dict(self) -> dict:
        return {"axis": self.axis, "aw": self.aw_m_s2, "exposure_h": self.exposure_h,
                **{eq: {"lower": lo, "upper": hi, "status": self.status(eq)} for eq, (lo, hi) in self.bounds_m_s2.items()},
                "outside_figure_b1": self.outside_figure}  # fmt: skip


def caution_zone_bounds(exposure_h: float, equation: str = "B.1") -> tuple[float, float]:
    """(lower, upper) boundary of the Annex B health guidance caution zone in m/s² for a daily exposure of
    ``exposure_h`` hours: a_w1 T1^(1/2) = a_w2 T2^(1/2) (eq. B.1) or a_w1 T1^(1/4) = a_w2 T2^(1/4) (eq. B.2),
    through Figure B.1's boundaries at 8 h."""
    if equation not in CAUTION_ZONE_8H_M_S2:
        raise HarvibError(
            f"equation={equation!r}: expected one of {', '.join(CAUTION_ZONE_8H_M_S2)} (ISO 2631-1 Annex B)"
        )
    if not (math.isfinite(exposure_h) and exposure_h > 0):
        raise HarvibError(f"exposure_h={exposure_h!r}: expected a positive number of hours")
    scale = (REFERENCE_DURATION_H / exposure_h) ** CAUTION_ZONE_EXPONENT[equation]
    lo, hi = CAUTION_ZONE_8H_M_S2[equation]
    return lo * scale, hi * scale


def health_guidance_zone(
    aw_by_axis: Mapping[str, float], k_by_axis: Mapping[str, float], exposure_h: float
) -> HealthZone:
    """The seat's highest k·a_w (clause 7.2.3) against the Annex B caution zone of eqs. B.1 and B.2."""
    axis = max(aw_by_axis, key=lambda a: k_by_axis[a] * aw_by_axis[a])
    return HealthZone(
        axis=axis,
        aw_m_s2=k_by_axis[axis] * aw_by_axis[axis],
        exposure_h=float(exposure_h),
        bounds_m_s2={eq: caution_zone_bounds(exposure_h, eq) for eq in CAUTION_ZONE_8H_M_S2},
    )


def seat_declared_over(point: str | None, how: str) -> str | None:
    """The warning when a record is declared a seat (``how``: "--seat", "the seat box") while its run
    metadata point names no seat (e.g. frame:3.5:0), else None."""
    if not point or is_seat_label(point):
        return None
    return (
        f"{how} declares these channels a seat while the recording's point is {point} (harvib meta): "
        "the exposure and health wording follows the declaration"
    )


def is_seat_label(*texts: str) -> bool:
    """True when a channel's name or description names a seat (e.g. "seat Z", "座椅")."""
    return any(word in (t or "").lower() for t in texts for word in SEAT_WORDS)


UNITS = {"aw": "m/s²", "peak": "m/s²", "mtvv": "m/s²", "vdv": "m/s^1.75", "av": "m/s²", "a8": "m/s²",
         "vdv_daily": "m/s^1.75", "duration_s": "s", "exposure_h": "h", "fs": "Hz"}  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class ComfortResult:
    """ISO 2631-1 evaluation of one record and the directive's daily exposure for ``exposure_h``."""

    posture: str
    fs: float
    duration_s: float
    exposure_h: float
    tau_s: float
    axes: Mapping[str, AxisComfort]
    av_m_s2: float
    a8_m_s2: float
    a8_axis: str
    vdv_daily_m_s175: float
    vdv_daily_axis: str
    seat: bool = False
    health: HealthZone | None = None
    warnings: tuple[str, ...] = field(default=())

    @property
    def location(self) -> str:
        """ "seat" (or "standing floor") when declared so, else ``NOT_A_SEAT``."""
        if not self.seat:
            return NOT_A_SEAT
        return "seat" if self.posture == "seated" else "standing floor"

    @property
    def where(self) -> str:
        """ "at a seat", "at a standing floor" or "at a point that is not a seat" (for a sentence)."""
        return f"at a {self.location}" if self.seat else "at a point that is not a seat"

    def _qualified(self, status: str) -> str:
        return (
            status if self.seat else f"{status} if a person sat here ({NOT_A_SEAT}: not a person's exposure)"
        )

    @property
    def a8_status(self) -> str:
        """below action value / above action value / above limit value (directive 2002/44/EC Art. 3),
        qualified as hypothetical when the point is not a seat."""
        return self._qualified(_status(self.a8_m_s2, EU_A8_ACTION_M_S2, EU_A8_LIMIT_M_S2))

    @property
    def vdv_status(self) -> str:
        return self._qualified(_status(self.vdv_daily_m_s175, EU_VDV_ACTION_M_S175, EU_VDV_LIMIT_M_S175))

    @property
    def health_text(self) -> str:
        """One line on the Annex B caution zone, or why it is not given."""
        if self.health is None:
            return (
                f"ISO 2631-1 Annex B guidance: not assessed, the point is {NOT_A_SEAT} "
                "(declare a seat channel to assess it)"
            )
        h = self.health
        parts = [
            f"eq. {eq} zone {lo:.3g}-{hi:.3g} m/s²: {h.status(eq)}" for eq, (lo, hi) in h.bounds_m_s2.items()
        ]
        extra = " (exposure outside Figure B.1's 10 min-24 h)" if h.outside_figure else ""
        return (
            f"ISO 2631-1 Annex B health guidance, {h.exposure_h:g} h, k·a_w = {h.aw_m_s2:.3g} m/s² "
            f"(axis {h.axis}): " + "; ".join(parts) + extra
        )

    @property
    def comfort(self) -> tuple[str, ...]:
        return comfort_reaction(self.av_m_s2)

    def to_dict(self) -> dict:
        return {
            "posture": self.posture, "fs": self.fs, "duration_s": self.duration_s, "exposure_h": self.exposure_h,
            "tau_s": self.tau_s, "axes": {k: v.to_dict() for k, v in self.axes.items()}, "av": self.av_m_s2,
            "a8": self.a8_m_s2, "a8_axis": self.a8_axis, "a8_status": self.a8_status,
            "vdv_daily": self.vdv_daily_m_s175, "vdv_daily_axis": self.vdv_daily_axis,
            "vdv_status": self.vdv_status, "comfort": list(self.comfort), "seat": self.seat,
            "location": self.location, "where": self.where, "health_zone": None if self.health is None else self.health.to_dict(),
            "eu_values": {"a8_action": EU_A8_ACTION_M_S2, "a8_limit": EU_A8_LIMIT_M_S2,
                          "vdv_action": EU_VDV_ACTION_M_S175, "vdv_limit": EU_VDV_LIMIT_M_S175},
            "units": UNITS, "warnings": list(self.warnings),
        }  # fmt: skip


def _status(value: float, action: float, limit: float) -> str:
    if value > limit:
        return "above limit value"
    if value > action:
        return "above action value"
    return "below action value"


def comfort_reaction(av_m_s2: float) -> tuple[str, ...]:
    """The Annex C.2.3 reaction labels whose range holds a_v (overlapping ranges give two)."""
    return tuple(label for lo, hi, label in COMFORT_SCALE if lo <= av_m_s2 < hi)


# ------------------------------------------------------------------------------- combining axes
def vector_sum(aw_by_axis: Mapping[str, float], k_by_axis: Mapping[str, float]) -> float:
    """a_v = (k_x² a_wx² + k_y² a_wy² + k_z² a_wz²)^(1/2) (clause 6.5; k from clause 8.2)."""
    return math.sqrt(sum((k_by_axis[a] * v) ** 2 for a, v in aw_by_axis.items()))


def daily_exposure_a8(
    aw_by_axis: Mapping[str, float], k_by_axis: Mapping[str, float], exposure_h: float
) -> tuple[float, str]:
    """A(8) = max_axis(k a_w) (T/T0)^(1/2), T0 = 8 h (directive 2002/44/EC Annex A.1; ISO 2631-1 B.3.1)."""
    axis = max(aw_by_axis, key=lambda a: k_by_axis[a] * aw_by_axis[a])
    return k_by_axis[axis] * aw_by_axis[axis] * math.sqrt(exposure_h / REFERENCE_DURATION_H), axis


def daily_vdv(
    vdv_by_axis: Mapping[str, float], k_by_axis: Mapping[str, float], measured_s: float, exposure_h: float
) -> tuple[float, str]:
    """Daily VDV = max_axis(k VDV) (T_exp/T_meas)^(1/4) (clause 6.3.2's fourth-power dose; directive Annex A.1)."""
    axis = max(vdv_by_axis, key=lambda a: k_by_axis[a] * vdv_by_axis[a])
    return k_by_axis[axis] * vdv_by_axis[axis] * (exposure_h * 3600.0 / measured_s) ** 0.25, axis


# ------------------------------------------------------------------------------- entry points
def axis_comfort(
    x, fs: float, spec: AxisSpec, *, tau_s: float = 1.0, keep_running: bool = False
) -> AxisComfort:
    """Weight one axis (the filter started on the backcast past of the record, ``apply_weighting``) and take
    its metrics: a_w (6.1), crest factor (6.2.1), MTVV (6.3.1), VDV (6.3.2); with ``keep_running`` the running
    RMS itself (``running_m_s2``), MTVV its maximum."""
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise HarvibError(
            f"axis {spec.axis}: expected a 1-D acceleration record of at least 2 samples, got shape {a.shape}"
        )
    aw = apply_weighting(
        a, fs, spec.weighting
    )  # a constant offset (gravity) gives exactly 0 from the settled start
    # one pass per quantity, buffers reused: peak, squares -> VDV, cumulative squares -> a_w and MTVV
    peak = max(float(aw.max()), -float(aw.min()))
    sq = np.multiply(aw, aw)
    dose = float(np.dot(sq, sq))
    np.cumsum(sq, out=sq)
    total = float(sq[-1])
    if not (math.isfinite(total) and math.isfinite(peak)):
        raise HarvibError(f"axis {spec.axis}: the record holds NaN or infinite values")
    n_tau = max(1, int(round(tau_s * fs)))
    r = math.sqrt(total / a.size)
    running = _running_from_cumsum(sq, n_tau) if keep_running else None
    mtvv_m_s2 = (
        float(running.max())
        if running is not None
        else math.sqrt(max(_max_window_sum(sq, n_tau, scratch=aw), 0.0) / n_tau)
    )
    return AxisComfort(axis=spec.axis, weighting=spec.weighting, k_comfort=spec.k_comfort, k_health=spec.k_health,
                       aw_m_s2=r, crest=peak / r if r > 0 else math.nan, peak_m_s2=peak, mtvv_m_s2=mtvv_m_s2,
                       vdv_m_s175=(dose / fs) ** 0.25, duration_s=a.size / fs, running_m_s2=running)  # fmt: skip


def comfort_metrics(
    axes: Mapping[str, np.ndarray],
    fs: float,
    *,
    posture: str = "seated",
    exposure_h: float = 8.0,
    tau_s: float = 1.0,
    seat: bool = False,
    keep_running: bool = False,
) -> ComfortResult:
    """ISO 2631-1 evaluation of translational accelerations ``{"X": x, "Y": y, "Z": z}`` (m/s², any subset).

    ``seat``: the record is at a person's seat surface (or standing floor); only then is the Annex B
    health zone assessed and A(8) called an exposure;
    ``posture``: seated (seat surface, clause 8.2.2) or standing (floor, clause 8.2.3);
    ``exposure_h``: the daily exposure time of A(8) and the daily VDV; ``tau_s``: the MTVV window;
    ``keep_running``: each axis keeps its running RMS (``AxisComfort.running_m_s2``, for a figure).
    """
    if posture not in POSTURES:
        raise HarvibError(f"posture={posture!r}: expected one of {', '.join(POSTURES)}")
    if not (isinstance(fs, (int, float, np.floating)) and math.isfinite(fs) and fs > 0):
        raise HarvibError(f"fs={fs!r}: expected a positive sample rate in Hz")
    from toolkit.ranges import check_range

    check_range("exposure_h", exposure_h, "exposure_h")
    if not (math.isfinite(tau_s) and tau_s > 0):
        raise HarvibError(f"tau_s={tau_s!r}: expected a positive integration time in s")
    specs = {s.axis: s for s in POSTURES[posture]}
    unknown = [a for a in axes if a not in specs]
    if unknown or not axes:
        raise HarvibError(f"axes {sorted(axes)}: expected one or more of X, Y, Z")
    lengths = {np.asarray(v).size for v in axes.values()}
    if len(lengths) != 1:
        raise HarvibError(f"axes have different lengths {sorted(lengths)}: expected one record")
    per_axis = {
        a: axis_comfort(axes[a], fs, specs[a], tau_s=tau_s, keep_running=keep_running)
        for a in ("X", "Y", "Z")
        if a in axes
    }
    notes = []
    if len(per_axis) < 3:
        notes.append(
            f"only {', '.join(per_axis)} measured: a_v, A(8) and the daily VDV cover those axes only"
        )
    for r in per_axis.values():
        if r.crest > 9:
            notes.append(
                f"{r.axis}: crest factor {r.crest:.3g} > 9, the basic method may underestimate (clause 6.2.1)"
            )
        if r.mtvv_ratio > 1.5 or r.vdv_ratio > 1.75:
            notes.append(
                f"{r.axis}: MTVV/a_w = {r.mtvv_ratio:.3g}, VDV/(a_w T^1/4) = {r.vdv_ratio:.3g}: judge by MTVV "
                "and VDV too (clause 6.3.3)"
            )
    duration_s = next(iter(per_axis.values())).duration_s
    if duration_s < 60 * tau_s:
        notes.append(
            f"record of {duration_s:.3g} s: ISO 2631-1 clause 5.5 asks for enough time to be "
            "statistically representative"
        )
    aw = {a: r.aw_m_s2 for a, r in per_axis.items()}
    a8, a8_axis = daily_exposure_a8(aw, {a: r.k_health for a, r in per_axis.items()}, exposure_h)
    vdv_day, vdv_axis = daily_vdv(
        {a: r.vdv_m_s175 for a, r in per_axis.items()},
        {a: r.k_health for a, r in per_axis.items()},
        duration_s,
        exposure_h,
    )
    k_health = {a: r.k_health for a, r in per_axis.items()}
    if not seat:
        notes.append(
            f"the point is {NOT_A_SEAT}: the ISO 2631-1 numbers are those a person would feel there, "
            "not a measured exposure; Annex B is not assessed"
        )
    return ComfortResult(posture=posture, fs=float(fs), duration_s=duration_s, exposure_h=float(exposure_h),
                         tau_s=float(tau_s), axes=per_axis, seat=bool(seat),
                         health=health_guidance_zone(aw, k_health, exposure_h) if seat else None,
                         av_m_s2=vector_sum(aw, {a: r.k_comfort for a, r in per_axis.items()}),
                         a8_m_s2=a8, a8_axis=a8_axis, vdv_daily_m_s175=vdv_day, vdv_daily_axis=vdv_axis,
                         warnings=tuple(notes))  # fmt: skip
