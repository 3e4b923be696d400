"""toolkit.timeseries.Signal and the one measured-vs-model workflow (toolkit.compare_workflow): targets per
channel, per-channel verdicts and the joint verdict with its Šidák bound, its false-fail rate measured."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harvib.base.errors import HarvibError
from harvib.base.units import STANDARD_GRAVITY
from toolkit.compare_workflow import (
    Target,
    channel_targets,
    compare_with_model,
    joint_verdict,
    point_target,
    sidak_level,
)
from toolkit.excitation import RoadExcitation
from toolkit.model import PAPER_MODEL_PATH, load_model, parse_point
from toolkit.power import setting_for, sidak_bound, verdict_power
from toolkit.simulate import simulate
from toolkit.sines import fit_sines
from toolkit.timeseries import Signal
from toolkit.validation import ValidationSpec

POINTS = {"A": "frame:3.5:0", "B": "frame:0:0", "C": "soil_cutting_disc:0:0"}
FS, T = 200.0, 30.0


# ------------------------------------------------------------------------------------------------ Signal
def test_window_keeps_the_time_origin_and_the_fit_phase_refers_to_it():
    """A sine of phase phi at t = 0: fitted on the window from t0 its phase is phi + 2 pi f t0 (mod 2 pi)."""
    fs, f, phi = 500.0, 7.3, 0.4
    t = np.arange(int(20 * fs)) / fs
    sig = Signal(data=2.0 * np.sin(2 * np.pi * f * t + phi), fs_hz=fs, unit="m/s²", name="Z")
    w = sig.window(5.0, 15.0)
    assert w.t0_s == 5.0 and w.n_samples == int(10 * fs) and w.time_s()[0] == 5.0
    assert w.window(6.0, 8.0).t0_s == 6.0  # a window of a window: times stay on the recording's clock
    fit = fit_sines(w, n_sines=1)
    assert fit.t0_s == 5.0
    c = fit.components[0]
    expected = (phi + 2 * np.pi * f * 5.0) % (2 * np.pi)
    assert c.frequency_hz == pytest.approx(f, rel=1e-6)
    assert abs(np.angle(np.exp(1j * (c.phase_rad - expected)))) < 1e-4
    with pytest.raises(HarvibError, match="give fs"):
        fit_sines(w.data)


def test_in_si_is_the_one_conversion_rule():
    sig = Signal(data=np.ones(8), fs_hz=10.0, unit="g", name="Z", where="s.h5: recording 'r'")
    si = sig.in_si()
    assert si.unit == "m/s²" and np.allclose(si.data, STANDARD_GRAVITY) and "× 9.80665" in si.unit_note
    assert si.in_si() is si
    with pytest.raises(
        HarvibError, match=r"s\.h5: recording 'r' channel 'V' is in 'm/s', not an acceleration"
    ):
        Signal(data=np.ones(8), fs_hz=10.0, unit="m/s", name="V", where="s.h5: recording 'r'").in_si()
    assert "no unit" in Signal(data=np.ones(8), fs_hz=10.0, unit="", name="Z").in_si().unit_note


# ------------------------------------------------------------------------------------------------ targets
def test_each_channel_at_its_own_point_else_the_recordings():
    meta = {"point": "frame:3.5:0", "extra": {"point.B": "frame:0:0", "point.C": "soil_cutting_disc:0:0"}}
    t = channel_targets(meta, ["A", "B", "C"], recording="r")
    assert {c: (x.value, x.source) for c, x in t.items()} == {
        "A": ("frame:3.5:0", "recording"),
        "B": ("frame:0:0", "channel"),
        "C": ("soil_cutting_disc:0:0", "channel"),
    }
    assert all(
        x.kind == "dof" and x.value == "x1" for x in channel_targets(meta, ["A", "B"], dof="x1").values()
    )
    assert {x.value for x in channel_targets(meta, ["A", "B"], point="frame:1:0").values()} == {"frame:1:0"}
    typed = channel_targets(meta, ["A", "B"], default_point="frame:2:0")
    assert (typed["A"].value, typed["A"].source, typed["B"].value) == ("frame:2:0", "given", "frame:0:0")
    with pytest.raises(
        HarvibError,
        match=r"recording 'r' has no measurement point for channel 'A'.*"
        r"harvib meta STORE r --set point=frame:3\.5:0",
    ):
        channel_targets({"extra": {"point.B": "frame:0:0"}}, ["A", "B"], recording="r")


# ------------------------------------------------------------------------------------------------ verdicts
@pytest.fixture(scope="module")
def paper():
    return load_model(PAPER_MODEL_PATH), RoadExcitation(road_class="D", speed_m_s=0.58)


def _signals(result, unit_scale: float = 1.0, unit: str = "m/s²") -> list[Signal]:
    return [
        Signal(
            data=result.point_acceleration(*parse_point(p)) / unit_scale, fs_hz=result.fs, name=c, unit=unit
        )
        for c, p in POINTS.items()
    ]


TARGETS = {c: point_target(p) for c, p in POINTS.items()}


def test_three_channels_each_judged_and_the_joint_bound_is_sidaks(paper):
    model, exc = paper
    sim = simulate(model, exc, duration_s=T, fs=FS, seed=1)
    meas = simulate(model, exc, duration_s=T, fs=FS, seed=2)
    r = compare_with_model(_signals(meas, STANDARD_GRAVITY, "g"), TARGETS, simulation=sim)
    assert [c.channel for c in r.channels] == ["A", "B", "C"]
    for c in r.channels:  # each channel against the model at its own point, in m/s² (converted from g)
        assert c.measured.unit == "m/s²" and "9.80665" in c.measured.unit_note
        expected = sim.point_acceleration(*parse_point(POINTS[c.channel]))
        assert np.allclose(c.comparison.simulated_signal, expected[: c.comparison.simulated_signal.size])
        assert c.verdict.information["power_words"] and 0 < c.false_fail_probability < 1
    p = [c.false_fail_probability for c in r.channels]
    assert r.joint.false_fail_bound == pytest.approx(1 - math.prod(1 - v for v in p))
    assert r.joint.per_channel_level == pytest.approx(1 - 0.95 ** (1 / 3))
    assert r.joint.passed == all(c.passed for c in r.channels)
    assert r.joint.evidence == (r.joint.false_fail_bound <= 0.05)
    table = r.table()
    assert list(table.index) == ["A", "B", "C"] and set(table["verdict"]) <= {"PASS", "FAIL"}


def test_a_wrong_model_fails_jointly(paper):
    """k4 x3 in the measured truth: the disc sensor sees it, so the joint verdict fails."""
    model, exc = paper
    sim = simulate(model, exc, duration_s=T, fs=FS, seed=1)
    truth = simulate(
        model.with_params({"k4": 3 * model.parameters["k4"].value}), exc, duration_s=T, fs=FS, seed=2
    )
    r = compare_with_model(_signals(truth), TARGETS, simulation=sim, power=False)
    assert not r.joint.passed and "C" in r.joint.failed
    assert r.joint.false_fail_bound is None and "unknown" in r.joint.summary()


def test_joint_false_fail_rate_on_the_true_model_lies_between_max_p_and_the_sidak_bound(paper):
    """A strict spec (RMS 8 %, bands x1.3) so that false fails are frequent enough to count over 10 seed pairs:
    the joint fail rate is at least each channel's and at most the Šidák bound, up to binomial spread (3 sigma).
    More seeds and the default spec: benchmarks/bench_joint_verdict.py (docs/validation.md).

    Each channel's p_i is the false-fail probability ``compare_with_model`` attaches (``verdict_with_power``:
    ``toolkit.power.verdict_power`` at the setting ``setting_for`` gives for the comparison), computed here
    without the detectable factors, which this test does not use (``parameters=[]``: 4 s instead of 50 s; p_i
    depends on the model, setting and spec only). That ``compare_with_model``'s joint bound is Šidák's of these
    p_i is checked by test_three_channels_each_judged_and_the_joint_bound_is_sidaks."""
    model, exc = paper
    spec = ValidationSpec(rms_error_max_percent=8.0, band_ratio_max=1.3)
    sim = simulate(model, exc, duration_s=T, fs=FS, seed=101)
    first = compare_with_model(
        _signals(simulate(model, exc, duration_s=T, fs=FS, seed=102)),
        TARGETS,
        simulation=sim,
        spec=spec,
        power=False,
    )
    p = []
    for c in first.channels:  # as verdict_with_power computes it for this comparison
        setting, why = setting_for(
            sim.excitation,
            c.target.point,
            fs=c.comparison.fs,
            duration_s=c.comparison.duration_s,
            internal_sources=sim.internal_sources,
        )
        assert setting is not None, why
        p.append(verdict_power(sim.model, setting, c.verdict.spec, parameters=[]).false_fail_probability)
    bound, p_max = sidak_bound(p), max(p)
    assert 0.3 < bound < 0.9  # the strict spec fails a right model often: the count below is informative
    n, fails = 10, 0
    for s in range(n):
        sim = simulate(model, exc, duration_s=T, fs=FS, seed=2 * s + 1)
        meas = simulate(model, exc, duration_s=T, fs=FS, seed=2 * s + 2)
        fails += not compare_with_model(
            _signals(meas), TARGETS, simulation=sim, spec=spec, power=False
        ).joint.passed
    rate = fails / n
    assert rate <= bound + 3 * math.sqrt(bound * (1 - bound) / n)
    assert rate >= p_max - 3 * math.sqrt(p_max * (1 - p_max) / n)


def test_joint_verdict_rule_on_given_rates():
    class R:
        def __init__(self, name, passed, p):
            self.channel, self.passed, self.false_fail_probability = name, passed, p

    j = joint_verdict([R("a", True, 0.01), R("b", False, 0.02)])
    assert not j.passed and j.failed == ("b",)
    assert j.false_fail_bound == pytest.approx(1 - 0.99 * 0.98) and j.evidence
    j = joint_verdict([R("a", True, 0.04), R("b", True, 0.04)])
    assert j.passed and not j.evidence and "no evidence" in j.summary()
    assert sidak_level(0.05, 1) == pytest.approx(0.05) and sidak_level(0.05, 4) == pytest.approx(
        0.012741, rel=1e-4
    )


def test_a_dof_target_and_a_missing_simulation_are_said(paper):
    model, exc = paper
    sim = simulate(model, exc, duration_s=10.0, fs=FS, seed=1)
    sig = _signals(sim)[:1]
    r = compare_with_model(sig, {"A": Target(kind="dof", value="x1")}, simulation=sim)
    assert r.first.power is None and "dof" in r.first.verdict.information["power_words"].lower()
    with pytest.raises(HarvibError, match="dof 'x99': no such DOF"):
        compare_with_model(sig, {"A": Target(kind="dof", value="x99")}, simulation=sim)
    with pytest.raises(HarvibError, match="give a simulation"):
        compare_with_model(sig, {"A": TARGETS["A"]})
