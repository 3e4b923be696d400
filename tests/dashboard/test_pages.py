"""AppTest runs of every dashboard page: widgets present, a run produces its tables and figures,
bad input gives an error message (never a Streamlit exception element)."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import numpy as np
import pytest
from streamlit.testing.v1 import AppTest

APP = str(Path(__file__).resolve().parents[2] / "dashboard" / "app.py")
TIMEOUT_S = 60


def page_app(page: str, store: str | None) -> AppTest:
    at = AppTest.from_string(f"from dashboard.app import main\nmain(page={page!r})", default_timeout=TIMEOUT_S)
    if store is not None:
        at.session_state["store_path"] = store
    return at


def no_exception(at: AppTest) -> None:
    assert not at.exception, [e.value for e in at.exception]


def figure_json(at: AppTest, i: int = 0) -> dict:
    return json.loads(at.get("plotly_chart")[i].proto.spec)


def values(v) -> np.ndarray:
    """A plotly JSON array: a plain list, or a typed array {"dtype", "bdata"} (base64)."""
    if isinstance(v, dict) and "bdata" in v:
        return np.frombuffer(base64.b64decode(v["bdata"]), dtype=np.dtype(v["dtype"]))
    return np.asarray(v, dtype=float)


# ---------------------------------------------------------------------------------- the app as a whole
def test_app_opens_on_recordings_with_the_store(small_store):
    at = AppTest.from_file(APP, default_timeout=TIMEOUT_S)
    at.session_state["store_path"] = small_store
    at.run()
    no_exception(at)
    assert at.title[0].value == "Recordings"
    assert at.sidebar.text_input(key="store_path").value == small_store
    assert len(at.get("plotly_chart")) == 1


def test_a_bad_store_path_shows_an_error(tmp_path):
    at = AppTest.from_file(APP, default_timeout=TIMEOUT_S)
    at.run()
    at.sidebar.text_input(key="store_path").input(str(tmp_path / "missing.h5")).run()
    no_exception(at)
    assert any("no such store" in e.value for e in at.error)
    not_a_store = tmp_path / "notes.h5"
    not_a_store.write_text("not hdf5")
    at.sidebar.text_input(key="store_path").input(str(not_a_store)).run()
    no_exception(at)
    assert any("not a readable HDF5 store" in e.value for e in at.error)


# ---------------------------------------------------------------------------------- Recordings
def test_recordings_statistics_follow_the_window(small_store):
    at = page_app("recordings", small_store)
    at.run()
    no_exception(at)
    assert at.selectbox(key="recording_select{}".format("")).value == "field_run"
    assert at.multiselect(key="recordings_channels").value == ["X", "Y", "Z"]
    rms_z = next(m for m in at.metric if m.label == "RMS Z")
    # Z = 1.5 sin(2π 2t) + 0.4 sin(2π 7.5t) + noise: RMS = sqrt(1.5²/2 + 0.4²/2) = 1.0977
    assert float(rms_z.value.split()[0]) == pytest.approx(np.sqrt((1.5**2 + 0.4**2) / 2), rel=2e-3)
    stats = at.dataframe[-1].value
    assert stats.loc["Z", "n"] == 4000
    # Narrow the window to 2.0-2.25 s (half a period of 2 Hz plus change): n and the statistics follow.
    at.slider(key="recordings_window::field_run").set_value((2.0, 2.25)).run()
    no_exception(at)
    stats = at.dataframe[-1].value
    assert stats.loc["Z", "n"] == 50
    from dashboard_helpers import FS, Z_SINES

    t = 2.0 + np.arange(50) / FS
    z = sum(a * np.sin(2 * np.pi * f * t) for a, f in Z_SINES)
    assert stats.loc["Z", "max"] == pytest.approx(z.max(), abs=0.08)
    assert stats.loc["Z", "min"] == pytest.approx(z.min(), abs=0.08)
    assert "2.000–2.250 s" in at.subheader[-1].value


def test_recordings_without_a_store_says_how_to_open_one():
    at = page_app("recordings", None)
    at.run()
    no_exception(at)
    assert any("No store open" in i.value for i in at.info)


# ---------------------------------------------------------------------------------- Spectra
def test_spectra_page_draws_every_spectrum_with_the_peaks_where_they_are(small_store):
    at = page_app("spectra", small_store)
    at.run()
    no_exception(at)
    assert at.selectbox(key="channel_select").value == "Z"
    assert at.selectbox(key="spectra_window").value == "hann"
    assert at.number_input(key="spectra_resolution").value == 0.5
    assert at.slider(key="spectra_overlap").value == 0.5
    assert at.slider(key="spectra_confidence").value == 0.95
    assert len(at.get("plotly_chart")) == 5  # PSD, FFT, spectrogram, band RMS, 1/3 octave
    psd = figure_json(at, 0)
    trace = next(tr for tr in psd["data"] if tr.get("name") == "PSD")
    f_peak = values(trace["x"])[int(np.argmax(values(trace["y"])))]
    assert f_peak == pytest.approx(2.0, abs=0.5)
    fft = figure_json(at, 1)["data"][0]
    assert values(fft["y"]).max() == pytest.approx(1.5, rel=0.05)  # coherent-gain corrected amplitude of the 2 Hz sine
    bands = at.dataframe[0].value
    # 7.5 Hz sine of 0.4 alone in 5-10 Hz; the 2 Hz sine sits on the 2 Hz edge, split between two bands.
    assert bands.loc["5-10 Hz", "rms"] == pytest.approx(0.4 / np.sqrt(2), rel=0.03)
    low = np.hypot(bands.loc["0.5-2 Hz", "rms"], bands.loc["2-5 Hz", "rms"])
    assert low == pytest.approx(1.5 / np.sqrt(2), rel=0.03)


def test_spectra_bad_band_text_is_an_error_message(small_store):
    at = page_app("spectra", small_store)
    at.run()
    at.text_input(key="spectra_bands").input("2-5, nonsense").run()
    no_exception(at)
    assert any("nonsense" in e.value for e in at.error)
    at.number_input(key="spectra_resolution").set_value(40.0).run()  # 5 samples per segment: too coarse
    no_exception(at)
    assert any("samples per segment" in e.value for e in at.error)


# ---------------------------------------------------------------------------------- Model vs measurement
def test_model_page_simulates_and_compares(small_store):
    at = page_app("model", small_store)
    at.run()
    no_exception(at)
    assert at.radio(key="model_excitation").value == "road"
    assert at.selectbox(key="model_road_class").value == "D"
    at.number_input(key="model_duration").set_value(10.0)
    at.number_input(key="model_fs").set_value(100.0)
    at.button(key="model_run").click().run()
    no_exception(at)
    assert not at.error, [e.value for e in at.error]
    rms = at.dataframe[1].value  # modes table first, then the simulated RMS row
    assert list(rms.columns[:3]) == ["x1", "alpha", "beta"]
    assert (rms.iloc[0] > 0).all()
    table6 = at.dataframe[2].value
    assert list(table6.index) == ["peak-to-peak", "max", "min", "RMS"]
    assert list(table6.columns) == ["measured", "simulated", "difference"]
    # The measured column is the recording's Z over the common 10 s at 100 Hz (resampled from 200 Hz).
    assert table6.loc["RMS", "measured"] == pytest.approx(np.sqrt((1.5**2 + 0.4**2) / 2), rel=0.01)
    assert table6.loc["RMS", "difference"] == pytest.approx(
        abs(table6.loc["RMS", "measured"] - table6.loc["RMS", "simulated"]))
    error = next(m for m in at.metric if m.label == "RMS error")
    expected = 100 * table6.loc["RMS", "difference"] / table6.loc["RMS", "measured"]
    assert float(error.value.split()[0]) == pytest.approx(expected, abs=0.01)
    assert len(at.get("plotly_chart")) == 3  # overlay, PSDs, per-band ratio
    ratio = at.dataframe[3].value
    assert {"measured_rms", "simulated_rms", "rms_ratio"} <= set(ratio.columns)


def test_model_page_bad_model_file_is_an_error(small_store, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[model]\nname = 3\n[[bodies]]\nname='x'\n")
    at = page_app("model", small_store)
    at.run()
    at.text_input(key="model_path").input(str(bad)).run()
    no_exception(at)
    assert at.error and str(bad) in at.error[0].value
    at.text_input(key="model_path").input(str(tmp_path / "none.toml")).run()
    no_exception(at)
    assert any("no such model file" in e.value for e in at.error)
