"""AppTest of the Calibration page with several channels: a joint calibration (issue 23) shows one row per
recording and channel, and its k4 interval holds the truth the frame channel alone cannot pin."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from streamlit.testing.v1 import AppTest


def build_two_channel_store(d) -> str:
    """One 90 s recording at 100 Hz of the paper's model with k4 = 4176 N/m: Z1 at frame:3.5:0 (the recording's
    point), Z2 on the soil-cutting disc (point.Z2), 0.05 m/s^2 noise on each."""
    from ingest import Store
    from ingest.recording import Channel, Recording
    from toolkit.excitation import RoadExcitation
    from toolkit.model import PAPER_MODEL_PATH, load_model
    from toolkit.simulate import simulate

    truth = load_model(PAPER_MODEL_PATH).with_params({"k4": 4176.0})
    path = Path(d) / "s.h5"
    store = Store(path)
    rng = np.random.default_rng(5)
    sim = simulate(truth, RoadExcitation(road_class="D", speed_m_s=0.58), duration_s=90.0, fs=100.0, seed=3)
    chans = tuple(
        Channel(
            name=n,
            unit="m/s^2",
            axis="",
            description="",
            data=sim.point_acceleration(b, lon, 0.0) + 0.05 * rng.standard_normal(sim.t.size),
        )
        for n, b, lon in (("Z1", "frame", 3.5), ("Z2", "soil_cutting_disc", 0.0))
    )
    store.write_recording(
        Recording(
            fs=100.0,
            start_time=None,
            channels=chans,
            raw_header="",
            source_path="r.csv",
            sha256="0" * 64,
            source_format="csv",
        ),
        name="r0",
    )
    store.set_metadata("r0", point="frame:3.5:0", speed_m_s=0.58, **{"point.Z2": "soil_cutting_disc"})
    return str(path)


@pytest.fixture(scope="module")
def two_channel_store(tmp_path_factory):
    return build_two_channel_store(tmp_path_factory.mktemp("joint_store"))


def test_calibration_page_joint_two_channels(two_channel_store):
    at = AppTest.from_string("from dashboard.app import main\nmain(page='calibration')", default_timeout=240)
    at.session_state["store_path"] = two_channel_store
    at.run()
    pick = at.multiselect(key="cal_channels")
    assert pick.options == ["Z1", "Z2"] and pick.value == [
        "Z1"
    ]  # one channel (the first) until more are picked
    pick.set_value(["Z1", "Z2"])
    at.text_area(key="cal_ranges").input("k4=1000:8000:log")
    at.text_input(key="cal_band").input("0.5:20")
    at.button(key="cal_run").click().run()
    assert not at.exception, [e.value for e in at.exception]
    assert not at.error, [e.value for e in at.error]
    table = at.dataframe[0].value
    lo, hi = table.loc["k4", "95 % interval low"], table.loc["k4", "95 % interval high"]
    assert table.loc["k4", "identifiable"] == "yes" and hi - lo < 200.0
    assert abs(table.loc["k4", "estimate"] - 4176.0) < 3 * (hi - lo) / 3.92
    fits = at.dataframe[2].value
    # each channel judged at its own point (toolkit.calibrate_check.with_verdicts): no empty cell
    assert list(fits.index) == ["r0/Z1", "r0/Z2"]
    assert list(fits.loc["r0/Z1", ["verdict before", "verdict after"]]) == ["pass", "pass"]
    # the disc: the k4 fit clears its band-ratio failures; the PSD criterion still fails there, the 0.05 m/s^2
    # sensor noise of a 0.34 m/s^2 channel lying above the model's PSD (the verdict's model has no noise floor)
    before, after = (set(fits.loc["r0/Z2", f"fails {w}"].split("; ")) for w in ("before", "after"))
    assert list(fits.loc["r0/Z2", ["verdict before", "verdict after"]]) == ["fail", "fail"]
    assert after < before and any(f.startswith("band RMS ratio") for f in before - after)
    saved = at.session_state["cal_result"]
    assert [saved["after"][k]["validation"]["seed"] for k in fits.index] == [0, 0]  # one road per recording
    assert len(at.get("plotly_chart")) == 2  # one PSD figure per channel
    assert "at each channel's point" in " ".join(c.value for c in at.caption)
    # a joint result saved before the verdicts: '-' cells, and the caption says why
    for fit in (*saved["before"].values(), *saved["after"].values()):
        del fit["verdict"], fit["validation"]
    at.session_state["cal_result"] = saved
    at.run()
    fits = at.dataframe[2].value
    assert set(fits["verdict before"]) == set(fits["verdict after"]) == {"-"}
    assert "'-' in the verdict column: the result holds no verdict for this fit" in " ".join(
        c.value for c in at.caption
    )
