"""FRFs between channels: a noise-driven single-DOF system simulated by the toolkit against its
analytic FRF; the peak/mode table on a simulated recording of the paper model."""

import numpy as np
import pytest
from model_files import sdof

from harvib.base.errors import HarvibError
from toolkit import transfer
from toolkit.excitation import RoadExcitation
from toolkit.labels import labelled
from toolkit.model import PAPER_MODEL_PATH, load_model, load_model_text
from toolkit.simulate import simulate

M, K, C = 100.0, 4.0e4, 200.0
FS = 500.0


def analytic(f):
    """Base displacement q -> mass acceleration of m x'' + c (x' - q') + k (x - q) = 0."""
    w = 2 * np.pi * f
    return -(w**2) * (K + 1j * w * C) / (K - M * w**2 + 1j * w * C)


@pytest.fixture(scope="module")
def sdof_run():
    sim = simulate(load_model_text(sdof(m=M, k=K, c=C)), RoadExcitation(), duration_s=400.0, fs=FS, seed=3)
    return sim.road["left_track"].to_numpy(), sim.acceleration["x"].to_numpy()


def test_h1_holds_the_analytic_frf_within_its_confidence_band(sdof_run):
    q, a = sdof_run
    y = a + 0.3 * a.std() * np.random.default_rng(0).standard_normal(a.size)  # output noise: gamma² ≈ 0.97
    r = transfer.frf(q, y, FS, resolution_hz=0.05, input_unit="m", output_unit="m/s²")
    sel = (r.freq_hz >= 1.0) & (r.freq_hz <= 8.0)
    h = np.abs(analytic(r.freq_hz[sel]))
    inside = (h >= r.h1_mag_lower[sel]) & (h <= r.h1_mag_upper[sel])
    assert inside.mean() >= 0.9  # a 95 % band (Bendat & Piersol 9.90)
    half_width = (r.h1_mag_upper - r.h1_mag_lower)[sel] / (2 * np.abs(r.h1[sel]))
    assert np.median(half_width) < 0.1  # and the band is not trivially wide
    phase_err = np.abs(np.angle(r.h1[sel] / analytic(r.freq_hz[sel])))
    assert np.mean(phase_err <= r.h1_phase_ci_rad[sel]) >= 0.9
    assert 0.9 < np.median(r.coherence[sel]) < 0.99
    assert r.unit == "(m/s²)/(m)" and r.n_segments == 39


@pytest.mark.parametrize(("seconds", "resolution_hz"), [(8.0, 1.0), (60.0, 1.0)])
def test_magnitude_interval_covers_at_its_label(seconds, resolution_hz):
    """y = FIR(x) + noise at three coherence levels (0.95, 0.6, 0.3): the 95 % interval of |H1| holds the
    exact |H| in 95 % +- 3 % of the bins (n_d 14.3 and 113); Bendat & Piersol's joint region covers ~100 %."""
    fs, b = 256.0, np.array([1.0, 0.6, -0.3])
    inside, inside_phase, joint = [], [], []
    for seed in range(12 if seconds < 10 else 4):
        rng = np.random.default_rng(seed)
        x = rng.standard_normal(int(seconds * fs))
        y0 = np.convolve(x, b)[: x.size]
        for noise in (0.3, 1.0, 2.0):
            r = transfer.frf(x, y0 + noise * rng.standard_normal(x.size), fs, resolution_hz=resolution_hz)
            sel = (r.freq_hz > 2) & (r.freq_hz < fs / 2 - 2)
            h = np.polyval(b[::-1], np.exp(-2j * np.pi * r.freq_hz[sel] / fs))
            inside.append((np.abs(h) >= r.h1_mag_lower[sel]) & (np.abs(h) <= r.h1_mag_upper[sel]))
            inside_phase.append(np.abs(np.angle(r.h1[sel] / h)) <= r.h1_phase_ci_rad[sel])
            joint.append(np.abs(r.h1[sel] - h) <= r.h1_joint_radius[sel])
    assert np.concatenate(inside).mean() == pytest.approx(0.95, abs=0.03)
    assert np.concatenate(inside_phase).mean() == pytest.approx(0.95, abs=0.03)
    assert np.concatenate(joint).mean() > 0.99  # eq. 9.90 is not a 95 % magnitude interval


def test_h2_is_unbiased_by_input_noise_where_h1_is_not(sdof_run):
    q, a = sdof_run
    rng = np.random.default_rng(1)
    r = transfer.frf(q + 0.5 * q.std() * rng.standard_normal(q.size), a, FS, resolution_hz=0.1)
    sel = (r.freq_hz >= 2.0) & (r.freq_hz <= 5.0)
    h = np.abs(analytic(r.freq_hz[sel]))
    assert np.median(np.abs(r.h2[sel]) / h) == pytest.approx(1.0, abs=0.05)
    assert np.median(np.abs(r.h1[sel]) / h) < 0.9  # H1 reads low by G_xx / (G_xx + G_nn)


def test_peak_frequency_and_half_power_damping(sdof_run):
    q, a = sdof_run
    peaks = transfer.frf_peaks(transfer.frf(q, a, FS, resolution_hz=0.05), fmax_hz=10.0)
    assert len(peaks) == 1
    fn = np.sqrt(K / M) / (2 * np.pi)
    zeta = C / (2 * np.sqrt(K * M))
    assert peaks[0].frequency_hz == pytest.approx(fn, rel=0.01)
    assert peaks[0].damping_ratio == pytest.approx(zeta, rel=0.2)


FOUR_POINTS = [
    ("frame", 3.5, 0.0),
    ("frame", 0.6, -1.0),
    ("frame", 0.6, 1.0),
    ("vertical_lifting_device", 0.0, 0.0),
]
LOWEST_FLEXIBLE = {
    7: (3.185, 0.0588),
    8: (3.768, 0.0987),
    9: (6.073, 0.1037),
}  # mode: (f_n Hz, zeta) of the model


@pytest.fixture(scope="module")
def four_point_road_frf():
    model = load_model(PAPER_MODEL_PATH)
    sim = simulate(model, RoadExcitation(), duration_s=200.0, fs=200.0, seed=3, internal_sources=False)
    q = sim.road["left_track"].to_numpy()
    return (
        model,
        sim,
        [transfer.frf(q, sim.point_acceleration(*p), 200.0, resolution_hz=0.05) for p in FOUR_POINTS],
    )


def test_mode_table_finds_the_three_lowest_flexible_modes(four_point_road_frf):
    """pLSCF on the four-point road-input H1 of a simulated run: modes 7-9 within 2 % in f_n, 10 % in zeta."""
    model, _, resp = four_point_road_frf
    table = transfer.mode_table(resp, model, FOUR_POINTS, fmin_hz=0.5, fmax_hz=12.0)
    for mode, (fn, zeta) in LOWEST_FLEXIBLE.items():
        row = table[table["model_mode"] == mode]
        assert len(row) == 1, table
        assert row["model_frequency_hz"].iloc[0] == pytest.approx(fn, rel=1e-3)  # the model's own numbers
        assert row["measured_frequency_hz"].iloc[0] == pytest.approx(fn, rel=0.02)
        assert row["measured_damping_ratio"].iloc[0] == pytest.approx(zeta, rel=0.10)
        assert row["mac"].iloc[0] > 0.9
    assert not table[["measured_frequency_hz", "measured_damping_ratio"]].isna().any().any()
    one = transfer.mode_table(resp[:1], model, FOUR_POINTS[:1], fmin_hz=0.5, fmax_hz=12.0)
    assert "mac" not in one.columns
    # what the dashboard and the CLI print: every column in words, the peak magnitude with the FRF's unit
    shown = labelled(table, resp[0].unit)
    assert all("_" not in c for c in shown.columns), list(shown.columns)
    assert "peak |H1| (-)" in shown.columns and "MAC (-)" in shown.columns  # these FRFs carry no unit
    assert "peak |H1| ((m/s²)/m)" in labelled(table, "(m/s²)/m").columns


def test_the_old_peak_picking_misses_modes_the_identification_finds(four_point_road_frf):
    """The |H1| peaks of the same FRFs (the former mode table) see the frame heave mode only."""
    _, _, resp = four_point_road_frf
    power = sum(np.abs(r.h1) ** 2 for r in resp)
    combined = transfer.FrequencyResponse(**{**resp[0].__dict__, "h1": np.sqrt(power)})
    peaks = transfer.frf_peaks(combined, fmin_hz=0.5, fmax_hz=12.0)
    found = [p.frequency_hz for p in peaks]
    assert not all(any(abs(f - fn) < 0.02 * fn for f in found) for fn, _ in LOWEST_FLEXIBLE.values())


def test_mode_table_of_a_run_with_hum_has_no_mains_line_and_no_nan_row(four_point_road_frf):
    """A 50 Hz line and its 150 Hz harmonic on every output (a ground loop): no mode at a mains line."""
    model, sim, _ = four_point_road_frf
    q = sim.road["left_track"].to_numpy()
    t = np.arange(q.size) / 200.0
    rng = np.random.default_rng(7)
    resp = []
    for p in FOUR_POINTS:
        y = (
            sim.point_acceleration(*p).to_numpy()
            if hasattr(sim.point_acceleration(*p), "to_numpy")
            else sim.point_acceleration(*p)
        )
        hum = (
            0.5
            * y.std()
            * (np.sin(2 * np.pi * 50.0 * t + rng.uniform(0, 6)) + 0.5 * np.sin(2 * np.pi * 150.0 * t))
        )
        resp.append(
            transfer.frf(q + 1e-3 * q.std() * np.sin(2 * np.pi * 50.0 * t), y + hum, 200.0, resolution_hz=0.1)
        )
    assert 50.0 in [round(f) for f in transfer.mains_lines_in(resp)]
    table = transfer.mode_table(resp, model, FOUR_POINTS, fmin_hz=0.5, fmax_hz=60.0)
    assert (
        not table["measured_frequency_hz"].isna().any() and not table["measured_damping_ratio"].isna().any()
    )
    assert all(abs(f - 50.0) > 0.5 for f in table["measured_frequency_hz"]), table
    assert 50.0 in [round(f) for f in table.attrs["excluded_mains_hz"]]


def test_plscf_recovers_the_model_poles_from_its_exact_frf():
    """Noise-free model FRFs (toolkit.response): poles of modes 7-9 to 1e-3, shapes with MAC > 0.999."""
    from toolkit import modal_id
    from toolkit.model import Attachment
    from toolkit.modes import modal_analysis
    from toolkit.response import frf as model_frf

    model = load_model(PAPER_MODEL_PATH)
    f = np.arange(1, 401) * 0.05
    exact = model_frf(model, f, FOUR_POINTS)
    h = exact.values[:, :, 0] + exact.values[:, :, 1]  # both tracks, the same road
    ident = modal_id.identify_modes(f, h, fmin_hz=2.0, fmax_hz=10.0)
    modal = modal_analysis(model)
    G = np.array(
        [
            model.point_gradient(Attachment(body=b, longitudinal_m=lo, lateral_m=la))
            for b, lo, la in FOUR_POINTS
        ]
    )
    shapes = G @ modal.shapes.to_numpy()
    assert len(ident.modes) == 3
    for m, (mode, _) in zip(ident.modes, LOWEST_FLEXIBLE.items(), strict=True):
        assert m.frequency_hz == pytest.approx(modal.modes.loc[mode, "frequency_hz"], rel=1e-3)
        assert m.damping_ratio == pytest.approx(modal.modes.loc[mode, "damping_ratio"], rel=1e-2)
        assert transfer.mac(m.shape, shapes[:, mode - 1]) > 0.99
    d = ident.diagram
    assert set(d.columns) == {"order", "frequency_hz", "damping_ratio", "stable"} and d["stable"].any()


def test_bad_input_names_the_parameter():
    with pytest.raises(HarvibError, match="at least 3 averages"):
        transfer.frf(np.zeros(1000), np.zeros(1000), 100.0, resolution_hz=0.05)
    with pytest.raises(HarvibError, match="one length"):
        transfer.frf(np.zeros(10), np.zeros(11), 100.0)
    assert transfer.mac([1, 0], [0, 1]) == 0.0 and transfer.mac([1, 2], [2, 4]) == pytest.approx(1.0)


def test_a_mode_no_model_mode_explains_keeps_empty_model_columns(four_point_road_frf):
    """Sampled at 200 Hz, the model's 185 Hz mode folds to 200 - 185.07 = 14.93 Hz (damping scaled by
    185/15): a real pole of the record that no visible model mode within 25 % explains."""
    model, _, resp = four_point_road_frf
    table = transfer.mode_table(resp, model, FOUR_POINTS, fmin_hz=0.5, fmax_hz=20.0)
    alias = table[(table["measured_frequency_hz"] - 15.0).abs() < 0.3]
    assert len(alias) == 1 and np.isnan(alias["model_frequency_hz"].iloc[0]), table
    assert alias["measured_damping_ratio"].iloc[0] == pytest.approx(0.0105 * 185.07 / 15.0, rel=0.2)


@pytest.mark.parametrize("nperseg_even", [True, False])
def test_gxx_gyy_match_scipy_one_sided_at_every_bin_dc_included(nperseg_even):
    import scipy.signal

    rng = np.random.default_rng(2)
    x = rng.standard_normal(5000) + 0.3
    y = np.convolve(x, [0.5, 0.2])[: x.size] + 0.1 * rng.standard_normal(x.size)
    fs = 100.0 if nperseg_even else 99.0  # 1 Hz bins: nperseg 100 (even, with Nyquist) or 99
    r = transfer.frf(x, y, fs, resolution_hz=1.0)
    n = int(round(fs))
    _, pxx = scipy.signal.welch(x, fs, window="hann", nperseg=n, noverlap=n - max(1, int(round(n * 0.5))))
    _, pyy = scipy.signal.welch(y, fs, window="hann", nperseg=n, noverlap=n - max(1, int(round(n * 0.5))))
    assert np.allclose(r.gxx, pxx, rtol=1e-10, atol=1e-15) and np.allclose(r.gyy, pyy, rtol=1e-10, atol=1e-15)


def test_mode_table_pairs_each_model_mode_once_and_sees_mode_2(four_point_road_frf):
    """One identified mode per model mode; the 1.04 Hz pole is the model's mode 2 (1.037 Hz, 4.9 % of the
    largest amplitude at the points), not mode 3 at -21 % (a nearest-visible-mode pairing gave that)."""
    model, _, resp = four_point_road_frf
    table = transfer.mode_table(resp, model, FOUR_POINTS, fmin_hz=0.5, fmax_hz=12.0)
    paired = table["model_mode"].dropna()
    assert paired.is_unique, table
    near = table[(table["measured_frequency_hz"] - 1.037).abs() < 0.03 * 1.037]
    assert len(near) == 1 and near["model_mode"].iloc[0] == 2, table
    assert abs(near["frequency_error_percent"].iloc[0]) < 2


def test_pairing_is_one_to_one_nearest_first():
    visible = np.array([True, True, False])
    # 1.00 and 1.02 both near model 1.01; 2.5 near the invisible 2.4 only; 3.9 is 30 % from everything
    got = transfer._pair_modes([1.00, 1.02, 2.5, 3.9], np.array([1.01, 1.3, 2.4]), visible, 25.0)
    assert got == {0: 0, 1: 1}  # 1.00 takes 1.01 (0.99 %), 1.02 the next free one within 25 %


def test_a_30_s_record_of_few_averages_still_gives_the_flexible_modes():
    """The report's setting: 30 s at 1 kHz, internal sources on, three frame points, 13 averages (0.217 Hz
    bins). Poles of a real mode move 1-2 % in frequency and 5-15 % in damping from order to order here, so
    order-to-order stability alone kept no mode (the report said "no pole passes"); the cluster selection
    finds modes 7-9 within 2 % in frequency and 20 % in damping."""
    from toolkit.road import road_coefficient

    model = load_model(PAPER_MODEL_PATH)
    road = RoadExcitation(speed_m_s=0.58, gq_n0_m3=road_coefficient("D"))
    sim = simulate(model, road, duration_s=30.0, fs=1000.0, seed=4)
    q = sim.road.iloc[:, 0].to_numpy()
    points = FOUR_POINTS[:3]
    resp = [transfer.frf(q, sim.point_acceleration(*p), 1000.0, resolution_hz=13 / 2 / 30) for p in points]
    table = transfer.mode_table(resp, model, points, fmin_hz=0.5, fmax_hz=12.0)
    for mode, (fn, zeta) in LOWEST_FLEXIBLE.items():
        row = table[table["model_mode"] == mode]
        assert len(row) == 1, table
        assert row["measured_frequency_hz"].iloc[0] == pytest.approx(fn, rel=0.02)
        assert row["measured_damping_ratio"].iloc[0] == pytest.approx(zeta, rel=0.20)
    assert table["model_mode"].notna().all(), table  # no pole here that no model mode explains


def test_a_pole_fitted_to_noise_is_left_out(four_point_road_frf):
    """Three frame points of the same run: a 3.38 Hz pole (zeta 0.028) joins its cluster in 11 of 12 orders
    but its peak contribution is 1.5 times the H1 random error there (modes 7-9: 53-149 times): it is
    listed in below_noise, not in the table; without the noise it would be a mode."""
    from toolkit import modal_id

    model, sim, _ = four_point_road_frf
    q = sim.road["left_track"].to_numpy()
    resp = [
        transfer.frf(q, np.asarray(sim.point_acceleration(*p)), 200.0, resolution_hz=0.05)
        for p in FOUR_POINTS[:3]
    ]
    ident = transfer.identify(resp, fmin_hz=0.5, fmax_hz=12.0)
    assert any(abs(f - 3.38) < 0.05 and snr < modal_id.MIN_SNR for f, _, snr in ident.below_noise), (
        ident.below_noise
    )
    assert all(abs(m.frequency_hz - 3.38) > 0.05 for m in ident.modes)
    found = [m.frequency_hz for m in ident.modes]
    assert all(any(abs(f - fn) < 0.02 * fn for f in found) for fn, _ in LOWEST_FLEXIBLE.values())
    h = np.column_stack([r.h1 for r in resp])
    plain = modal_id.identify_modes(resp[0].freq_hz, h, fmin_hz=0.5, fmax_hz=12.0)  # no noise given
    assert any(abs(m.frequency_hz - 3.38) < 0.05 for m in plain.modes)
