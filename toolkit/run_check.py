"""One run of a field day against the model at its own measurement point and speed.

"Run" here is a field recording (one pass of the machine; its metadata gives point and speed). A stored
computation (a simulation or optimisation result in the store) is a "stored run", ``toolkit.runs``.

The road is not measured, so it is estimated from the run (``toolkit.roughness``: the G_q(n0) whose
exact stationary RMS at the run's point, speed and fs equals the measured RMS, and its ISO 8608
class). The model is then simulated on that road (a fresh realisation, ``seed``) for the run's
length and compared with the measurement (``toolkit.compare``: the paper's Table 6 and the RMS
error against a tolerance). Because the road is fitted to the RMS, the RMS error here measures
the realisation's scatter and the internal sources, and the per-band ratio says whether the
spectral shape matches; it does not test the roughness. The verdict therefore marks the RMS
criterion as fitted and does not count it (``toolkit.validation``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from toolkit.compare import Comparison, compare_signals
from toolkit.excitation import RoadExcitation
from toolkit.model import Model
from toolkit.roughness import RoadEstimate, road_coefficient_from_rms
from toolkit.signals import rms
from toolkit.simulate import simulate
from toolkit.validation import RMS_CRITERION, ValidationSpec, Verdict, validate


@dataclass(frozen=True, kw_only=True)
class RunCheck:
    """The road estimated from a run, the comparison with the model on that road, and the verdict."""

    road: RoadEstimate
    comparison: Comparison
    bands: pd.DataFrame
    point: tuple[str, float, float]
    speed_m_s: float
    seed: int
    tolerance_percent: float
    validation: Verdict

    @property
    def rms_error_percent(self) -> float:
        return float(self.comparison.rms_error_percent)

    @property
    def worst_band_db(self) -> float:
        """The octave band where simulated and measured RMS differ most, as |20 log10(sim/meas)| in dB."""
        db = self.bands["ratio_db"].to_numpy(float)
        db = db[np.isfinite(db)]
        return float(np.max(np.abs(db))) if db.size else float("nan")

    @property
    def verdict(self) -> str:
        """``pass`` when every criterion of ``toolkit.validation`` passes (RMS error within the tolerance,
        band RMS ratios, PSD inside the measured confidence band), else ``fail``."""
        return "pass" if self.validation.passed else "fail"

    def to_dict(self) -> dict:
        return {"road": self.road.to_dict(), "comparison": self.comparison.to_dict(), "point": list(self.point),
                "speed_m_s": self.speed_m_s, "seed": self.seed, "tolerance_percent": self.tolerance_percent,
                "rms_error_percent": self.rms_error_percent, "worst_band_db": self.worst_band_db,
                "verdict": self.verdict, "validation": self.validation.to_dict()}  # fmt: skip


def check_run(
    model: Model,
    measured_m_s2,
    fs: float,
    *,
    point: tuple[str, float, float],
    speed_m_s: float,
    tolerance_percent: float | None = None,
    spec: ValidationSpec | None = None,
    seed: int = 0,
    label: str = "measured",
    resolution_hz: float = 0.5,
) -> RunCheck:
    """Estimate the road from the run's RMS, simulate the model on it at ``point`` and compare (see module).

    The verdict is ``toolkit.validation`` with ``spec`` (default: its defaults, the ones ``compare``
    and the reports use); ``tolerance_percent`` replaces the spec's RMS-error limit."""
    x = np.asarray(measured_m_s2, dtype=float)
    body, lon, lat = point
    measured_rms = rms(x - x.mean())  # the offset drift of a sensor is no vibration
    road = road_coefficient_from_rms(model, measured_rms, speed_m_s=speed_m_s, fs=fs, point=point)
    exc = RoadExcitation(speed_m_s=float(speed_m_s), gq_n0_m3=road.gq_n0_m3)
    sim = simulate(model, exc, duration_s=x.size / fs, fs=fs, seed=seed)
    simulated = sim.point_acceleration(body, lon, lat)
    source = f"point on {body} at {lon:g} m, {lat:g} m"
    cmp = compare_signals(x, fs, simulated, fs, label_measured=label, label_simulated=f"model, {source}",
                          simulated_source=source, detrend="constant")  # fmt: skip
    spec = spec or ValidationSpec()
    if tolerance_percent is not None:
        spec = replace(spec, rms_error_max_percent=float(tolerance_percent))
    return RunCheck(road=road, comparison=cmp, bands=cmp.by_band(resolution_hz=resolution_hz), point=(body, lon, lat),
                    speed_m_s=float(speed_m_s), seed=seed, tolerance_percent=float(spec.rms_error_max_percent),
                    validation=validate(cmp, spec, fitted=(RMS_CRITERION,)))  # fmt: skip
