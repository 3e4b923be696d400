"""AppTest runs of the Comfort and FRF pages: the numbers are the toolkit's, bad input is a message."""

from __future__ import annotations

import numpy as np
import pytest
from test_dashboard_pages import figure_json, no_exception, page_app, values


def test_comfort_page_shows_the_toolkit_numbers(small_store):
    import ingest
    from toolkit.comfort import comfort_metrics

    at = page_app("comfort", small_store)
    at.run()
    no_exception(at)
    assert at.title[0].value.startswith("Comfort")
    rec = ingest.Store(small_store, create=False).read_recording("field_run")
    ref = comfort_metrics({a: rec.channel(a).data for a in "XYZ"}, rec.fs)
    metrics = {m.label: m.value for m in at.metric}
    assert metrics["a_v (vector sum)"] == f"{ref.av_m_s2:.3g} m/s²"
    assert metrics["A(8) for 8 h"] == f"{ref.a8_m_s2:.3g} m/s²"
    table = at.dataframe[0].value
    assert table.loc["Z", "a_w (m/s²)"] == pytest.approx(ref.axes["Z"].aw_m_s2, rel=1e-12)
    assert len(at.get("plotly_chart")) >= 2
    at.number_input(key="comfort_exposure").set_value(2.0).run()
    no_exception(at)
    assert {m.label for m in at.metric} >= {"A(8) for 2 h"}


def test_frf_page_draws_and_builds_the_mode_table(small_store):
    at = page_app("frf", small_store)
    at.run()
    no_exception(at)
    assert at.title[0].value == "FRF between channels"
    assert len(at.get("plotly_chart")) == 2  # the FRF and the stabilisation diagram
    assert not at.error, [e.value for e in at.error]
    assert any("stabilisation" in str(c.value).lower() or "Orders 1-" in str(c.value) for c in at.caption)
    assert len(at.dataframe) >= 2  # peaks and the model-mode table
    at.text_input(key="frf_points").input("nobody:1:0").run()
    no_exception(at)
    assert any("nobody" in e.value for e in at.error)
    at.number_input(key="frf_resolution").set_value(0.005).run()
    no_exception(at)
    assert any("at least 3 averages" in e.value for e in at.error)
    assert np.isfinite(at.number_input(key="frf_fmax").value)


def test_contributions_page_matches_the_toolkit_and_shows_the_design_change():
    from toolkit.contributions import source_contributions
    from toolkit.excitation import RoadExcitation
    from toolkit.model import PAPER_MODEL_PATH, load_model

    at = page_app("contributions", None)
    at.run()
    no_exception(at)
    assert at.title[0].value == "Source contributions"
    ref = source_contributions(load_model(PAPER_MODEL_PATH), ("frame", 3.5, 0.0), RoadExcitation(), fs=1000.0)
    assert at.dataframe[0].value.loc["road", "RMS (m/s²)"] == pytest.approx(ref.rms_m_s2()["road"], rel=1e-12)
    assert len(at.get("plotly_chart")) == 1
    at.text_input(key="contrib_after").input("k4=3949").run()
    no_exception(at)
    assert len(at.dataframe) == 2 and "total" in at.dataframe[1].value.index
    at.text_input(key="contrib_after").input("k4=lots").run()
    assert any("lots" in e.value and "expected NAME" in e.value for e in at.error)


def test_comfort_page_names_a_frame_point_and_gives_the_zone_only_for_a_seat(small_store):
    import ingest

    at = page_app("comfort", small_store)
    at.run()
    rec = ingest.Store(small_store, create=False).read_recording("field_run")
    texts = " ".join(m.value for m in at.markdown)
    if not all("seat" in (rec.channel(a).name + rec.channel(a).description).lower() for a in "XYZ"):
        assert "not a seat" in texts and "health" not in texts.lower()
        assert len(at.dataframe) == 1
    at.checkbox(key="comfort_seat").check().run()
    no_exception(at)
    texts = " ".join(m.value for m in at.markdown)
    assert "Annex B health guidance" in texts and len(at.dataframe) == 2
    zone = next(d.value for d in at.dataframe if "lower (m/s²)" in d.value.columns)
    assert zone.loc["eq. B.1", "lower (m/s²)"] == 0.43 and zone.loc["eq. B.2", "upper (m/s²)"] == 0.9


@pytest.fixture(scope="module")
def road_input_store(tmp_path_factory) -> str:
    """A simulated run with its road (input) and the vertical acceleration at three frame points (outputs),
    200 s at 200 Hz, road only: what a shaker-free road-input test would record."""
    from ingest import Channel, Recording, Store
    from toolkit.excitation import RoadExcitation
    from toolkit.model import PAPER_MODEL_PATH, load_model
    from toolkit.simulate import simulate

    sim = simulate(load_model(PAPER_MODEL_PATH), RoadExcitation(), duration_s=200.0, fs=200.0, seed=3,
                   internal_sources=False)  # fmt: skip
    points = {"f1": ("frame", 3.5, 0.0), "f2": ("frame", 0.6, -1.0), "f3": ("frame", 0.6, 1.0)}
    chans = [Channel(name="q", unit="m", axis="", description="road", data=sim.road["left_track"].to_numpy())]
    chans += [Channel(name=n, unit="m/s²", axis="Z", description="", data=np.asarray(sim.point_acceleration(*p)))
              for n, p in points.items()]  # fmt: skip
    rec = Recording(fs=200.0, start_time=None, raw_header="", source_path="road.csv", sha256="5" * 64,
                    source_format="csv", channels=tuple(chans))  # fmt: skip
    path = tmp_path_factory.mktemp("road_input") / "road.h5"
    Store(path).write_recording(rec, "road_run")
    return str(path)


def test_frf_page_identifies_the_flexible_modes_of_a_road_input_run(road_input_store):
    """Road in, three frame points out: the page's mode table holds model modes 7-9 within 2 % and MAC > 0.9,
    each model mode once; its stabilisation diagram marks them."""
    at = page_app("frf", road_input_store)
    at.run()
    at.selectbox(key="frf_input").set_value("q").run()
    at.multiselect(key="frf_outputs").set_value(["f1", "f2", "f3"]).run()
    at.number_input(key="frf_resolution").set_value(0.05).run()
    at.number_input(key="frf_fmax").set_value(12.0).run()
    at.text_input(key="frf_points").input("frame:3.5:0;frame:0.6:-1;frame:0.6:1").run()
    no_exception(at)
    assert not at.error, [e.value for e in at.error]
    table = next(d.value for d in at.dataframe if "model mode" in d.value.columns)
    paired = table["model mode"].dropna()
    assert paired.is_unique, table
    for mode, fn in ((7, 3.185), (8, 3.768), (9, 6.073)):
        row = table[table["model mode"] == mode]
        assert len(row) == 1, table
        assert row["measured natural frequency (Hz)"].iloc[0] == pytest.approx(fn, rel=0.02)
        assert row["MAC (-)"].iloc[0] > 0.9
    stab = at.get("plotly_chart")[1]
    assert "Stabilisation" in stab.proto.spec


def test_the_comfort_pages_running_rms_figure_draws_the_evaluations_numbers(small_store):
    """The running-RMS curve is the toolkit's (one evaluation, ``keep_running``): its peak and the MTVV marker
    are the MTVV of the page's table, and equal the running RMS computed here from the weighted record."""
    import ingest
    from toolkit.comfort import running_rms
    from toolkit.weighting import apply_weighting

    at = page_app("comfort", small_store)
    at.run()
    no_exception(at)
    table = at.dataframe[0].value
    fig = figure_json(at, 1)
    assert "Running RMS" in fig["layout"]["title"]["text"]
    rec = ingest.Store(small_store, create=False).read_recording("field_run")
    for axis, weighting in (("X", "Wd"), ("Y", "Wd"), ("Z", "Wk")):
        (curve,) = [t for t in fig["data"] if t["name"] == f"{axis} running RMS"]
        (marker,) = [t for t in fig["data"] if t["name"].startswith(f"{axis} MTVV")]
        mtvv = table.loc[axis, "MTVV (m/s²)"]
        assert values(marker["y"])[0] == mtvv and values(curve["y"]).max() == mtvv
        ref = running_rms(apply_weighting(rec.channel(axis).data, rec.fs, weighting), rec.fs, 1.0)
        assert mtvv == pytest.approx(ref.max(), rel=1e-12)
        assert values(marker["x"])[0] == pytest.approx(np.argmax(ref) / rec.fs, abs=1e-9)
