"""The quality screen: every fault kind of the corpus found at medium severity with its span and value, a
clean record and day with no finding, the stationarity band's false-alarm rate on white noise near its
nominal rate, the spec's TOML override, the stored JSON, and the screen's speed.

The rates over many seeds are measured by benchmarks/bench_quality.py (docs/quality.md)."""

import sys
import time
from pathlib import Path

import numpy as np
import pytest

from toolkit.quality import (
    QualityFinding,
    QualityReport,
    QualitySpec,
    QualitySpecError,
    load_quality_spec,
    screen_channel,
    screen_day,
    screen_recording,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import quality_corpus as corpus  # noqa: E402

CLEAN_SEEDS = (0, 6, 12)  # 1 kHz, 30 s each (corpus.case)


@pytest.fixture(scope="module")
def clean():
    return {seed: corpus.clean_record(seed) for seed in CLEAN_SEEDS}


@pytest.fixture(scope="module")
def clean_reports(clean):
    return {seed: screen_recording(rec, name=str(seed)) for seed, rec in clean.items()}


def test_clean_records_and_their_day_have_no_finding(clean_reports):
    reports = list(clean_reports.values())
    assert [f.message for r in reports for f in r.findings] == []
    assert [f.message for r in screen_day(reports) for f in r.findings] == []


@pytest.mark.parametrize("kind", sorted(corpus.FAULTS))
def test_every_kind_is_found_at_medium_severity(kind, clean, clean_reports):
    rng = np.random.default_rng(7)
    bad = screen_recording(corpus.FAULTS[kind](clean[0], rng, "medium"), name="bad")
    if kind in corpus.DAY_KINDS:
        bad = screen_day([bad, clean_reports[6], clean_reports[12]])[0]
    found = bad.of_kind(kind)
    assert found, f"{kind} not found; findings: {[f.message for f in bad.findings]}"
    f = found[0]
    assert f.message and f.unit is not None and np.isfinite(f.start_s)


def test_dc_offset_and_spike_findings_measure_what_was_put_in():
    rng = np.random.default_rng(3)
    fs, n = 1000.0, 30_000
    x = rng.normal(0.0, 1.0, n) + 0.3
    x[12_345] += 15.0
    got = {f.kind: f for f in screen_channel("Z", "m/s²", x, fs)}
    assert set(got) == {"dc_offset", "spike"}
    assert abs(got["dc_offset"].value - 0.3) < 0.03 and got["dc_offset"].threshold == 0.1
    assert got["spike"].start_s == pytest.approx(12.345) and got["spike"].end_s == pytest.approx(12.346)
    # the same offset in g: 0.3 m/s² is 0.0306 g, and the threshold is in m/s²
    in_g = {f.kind: f for f in screen_channel("Z", "g", x / 9.80665, fs)}
    assert abs(in_g["dc_offset"].value - 0.3) < 0.03


def test_flat_line_span_and_nan_gap_count():
    rng = np.random.default_rng(4)
    fs = 1000.0
    x = rng.normal(0.0, 1.0, 20_000)
    x[5_000:5_400] = 0.0
    x[9_000:9_010] = np.nan
    got = {f.kind: f for f in screen_channel("X", "m/s²", x, fs)}
    assert set(got) == {"flat_line", "nan_gap"}
    assert got["flat_line"].start_s == pytest.approx(5.0, abs=0.002) and got[
        "flat_line"
    ].value == pytest.approx(0.4)
    assert got["nan_gap"].value == 10 and got["nan_gap"].start_s == pytest.approx(9.0)


def test_stationarity_band_false_alarm_rate_on_white_noise_is_near_nominal():
    """Gaussian white noise: the window mean squares are exactly scaled chi-square, so the record-wise
    false-alarm rate must be near the spec's (Bonferroni: at most it); 300 records at p = 0.05."""
    spec = QualitySpec(stationarity_false_alarm=0.05)
    rng = np.random.default_rng(11)
    hits = sum(
        any(f.kind == "non_stationary" for f in screen_channel("Z", "", rng.normal(size=6_000), 200.0, spec))
        for _ in range(300)
    )
    assert 3 <= hits <= 27  # binomial(300, 0.05): mean 15, 99.9 % range about 4-28; Bonferroni keeps it <= 15


def test_a_doubled_second_half_is_non_stationary():
    rng = np.random.default_rng(12)
    x = rng.normal(size=30_000)
    x[15_000:] *= 2.0
    (f,) = [f for f in screen_channel("Z", "m/s²", x, 1000.0) if f.kind == "non_stationary"]
    assert abs(np.log(f.value)) > np.log(1.3) and f.unit == "× RMS"  # the worst window: high or low


def test_spec_override_from_toml_and_errors_name_the_file_and_key(tmp_path):
    p = tmp_path / "q.toml"
    p.write_text("[quality]\ndc_offset_max_m_s2 = 0.5\n", encoding="utf-8")
    spec = load_quality_spec(p)
    assert spec.dc_offset_max_m_s2 == 0.5 and spec.spike_z == QualitySpec().spike_z
    x = np.random.default_rng(1).normal(size=10_000) + 0.3
    assert not [f for f in screen_channel("Z", "m/s²", x, 1000.0, spec) if f.kind == "dc_offset"]
    p.write_text("[quality]\ndc_ofset = 0.5\n", encoding="utf-8")
    with pytest.raises(QualitySpecError, match=r"q\.toml.*dc_ofset"):
        load_quality_spec(p)
    p.write_text("[quality]\nspike_z = -1\n", encoding="utf-8")
    with pytest.raises(QualitySpecError, match="spike_z"):
        load_quality_spec(p)


def test_stored_json_round_trips():
    f = QualityFinding(
        kind="mains_hum",
        channel="Z",
        start_s=0.0,
        end_s=float("nan"),
        value=31.0,
        threshold=12.0,
        unit="dB",
        message="hum",
    )
    rep = QualityReport(
        recording="r", findings=(f,), levels={"Z": {"axis": "Z", "unit": "m/s²", "rms_m_s2": 1.2}}
    )
    back = QualityReport.from_metadata("r", rep.to_metadata())
    assert (
        back.findings[0].kind == "mains_hum"
        and np.isnan(back.findings[0].end_s)
        and back.levels == rep.levels
    )
    assert (
        QualityReport.from_metadata("r", "not json") is None and QualityReport.from_metadata("r", "") is None
    )


def test_the_report_of_a_32_channel_record_with_many_findings_is_stored(tmp_path):
    # ~340 characters a finding: 32 channels x 5 findings is ~55 000, past a user value's 16 384 (ingest.metadata)
    from ingest import Store
    from ingest.recording import Channel, Recording
    from toolkit.quality import METADATA_KEY, stored_report

    channels = tuple(
        Channel(name=f"1-{i:02d}", unit="m/s²", axis="Z", description="", data=np.zeros(100))
        for i in range(32)
    )
    store = Store(tmp_path / "s.h5")
    store.write_recording(
        Recording(
            fs=100.0,
            start_time=None,
            channels=channels,
            raw_header="",
            source_path="r.txt",
            sha256="0" * 64,
            source_format="csv",
        ),
        "r",
    )
    findings = tuple(
        QualityFinding(
            kind=k,
            channel=c.name,
            start_s=1.0,
            end_s=2.0,
            value=1.0,
            threshold=0.5,
            unit="m/s²",
            message="a sentence a test engineer understands " * 4,
        )
        for c in channels
        for k in ("dc_offset", "drift", "spike", "flat_line", "non_stationary")
    )
    rep = QualityReport(recording="r", findings=findings)
    assert len(rep.to_metadata()) > 16384
    store.set_metadata("r", **{METADATA_KEY: rep.to_metadata()})
    info = next(i for i in store.list_recordings() if i.name == "r")
    assert stored_report(info).count == 160


def test_screen_of_a_30_s_three_channel_record_is_fast(clean):
    """CPU time, not wall time: the test machines run many processes on two cores (docs/quality.md, Speed)."""
    rec = clean[0]
    screen_recording(rec)  # warm the imports
    times = []
    for _ in range(3):
        t0 = time.process_time()
        screen_recording(rec)
        times.append(time.process_time() - t0)
    assert min(times) < 0.1  # measured ≈ 30 ms


def test_a_sine_sampled_in_step_is_not_clipping_but_a_clipped_one_is():
    t = np.arange(2_000) / 200.0
    x = 0.3 * np.sin(2 * np.pi * 3.0 * t)  # its maximum repeats exactly every 200 samples
    assert not [f for f in screen_channel("Y", "m/s²", x, 200.0) if f.kind == "clipping"]
    (f,) = [f for f in screen_channel("Y", "m/s²", np.clip(x, -0.25, 0.25), 200.0) if f.kind == "clipping"]
    assert f.value == np.sum(np.abs(np.clip(x, -0.25, 0.25)) == 0.25) and "saturated" in f.message


def test_the_frf_peak_table_leaves_out_the_lines_the_screen_calls_hum():
    """Hum on input and output (a ground loop) is a coherent |H1| peak at 50 Hz, 28 dB over the structure's
    1-DOF response there: without the screen's lines it is reported as a resonance, with them it is not,
    and the true 12 Hz resonance stays."""
    import scipy.signal as sg

    from ingest.recording import Channel
    from toolkit.quality import hum_frequencies_hz
    from toolkit.transfer import frf, frf_peaks

    fs = 1000.0
    rng = np.random.default_rng(3)
    t = np.arange(30_000) / fs
    u = rng.standard_normal(t.size)
    wn = 2 * np.pi * 12.0
    b, a = sg.bilinear([wn**2], [1, 2 * 0.05 * wn, wn**2], fs)
    hum = 0.3 * np.sin(2 * np.pi * 50.0 * t)
    x, y = u + hum, sg.lfilter(b, a, u) + hum + 0.01 * rng.standard_normal(t.size)
    r = frf(x, y, fs)
    hum_hz = hum_frequencies_hz(
        [Channel(name=n, unit="m/s^2", axis="Z", description="", data=d) for n, d in (("in", x), ("out", y))],
        fs,
    )
    assert [round(f) for f in hum_hz] == [50]  # only the mains line, not the 12 Hz mode
    before = [p.frequency_hz for p in frf_peaks(r)]
    after = [p.frequency_hz for p in frf_peaks(r, mains_hz=hum_hz)]
    assert any(abs(f - 50.0) < 0.5 for f in before) and not any(abs(f - 50.0) < 0.5 for f in after)
    assert any(abs(f - 12.0) < 0.3 for f in after)
    clean = [Channel(name="in", unit="m/s^2", axis="Z", description="", data=u)]
    assert hum_frequencies_hz(clean, fs) == []


def test_a_channel_reaching_its_stated_full_scale_is_clipping_only_when_the_range_is_known():
    """Peaks that reach 98 % of a 10 m/s² range without sitting at one value (no flat top): found from the
    range, and only from it; a range well above the record finds nothing."""
    rng = np.random.default_rng(5)
    x = rng.normal(0.0, 1.5, 30_000)  # its own peaks stay below 7 m/s²
    x[[5_000, 15_000, 25_000]] = [9.85, -9.9, 9.95]  # distinct values: no three samples at one extreme
    assert not [f for f in screen_channel("Z", "m/s^2", x, 1000.0) if f.kind == "clipping"]
    (f,) = [f for f in screen_channel("Z", "m/s^2", x, 1000.0, full_scale=10.0) if f.kind == "clipping"]
    assert f.value == pytest.approx(9.95) and f.threshold == 10.0 and f.start_s == 5.0 and f.end_s == 25.001
    assert "3 samples reach 98 %" in f.message
    assert not [f for f in screen_channel("Z", "m/s^2", x, 1000.0, full_scale=50.0) if f.kind == "clipping"]
