"""The verdict of each calibrated recording (each channel of a joint calibration), before and after: the rule
of ``compare`` and the reports.

The calibration itself fits spectra; its verdict must not be a rule of its own. For each recording,
``toolkit.run_check.check_run`` estimates the road from the run's RMS, simulates the model on it at
the run's point and speed and judges the simulated run against the measurement with
``toolkit.validation`` (RMS error, band RMS ratios, PSD inside the measured confidence band). The
model before and the updated model after are simulated on the same road realisation (one seed per
recording), so a change of verdict comes from the parameters, not from the random road. The road is
fitted to the run's RMS, so the RMS criterion is marked fitted and does not count toward these verdicts.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from toolkit.calibrate import CalibrationResult
from toolkit.calibrate_joint import JointCalibrationResult
from toolkit.model import parse_point
from toolkit.run_check import check_run
from toolkit.validation import ValidationSpec

NO_VERDICT = "-"  # a before/after table's cell for a saved fit without a verdict
NO_VERDICT_REASON = (
    "the result holds no verdict for this fit (a joint calibration saved before harvib judged each channel): "
    "calibrate again, or judge each channel with harvib compare."
)


def with_verdicts(
    result: CalibrationResult | JointCalibrationResult,
    series: Mapping[str, tuple[np.ndarray, float]],
    *,
    spec: ValidationSpec | None = None,
    progress=None,
) -> CalibrationResult | JointCalibrationResult:
    """``result`` with each before/after fit (:class:`~toolkit.calibrate.RunFit`, or a joint result's
    :class:`~toolkit.calibrate_joint.ChannelFit`) carrying its ``check``.

    ``series``: ``{fit: (acceleration in m/s^2, fs)}``, the channel the spectra came from, keyed by recording
    (``toolkit.calibrate_inputs.series_from_store``) or, for a joint result, by ``recording/channel``
    (``ChannelFit.key``; ``toolkit.calibrate_inputs.joint_series_from_store``), each channel judged at its own
    point as ``compare`` judges it. The seed of recording k is the calibration's seed + k, as the day's report
    numbers its runs (the channels of a recording share its road)."""
    say = progress or (lambda _m: None)
    seed = int(result.settings.get("seed", 0))
    before, after = [], []
    for b, a, (key, point, speed_m_s, k) in zip(result.before, result.after, _fitted(result), strict=True):
        x, fs = series[key]
        say(f"verdict of {key}: the model before and after on the road fitted to its RMS (seed {seed + k})")
        kw = {"point": parse_point(point, "point"), "speed_m_s": speed_m_s, "spec": spec, "seed": seed + k,
              "label": key}  # fmt: skip
        before.append(replace(b, check=check_run(result.model, x, fs, **kw)))
        after.append(replace(a, check=check_run(result.updated, x, fs, **kw)))
    return replace(result, before=tuple(before), after=tuple(after))


def _fitted(result) -> list[tuple[str, str, float, int]]:
    """(series key, point, speed, recording index) of each before/after fit, in their order."""
    if isinstance(result, JointCalibrationResult):
        index = {r.name: k for k, r in enumerate(result.runs)}
        return [(f.key, f.point, result.runs[index[f.run]].speed_m_s, index[f.run]) for f in result.before]
    return [(s.name, s.point, s.speed_m_s, k) for k, s in enumerate(result.spectra)]
