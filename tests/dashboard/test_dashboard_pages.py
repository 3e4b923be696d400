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
    at = AppTest.from_string(
        f"from dashboard.app import main\nmain(page={page!r})", default_timeout=TIMEOUT_S
    )
    if store is not None:
        at.session_state["store_path"] = store
    return at


def no_exception(at: AppTest) -> None:
    assert not at.exception, [e.value for e in at.exception]


def txt(element) -> str:
    """The text a message element shows: its Markdown body with the backslash escapes of names removed."""
    import re

    return re.sub(r"\\(.)", r"\1", element.value)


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
    assert any("no such store" in txt(e) for e in at.error)
    not_a_store = tmp_path / "notes.h5"
    not_a_store.write_text("not hdf5")
    at.sidebar.text_input(key="store_path").input(str(not_a_store)).run()
    no_exception(at)
    assert any("not a readable HDF5 store" in txt(e) for e in at.error)


def test_uploads_are_ingested_and_a_bad_upload_is_an_error(tmp_path):
    from dashboard_helpers import write_export

    good = tmp_path / "run_a.txt"
    write_export(good, duration_s=3.0)
    at = AppTest.from_file(APP, default_timeout=TIMEOUT_S)
    at.run()
    assert any("No store open" in txt(i) for i in at.info)
    at.sidebar.file_uploader(key="upload_exports").set_value(
        [
            ("run_a.txt", good.read_bytes(), "text/plain"),
            ("broken.txt", b"Fs: lots\nnot numbers at all\n", "text/plain"),
        ]
    )
    at.run()
    at.sidebar.button(key="ingest_uploads").click().run()
    no_exception(at)
    store = at.sidebar.text_input(key="store_path").value
    assert store.endswith("uploads.h5")  # no store was open: a temporary one was made and opened
    assert any("stored as 'run_a'" in txt(s) for s in at.sidebar.success)
    assert any("broken.txt" in txt(e) for e in at.sidebar.error)
    assert at.dataframe[0].value.index.tolist() == ["run_a"]
    assert at.dataframe[0].value.loc["run_a", "samples"] == 600


def test_upload_into_a_file_that_is_not_a_store_is_an_error_message(tmp_path):
    from dashboard_helpers import write_export

    good = tmp_path / "run_a.txt"
    write_export(good, duration_s=3.0)
    target = tmp_path / "notes.h5"
    target.write_text("not hdf5")
    at = AppTest.from_file(APP, default_timeout=TIMEOUT_S)
    at.session_state["store_path"] = str(target)
    at.run()
    at.sidebar.file_uploader(key="upload_exports").set_value([("run_a.txt", good.read_bytes(), "text/plain")])
    at.run()
    at.sidebar.button(key="ingest_uploads").click().run()
    no_exception(at)
    assert any(f"{target}: not a readable HDF5 store" in txt(e) for e in at.sidebar.error)


# ---------------------------------------------------------------------------------- Recordings
def _stats_frame(at):
    """The Recordings page's statistics table (the History table below it is a dataframe too)."""
    return next(d.value for d in at.dataframe if "samples (-)" in d.value.columns)


def test_recordings_statistics_follow_the_window(small_store):
    at = page_app("recordings", small_store)
    at.run()
    no_exception(at)
    assert at.selectbox(key="recording_select{}".format("")).value == "field_run"
    assert at.multiselect(key="recordings_channels").value == ["X", "Y", "Z"]
    rms_z = next(m for m in at.metric if m.label == "RMS Z")
    # Z = 1.5 sin(2π 2t) + 0.4 sin(2π 7.5t) + noise: RMS = sqrt(1.5²/2 + 0.4²/2) = 1.0977
    assert float(rms_z.value.split()[0]) == pytest.approx(np.sqrt((1.5**2 + 0.4**2) / 2), rel=2e-3)
    stats = _stats_frame(at)
    assert stats.loc["Z", "samples (-)"] == 4000
    assert stats.loc["Z", "unit"] == "m/s²"  # headers in words, units in their own column and in the headers
    # Narrow the window to 2.0-2.25 s (half a period of 2 Hz plus change): n and the statistics follow.
    at.slider(key="recordings_window::field_run").set_value((2.0, 2.25)).run()
    no_exception(at)
    stats = _stats_frame(at)
    assert stats.loc["Z", "samples (-)"] == 50
    from dashboard_helpers import FS, Z_SINES

    t = 2.0 + np.arange(50) / FS
    z = sum(a * np.sin(2 * np.pi * f * t) for a, f in Z_SINES)
    assert stats.loc["Z", "maximum (m/s²)"] == pytest.approx(z.max(), abs=0.08)
    assert stats.loc["Z", "minimum (m/s²)"] == pytest.approx(z.min(), abs=0.08)
    assert "2.00–2.25 s" in at.subheader[-1].value  # the slider's 0.01 s grid, as the slider shows it


def test_recordings_without_a_store_says_how_to_open_one():
    at = page_app("recordings", None)
    at.run()
    no_exception(at)
    assert any("No store open" in txt(i) for i in at.info)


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
    assert len(at.get("plotly_chart")) == 1  # one view at a time: the Welch PSD first
    psd = figure_json(at, 0)
    trace = next(tr for tr in psd["data"] if tr.get("name") == "PSD")
    f_peak = values(trace["x"])[int(np.argmax(values(trace["y"])))]
    assert f_peak == pytest.approx(2.0, abs=0.5)
    peaks = at.dataframe[0].value  # one row per peak: the two sines, not neighbouring bins of the 2 Hz one
    assert list(peaks.columns) == ["frequency (Hz)", "PSD ((m/s²)²/Hz)"]
    assert peaks["frequency (Hz)"].iloc[0] == pytest.approx(2.0, abs=0.5)
    assert peaks["frequency (Hz)"].iloc[1] == pytest.approx(7.5, abs=0.5)
    at.radio(key="spectra_view").set_value("FFT amplitude").run()
    no_exception(at)
    fft = figure_json(at, 0)["data"][0]
    assert values(fft["y"]).max() == pytest.approx(
        1.5, rel=0.05
    )  # coherent-gain corrected amplitude of the 2 Hz sine
    at.radio(key="spectra_view").set_value("Spectrogram").run()
    no_exception(at)
    assert figure_json(at, 0)["data"][0]["type"] == "heatmap"
    at.radio(key="spectra_view").set_value("Band RMS").run()
    no_exception(at)
    assert len(at.get("plotly_chart")) == 2  # band RMS, 1/3 octave
    third_fig = figure_json(at, 1)
    assert third_fig["layout"]["xaxis"]["type"] == "log"  # bands on a log frequency axis, centres labelled
    assert "2.5" in third_fig["layout"]["xaxis"]["ticktext"]
    bands = at.dataframe[0].value
    # 7.5 Hz sine of 0.4 alone in 5-10 Hz; the 2 Hz sine sits on the 2 Hz edge, split between two bands.
    assert bands.loc["5-10 Hz", "RMS (m/s²)"] == pytest.approx(0.4 / np.sqrt(2), rel=0.03)
    low = np.hypot(bands.loc["0.5-2 Hz", "RMS (m/s²)"], bands.loc["2-5 Hz", "RMS (m/s²)"])
    assert low == pytest.approx(1.5 / np.sqrt(2), rel=0.03)
    assert list(bands.columns) == ["lower edge (Hz)", "upper edge (Hz)", "RMS (m/s²)"]


def test_spectra_bad_band_text_is_an_error_message(small_store):
    at = page_app("spectra", small_store)
    at.run()
    at.radio(key="spectra_view").set_value("Band RMS").run()
    at.text_input(key="spectra_bands").input("2-5, nonsense").run()
    no_exception(at)
    assert any("nonsense" in txt(e) for e in at.error)
    at.radio(key="spectra_view").set_value("Welch PSD").run()
    at.number_input(key="spectra_resolution").set_value(40.0).run()  # 5 samples per segment: too coarse
    no_exception(at)
    assert any("samples per segment" in txt(e) for e in at.error)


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
    assert not at.error, [txt(e) for e in at.error]
    # no point stored and none typed: no comparison, and the page says how to set it (no silent frame (0, 0))
    assert at.number_input(key="model_long").value is None and len(at.dataframe) == 2
    assert any("harvib meta STORE REC --set point=frame:3.5:0" in txt(w) for w in at.warning)
    at.number_input(key="model_long").set_value(0.0)
    at.number_input(key="model_lat").set_value(0.0).run()
    no_exception(at)
    rms = at.dataframe[1].value  # modes table first, then the simulated RMS row
    assert list(rms.index[:3]) == ["x1", "alpha", "beta"]  # one row per DOF, with its unit
    assert list(rms["unit"][:3]) == ["m/s²", "rad/s²", "rad/s²"]
    assert (rms["RMS acceleration"] > 0).all()
    table6 = at.dataframe[2].value
    assert list(table6.index) == ["peak-to-peak", "max", "min", "RMS"]
    assert list(table6.columns) == ["measured (m/s²)", "simulated (m/s²)", "difference (m/s²)"]
    table6.columns = ["measured", "simulated", "difference"]
    # The measured column is the recording's Z over the common 10 s at 100 Hz (resampled from 200 Hz).
    assert table6.loc["RMS", "measured"] == pytest.approx(np.sqrt((1.5**2 + 0.4**2) / 2), rel=0.01)
    assert table6.loc["RMS", "difference"] == pytest.approx(
        abs(table6.loc["RMS", "measured"] - table6.loc["RMS", "simulated"])
    )
    error = next(m for m in at.metric if m.label == "RMS error")
    expected = 100 * table6.loc["RMS", "difference"] / table6.loc["RMS", "measured"]
    assert float(error.value.split()[0]) == pytest.approx(expected, abs=0.01)
    assert len(at.get("plotly_chart")) == 3  # overlay, PSDs, per-band ratio
    # the verdict is toolkit.validation's (same criteria as harvib compare and the report)
    from toolkit.validation import ValidationSpec

    criteria = at.dataframe[3].value
    assert list(criteria.columns) == ["criterion", "value", "threshold", "result"]
    assert criteria.iloc[0]["criterion"] == "RMS error"
    assert criteria.iloc[0]["threshold"] == f"<= {ValidationSpec().rms_error_max_percent:g} %"
    banner = [m.value for m in (*at.success, *at.warning) if m.value.startswith("Model validation:")]
    failed = criteria[criteria["result"] == "FAIL"]["criterion"].tolist()
    assert banner == [
        f"Model validation: {'FAIL: ' + '; '.join(failed) if failed else f'PASS ({len(criteria)} criteria carried information)'}"
    ]
    ratio = at.dataframe[4].value
    assert {"measured RMS (m/s²)", "simulated RMS (m/s²)", "RMS ratio simulated / measured (-)"} <= set(
        ratio.columns
    )


def test_model_page_compares_a_channel_in_g_in_si_and_refuses_a_velocity(tmp_path):
    import ingest
    from ingest.metadata import RunMetadata
    from ingest.recording import Channel, Recording

    fs, n = 200.0, 2000
    z_si = 1.5 * np.sin(2 * np.pi * 2.0 * np.arange(n) / fs)
    channels = (
        Channel(name="Z", unit="g", axis="Z", description="", data=z_si / 9.80665),
        Channel(name="V", unit="m/s", axis="", description="", data=z_si),
    )
    rec = Recording(
        fs=fs,
        start_time=None,
        raw_header="",
        source_path="g.csv",
        sha256="1" * 64,
        source_format="csv",
        channels=channels,
    )
    store = tmp_path / "g.h5"
    ingest.Store(store).write_recording(rec, name="in_g", metadata=RunMetadata(point="frame:0:0"))
    at = page_app("model", str(store))
    at.run()
    assert at.number_input(key="model_long").value == 0.0  # the stored point
    at.number_input(key="model_duration").set_value(10.0)
    at.number_input(key="model_fs").set_value(100.0)
    at.button(key="model_run").click().run()
    no_exception(at)
    assert not at.error, [txt(e) for e in at.error]
    table6 = at.dataframe[2].value
    assert table6.loc["RMS", "measured (m/s²)"] == pytest.approx(1.5 / np.sqrt(2), rel=0.01)  # m/s², not g
    assert any("× 9.80665" in c.value for c in at.caption)
    at.selectbox(key="model_channel").set_value("V").run()
    no_exception(at)
    assert any("not an acceleration" in txt(e) for e in at.error)


def test_model_page_bad_model_file_is_an_error(small_store, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[model]\nname = 3\n[[bodies]]\nname='x'\n")
    at = page_app("model", small_store)
    at.run()
    at.text_input(key="model_path").input(str(bad)).run()
    no_exception(at)
    assert at.error and str(bad) in txt(at.error[0])
    at.text_input(key="model_path").input(str(tmp_path / "none.toml")).run()
    no_exception(at)
    assert any("no such model file" in txt(e) for e in at.error)


# ---------------------------------------------------------------------------------- Excitation fitting
def test_excitation_page_finds_the_two_sines_and_saves_a_source(small_store, tmp_path):
    at = page_app("excitation", small_store)
    at.run()
    no_exception(at)
    assert any("Fit sines" in txt(i) for i in at.info)
    at.button(key="excitation_run").click().run()
    no_exception(at)
    assert not at.error, [txt(e) for e in at.error]
    table = at.dataframe[0].value
    assert len(table) == 2
    assert table["frequency (Hz)"].tolist() == pytest.approx([2.0, 7.5], abs=1e-3)
    assert table["amplitude (m/s²)"].tolist() == pytest.approx([1.5, 0.4], rel=0.01)
    assert table["resolvable"].all()
    assert (table["amplitude standard error (m/s²)"] < 0.01).all()
    fig = figure_json(at)
    assert [tr["name"] for tr in fig["data"]] == ["data", "fit", "residual"]
    residual = values(fig["data"][2]["y"])
    assert np.abs(residual).max() < 0.15  # only the 0.02 m/s² noise is left
    out = tmp_path / "with_fit.toml"
    at.text_input(key="excitation_out").input(str(out)).run()
    at.selectbox(key="excitation_body").set_value("frame")
    at.number_input(key="excitation_force_per_unit").set_value(2.0)
    at.button(key="excitation_save").click().run()
    no_exception(at)
    assert any(str(out) in txt(s) for s in at.success)
    from toolkit.model import load_model

    model = load_model(out)
    src = next(s for s in model.sources if s.name == "F_fit")
    assert src.body == "frame" and [round(term.frequency_hz, 2) for term in src.terms] == [2.0, 7.5]
    assert [term.amplitude for term in src.terms] == pytest.approx([3.0, 0.8], rel=0.01)  # x 2 N per m/s²


def test_excitation_bad_range_is_an_error(small_store):
    at = page_app("excitation", small_store)
    at.run()
    at.number_input(key="excitation_fmin").set_value(30.0)
    at.number_input(key="excitation_fmax").set_value(10.0)
    at.button(key="excitation_run").click().run()
    no_exception(at)
    assert any("fmin" in txt(e) for e in at.error)


# ---------------------------------------------------------------------------------- Optimisation
def _short_run(at: AppTest, n_calls: int = 6) -> None:
    at.number_input(key="opt_n_calls").set_value(n_calls)
    at.number_input(key="opt_n_init").set_value(3)
    at.number_input(key="opt_fs").set_value(100.0)


def test_optimisation_page_runs_a_short_bo(small_store):
    at = page_app("optimisation", small_store)
    at.run()
    no_exception(at)
    assert at.text_area(key="opt_space").value.splitlines() == [
        "k4=2000:4000",
        "c4=150:2000",
        "k6=15000:30000",
        "c6=1000:3500",
    ]
    assert at.text_input(key="opt_weights").value == "x1=0.46, x4=-0.16, x6=-0.38"
    _short_run(at)
    at.button(key="opt_run").click().run()
    no_exception(at)
    assert not at.error, [txt(e) for e in at.error]
    params = at.dataframe[0].value
    assert list(params.index) == ["k4", "c4", "k6", "c6"]
    assert ((params["best"] >= params["range low"]) & (params["best"] <= params["range high"])).all()
    assert list(params["unit"]) == ["N/m", "N·s/m", "N/m", "N·s/m"]  # a unit column per parameter
    history = at.dataframe[-1].value
    assert len(history) == 6
    best = next(m for m in at.metric if m.label == "Best objective J")
    assert float(best.value) == pytest.approx(history["objective"].min(), rel=1e-4)
    # J recomputed from the stored RMS columns with the weights: the page shows the API's objective.
    j = 0.46 * history["rms_x1"] - 0.16 * history["rms_x4"] - 0.38 * history["rms_x6"]
    assert np.allclose(j, history["objective"], rtol=1e-9)
    conv = next(
        f
        for f in (figure_json(at, i) for i in range(len(at.get("plotly_chart"))))
        if f["layout"].get("title", {}).get("text", "").startswith("Convergence")
    )
    assert len(values(conv["data"][0]["y"])) == 6
    titles = [figure_json(at, i)["layout"]["title"]["text"] for i in range(len(at.get("plotly_chart")))]
    assert any(t.startswith("Objective maps") for t in titles)
    assert any(t.startswith("Before / after") for t in titles)


def test_optimisation_stops_when_the_target_is_reached(small_store):
    at = page_app("optimisation", small_store)
    at.run()
    _short_run(at, n_calls=20)
    at.number_input(key="opt_target").set_value(1e9)  # any J reaches it: stop after the first evaluation
    at.button(key="opt_run").click().run()
    no_exception(at)
    assert len(at.dataframe[-1].value) == 1
    assert "stopped early" in at.subheader[0].value


def test_optimisation_bad_settings_are_errors(small_store):
    at = page_app("optimisation", small_store)
    at.run()
    at.text_area(key="opt_space").input("k4=4000:2000")
    at.button(key="opt_run").click().run()
    no_exception(at)
    assert any("k4" in txt(e) and "low < high" in txt(e) for e in at.error)
    at.text_area(key="opt_space").input("k4=2000:4000")
    at.text_input(key="opt_weights").input("x1=0.46, nonsense")
    at.button(key="opt_run").click().run()
    no_exception(at)
    assert any("nonsense" in txt(e) for e in at.error)


# ---------------------------------------------------------------------------------- Report
def _simulation(duration_s: float = 20.0, fs: float = 200.0):
    from toolkit.excitation import RoadExcitation
    from toolkit.model import PAPER_MODEL_PATH, load_model
    from toolkit.simulate import simulate

    return simulate(
        load_model(PAPER_MODEL_PATH),
        RoadExcitation(road_class="D", speed_m_s=0.58),
        duration_s=duration_s,
        fs=fs,
        seed=0,
    )


def test_report_page_builds_a_pdf_with_the_current_simulation(small_store, tmp_path, monkeypatch):
    import tempfile

    from pypdf import PdfReader

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where the page's temporary files go
    at = page_app("report", small_store)
    at.session_state["model_simulation"] = _simulation()
    at.run()
    no_exception(at)
    assert at.selectbox(key="report_sim").value == "the simulation on the Model page"
    assert at.selectbox(key="report_opt").value == "none"
    assert at.selectbox(key="channel_select").value == "Z"
    at.button(key="report_build").click().run()  # the recording has no stored point and none is given
    assert any(
        "no measurement point" in txt(e) and "harvib meta " in txt(e) and " --set point=" in txt(e)
        for e in at.error
    )
    at.text_input(key="report_dof").input("x1")
    at.button(key="report_build").click().run()
    no_exception(at)
    assert not at.error, [txt(e) for e in at.error]
    pages = next(m for m in at.metric if m.label == "Pages")
    verdict = next(m for m in at.metric if m.label == "Verdict")
    assert int(pages.value) >= 2
    assert verdict.value in ("pass", "fail")
    fname, data, summary = at.session_state["report_pdf"]
    assert fname.endswith(".pdf") and data[:5] == b"%PDF-"
    assert len(PdfReader(__import__("io").BytesIO(data)).pages) == summary["pages"] == int(pages.value)
    assert any("Model validation" in s for s in summary["sections"])
    assert list(tmp_path.iterdir()) == []  # the saved simulation and the PDF file are removed (bytes kept)


def test_report_page_bad_dof_is_an_error(small_store):
    at = page_app("report", small_store)
    at.session_state["model_simulation"] = _simulation(duration_s=5.0)
    at.run()
    at.text_input(key="report_dof").input("frame:nonsense").run()
    at.button(key="report_build").click().run()
    no_exception(at)
    assert any("frame:nonsense" in txt(e) for e in at.error)


def test_a_box_drawn_on_the_plot_is_the_window():
    from dashboard.views.recordings import window_from_selection

    event = {"selection": {"box": [{"x": [12.5, 3.25], "y": [0, 1]}], "points": []}}
    assert window_from_selection(event, 20.0) == (3.25, 12.5)
    assert window_from_selection({"selection": {"box": [{"x": [-5, 50]}]}}, 20.0) == (0.0, 20.0)
    assert window_from_selection({"selection": {"box": []}}, 20.0) is None
    assert window_from_selection(None, 20.0) is None
    assert window_from_selection({"selection": {"box": [{"x": [30, 40]}]}}, 20.0) is None


def test_a_million_sample_record_is_drawn_as_an_envelope(tmp_path):
    import ingest
    from ingest.recording import Channel, Recording

    n = 1_000_000
    rng = np.random.default_rng(5)
    z = rng.standard_normal(n)
    z[654_321] = 25.0  # a shock that the plot must still show
    rec = Recording(
        fs=1000.0,
        start_time=None,
        raw_header="",
        source_path="long.csv",
        sha256="0" * 64,
        source_format="csv",
        channels=(Channel(name="Z", unit="m/s²", axis="Z", description="", data=z),),
    )
    store = tmp_path / "long.h5"
    ingest.Store(store).write_recording(rec, name="long")
    at = page_app("recordings", str(store))
    at.run()
    no_exception(at)
    trace = figure_json(at)["data"][0]
    y = values(trace["y"])
    assert y.size <= 4000 and y.max() == 25.0
    stats = _stats_frame(at)
    assert stats.loc["Z", "samples (-)"] == n and stats.loc["Z", "maximum (m/s²)"] == 25.0


def test_optimisation_interrupted_by_stop_keeps_its_evaluations(small_store):
    """Stop (any rerun during a run) leaves the partial result in the session: the page shows it."""
    from toolkit.model import PAPER_MODEL_PATH, load_model
    from toolkit.optimize import optimize

    partial = optimize(
        load_model(PAPER_MODEL_PATH), excitation="pulse", n_calls=3, n_initial_points=3, fs=100.0
    )
    at = page_app("optimisation", small_store)
    at.session_state["opt_partial"] = partial
    at.run()
    no_exception(at)
    assert any("Stopped early after 3 evaluation(s)" in txt(w) for w in at.warning)
    assert len(at.dataframe[-1].value) == 3
    assert "opt_partial" not in at.session_state
