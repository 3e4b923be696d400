"""ISO 2631-1 metrics: sines at band centres read the tabulated factors, VDV and MTVV in closed form."""

import math

import numpy as np
import pytest
from iso2631_tables import table

from harvib.base.errors import HarvibError
from toolkit import comfort

FS = 1000.0


def _sine(f_hz, rms_value=1.0, duration_s=40.0, fs=FS):
    t = np.arange(int(duration_s * fs)) / fs
    return math.sqrt(2) * rms_value * np.sin(2 * np.pi * f_hz * t)


@pytest.mark.parametrize(("axis", "weighting", "f_hz"), [
    ("Z", "Wk", 1.0), ("Z", "Wk", 5.0), ("Z", "Wk", 16.0), ("Z", "Wk", 80.0),
    ("X", "Wd", 1.0), ("X", "Wd", 4.0), ("Y", "Wd", 31.5),
])  # fmt: skip
def test_sine_at_band_centre_reads_the_tabulated_factor(axis, weighting, f_hz):
    """ISO 2631-1 Table 3: a 1 m/s² RMS sine at a band centre has a_w equal to the factor (within 0.2 dB)."""
    res = comfort.comfort_metrics({axis: _sine(f_hz)}, FS)
    a = res.axes[axis]
    assert a.weighting == weighting
    expected = table(weighting)[f_hz]
    assert abs(20 * math.log10(a.aw_m_s2 / expected)) < 0.2, (a.aw_m_s2, expected)
    # a steady sine: crest factor sqrt(2), MTVV = a_w, VDV/(a_w T^1/4) = (3/2)^(1/4) after the weighting
    assert a.crest == pytest.approx(math.sqrt(2), rel=0.02)
    assert a.mtvv_m_s2 == pytest.approx(a.aw_m_s2, rel=0.03)
    assert a.vdv_ratio == pytest.approx(1.5**0.25, rel=0.01)


def test_vdv_of_a_sine_in_closed_form():
    """∫ (A sin wt)^4 dt over whole periods = 3 A^4 T / 8, so VDV = A (3 T / 8)^(1/4)."""
    A, T, f = 2.5, 10.0, 3.0
    t = np.arange(int(T * FS)) / FS
    assert comfort.vdv(A * np.sin(2 * np.pi * f * t), FS) == pytest.approx(A * (3 * T / 8) ** 0.25, rel=1e-9)


def test_vdv_of_a_shock_and_of_a_constant():
    """A rectangular burst of height a and length d has VDV = a d^(1/4), whatever surrounds it."""
    x = np.zeros(int(20 * FS))
    x[5000:5500] = 3.0
    assert comfort.vdv(x, FS) == pytest.approx(3.0 * 0.5**0.25, rel=1e-12)
    assert comfort.vdv(np.full(2000, 0.7), FS) == pytest.approx(0.7 * 2.0**0.25, rel=1e-12)


def test_running_rms_and_mtvv_of_a_burst():
    """A 0.5 s burst of height 3 inside silence: the 1 s running RMS peaks at 3 sqrt(0.5)."""
    x = np.zeros(int(20 * FS))
    x[5000:5500] = 3.0
    r = comfort.running_rms(x, FS, 1.0)
    assert r.max() == pytest.approx(3 * math.sqrt(0.5), rel=1e-12)
    assert comfort.mtvv(x, FS, 0.25) == pytest.approx(3.0, rel=1e-12)
    assert r[4999] == 0 and r[7000] == 0


def test_vector_sum_a8_and_directive_values():
    """a_v with k = 1, A(8) = max(1.4 a_wx, 1.4 a_wy, a_wz) sqrt(T/8 h), the 2002/44/EC status."""
    rng = np.random.default_rng(1)
    x, y, z = (s * rng.standard_normal(int(120 * FS)) for s in (0.3, 0.2, 0.6))
    res = comfort.comfort_metrics({"X": x, "Y": y, "Z": z}, FS, exposure_h=4.0)
    aw = {a: r.aw_m_s2 for a, r in res.axes.items()}
    assert res.av_m_s2 == pytest.approx(math.sqrt(sum(v**2 for v in aw.values())), rel=1e-12)
    cand = {"X": 1.4 * aw["X"], "Y": 1.4 * aw["Y"], "Z": aw["Z"]}
    best = max(cand, key=cand.get)
    assert res.a8_axis == best
    assert res.a8_m_s2 == pytest.approx(cand[best] * math.sqrt(4.0 / 8.0), rel=1e-12)
    k = {"X": 1.4, "Y": 1.4, "Z": 1.0}
    vbest = max(res.axes, key=lambda a: k[a] * res.axes[a].vdv_m_s175)
    assert res.vdv_daily_m_s175 == pytest.approx(
        k[vbest] * res.axes[vbest].vdv_m_s175 * (4 * 3600 / 120) ** 0.25
    )
    d = res.to_dict()
    assert set(d["axes"]["X"]) >= {"aw", "crest", "mtvv", "vdv"} and {"av", "a8"} <= set(d)
    assert d["eu_values"] == {"a8_action": 0.5, "a8_limit": 1.15, "vdv_action": 9.1, "vdv_limit": 21.0}


@pytest.mark.parametrize(("a8", "status"), [(0.3, "below action value"), (0.8, "above action value"),
                                            (1.3, "above limit value")])  # fmt: skip
def test_directive_status(a8, status):
    # a 1 m/s² RMS sine at 6.3 Hz on z reads a_w = 1.054 (Table 3); scale it to the wanted A(8) at 8 h
    x = _sine(6.3, rms_value=a8 / table("Wk")[6.3], duration_s=20.0)
    res = comfort.comfort_metrics({"Z": x}, FS, exposure_h=8.0, seat=True)
    assert res.a8_m_s2 == pytest.approx(a8, rel=0.03)
    assert res.a8_status == status
    frame = comfort.comfort_metrics({"Z": x}, FS, exposure_h=8.0)  # not declared a seat
    assert frame.location == comfort.NOT_A_SEAT and frame.a8_status.startswith(status)
    assert comfort.NOT_A_SEAT in frame.a8_status and frame.health is None
    assert "health" not in frame.a8_status + frame.vdv_status


@pytest.mark.parametrize("f_hz", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("weighting", ["Wk", "Wd"])
def test_mtvv_and_peak_of_a_slow_sine_carry_no_filter_start_up(f_hz, weighting):
    """A sine of random phase: MTVV = |W(f)| A / sqrt(2), peak = |W(f)| A (the steady state), within 1 %.

    Filtered from rest, the start-up transient lifts MTVV by up to 13 % at 1 Hz (issue 25's audit)."""
    from toolkit.weighting import digital_response

    rng = np.random.default_rng(int(f_hz * 10) + len(weighting))
    axis = "Z" if weighting == "Wk" else "X"
    fs, amp = 256.0, 1.7
    t = np.arange(int(30 * fs)) / fs
    for phase in rng.uniform(0, 2 * np.pi, 4):
        x = amp * np.sin(2 * np.pi * f_hz * t + phase)
        gain = abs(digital_response(weighting, fs, f_hz))
        a = comfort.comfort_metrics({axis: x}, fs).axes[axis]
        assert a.mtvv_m_s2 == pytest.approx(gain * amp / math.sqrt(2), rel=0.01), phase
        assert a.peak_m_s2 == pytest.approx(gain * amp, rel=0.01), phase


@pytest.mark.parametrize("hours", [10 / 60, 0.5, 1.0, 4.0, 8.0, 24.0])
def test_caution_zone_boundaries_follow_eqs_b1_and_b2(hours):
    """Figure B.1: eq. B.1 keeps a_w T^(1/2), eq. B.2 a_w T^(1/4) constant along each boundary; at 8 h the
    zone is 0.43-0.87 (B.1) and 0.45-0.90 m/s² (B.2); eq. B.1 passes 3 and 6 m/s² at 10 min."""
    t_s = hours * 3600
    lo1, hi1 = comfort.caution_zone_bounds(hours, "B.1")
    lo2, hi2 = comfort.caution_zone_bounds(hours, "B.2")
    assert lo1 * math.sqrt(t_s) == pytest.approx(0.43 * math.sqrt(8 * 3600), rel=1e-12)
    assert hi1 * math.sqrt(t_s) == pytest.approx(0.87 * math.sqrt(8 * 3600), rel=1e-12)
    assert lo2 * t_s**0.25 == pytest.approx(0.45 * (8 * 3600) ** 0.25, rel=1e-12)
    assert hi2 * t_s**0.25 == pytest.approx(0.90 * (8 * 3600) ** 0.25, rel=1e-12)
    if hours == 10 / 60:
        assert (lo1, hi1) == pytest.approx((3.0, 6.0), rel=0.01)


@pytest.mark.parametrize(("aw", "b1", "b2"), [
    (0.30, "below", "below"), (0.44, "in", "below"), (0.60, "in", "in"), (0.88, "above", "in"), (0.95, "above", "above"),
])  # fmt: skip
def test_health_zone_status_on_a_declared_seat(aw, b1, b2):
    x = _sine(6.3, rms_value=aw / table("Wk")[6.3], duration_s=20.0)
    res = comfort.comfort_metrics({"Z": x}, FS, exposure_h=8.0, seat=True)
    assert res.health.aw_m_s2 == pytest.approx(aw, rel=0.01)
    assert res.health.status("B.1").split()[0] == b1 and res.health.status("B.2").split()[0] == b2
    d = res.to_dict()
    assert d["location"] == "seat" and d["health_zone"]["B.1"]["lower"] == pytest.approx(0.43)
    assert "health" in res.health_text
    frame = comfort.comfort_metrics({"Z": x}, FS, exposure_h=8.0).to_dict()
    assert frame["health_zone"] is None and frame["location"] == comfort.NOT_A_SEAT


def test_health_zone_axis_uses_the_1_4_factor_on_x():
    x = _sine(4.0, rms_value=0.4 / table("Wd")[4.0], duration_s=20.0)
    z = _sine(6.3, rms_value=0.5 / table("Wk")[6.3], duration_s=20.0)
    h = comfort.comfort_metrics({"X": x, "Z": z}, FS, seat=True).health
    assert h.axis == "X" and h.aw_m_s2 == pytest.approx(1.4 * 0.4, rel=0.01)


def test_seat_labels():
    assert comfort.is_seat_label("CH3", "seat Z") and comfort.is_seat_label("座椅垂向")
    assert not comfort.is_seat_label("frame Z", "机架")


def test_comfort_scale_overlaps():
    assert comfort.comfort_reaction(0.2) == ("not uncomfortable",)
    assert comfort.comfort_reaction(0.55) == ("a little uncomfortable", "fairly uncomfortable")


def test_bad_input_names_the_parameter():
    with pytest.raises(HarvibError, match="posture='lying'"):
        comfort.comfort_metrics({"Z": np.zeros(10)}, FS, posture="lying")
    with pytest.raises(HarvibError, match="exposure_h"):
        comfort.comfort_metrics({"Z": np.zeros(10)}, FS, exposure_h=0)
    with pytest.raises(HarvibError, match="expected one or more of X, Y, Z"):
        comfort.comfort_metrics({"W": np.zeros(10)}, FS)
    with pytest.raises(HarvibError, match="NaN"):
        comfort.comfort_metrics({"Z": np.array([0.0, np.nan, 1.0])}, FS)


def test_gravity_offset_gives_the_same_numbers_and_fast_path_matches_the_clause_functions():
    """The settled start removes a constant exactly; axis_comfort's one-pass metrics equal the
    plain clause functions applied to the weighted signal."""
    from toolkit.weighting import apply_weighting

    rng = np.random.default_rng(7)
    z = 0.4 * rng.standard_normal(int(60 * FS))
    a = comfort.comfort_metrics({"Z": z}, FS).axes["Z"]
    b = comfort.comfort_metrics({"Z": z + 9.81}, FS).axes["Z"]
    assert b.aw_m_s2 == pytest.approx(a.aw_m_s2, rel=1e-9) and b.vdv_m_s175 == pytest.approx(
        a.vdv_m_s175, rel=1e-9
    )
    aw = apply_weighting(z, FS, "Wk")
    assert a.aw_m_s2 == pytest.approx(comfort.weighted_rms(aw), rel=1e-12)
    assert a.crest == pytest.approx(comfort.crest_factor(aw), rel=1e-12)
    assert a.mtvv_m_s2 == pytest.approx(comfort.running_rms(aw, FS, 1.0).max(), rel=1e-9)
    assert a.vdv_m_s175 == pytest.approx(comfort.vdv(aw, FS), rel=1e-12)


def test_the_kept_running_rms_is_clause_6_3_1s_and_its_maximum_the_mtvv():
    """``keep_running``: each axis carries the running RMS of its weighted record (the figures draw it), the
    same as ``running_rms`` of ``apply_weighting``; MTVV is its maximum to the last bit, and every number is
    what the evaluation without it gives."""
    from toolkit.weighting import apply_weighting

    rng = np.random.default_rng(3)
    x = 0.3 * rng.standard_normal(int(20 * FS))
    x[12_000:12_300] += 4.0 * np.sin(2 * np.pi * 5.0 * np.arange(300) / FS)  # a shock: the MTVV is there
    axes = {"X": x[::-1].copy(), "Z": x}
    kept = comfort.comfort_metrics(axes, FS, tau_s=0.5, keep_running=True)
    plain = comfort.comfort_metrics(axes, FS, tau_s=0.5)
    for a, weighting in (("X", "Wd"), ("Z", "Wk")):
        r = kept.axes[a].running_m_s2
        want = comfort.running_rms(apply_weighting(axes[a], FS, weighting), FS, 0.5)
        np.testing.assert_allclose(r, want, rtol=1e-12, atol=1e-15)
        assert r.shape == x.shape and kept.axes[a].mtvv_m_s2 == r.max()
        assert kept.axes[a] == plain.axes[a] and plain.axes[a].running_m_s2 is None
    assert 12.0 < np.argmax(kept.axes["Z"].running_m_s2) / FS < 12.8
    assert kept.to_dict() == plain.to_dict()  # the JSON has no array
