"""``harvib comfort``: JSON keys, the numbers of the toolkit, flags named in errors."""

import json
import math

import numpy as np
import pytest

from harvib.cli.main import main
from ingest import Channel, Recording, Store
from toolkit.comfort import comfort_metrics

FS = 500.0


@pytest.fixture(scope="module")
def seat_store(tmp_path_factory):
    rng = np.random.default_rng(3)
    n = int(90 * FS)
    t = np.arange(n) / FS
    data = {"X": 0.2 * rng.standard_normal(n), "Y": 0.15 * rng.standard_normal(n),
            "Z": 0.8 * np.sin(2 * np.pi * 4.0 * t) + 0.1 * rng.standard_normal(n) + 9.81}  # fmt: skip
    chans = tuple(
        Channel(name=f"seat {a}", unit="m/s²", axis=a, description="", data=d) for a, d in data.items()
    )
    rec = Recording(fs=FS, start_time=None, raw_header="", source_path="seat.csv", sha256="1" * 64,
                    source_format="csv", channels=chans)  # fmt: skip
    path = tmp_path_factory.mktemp("comfort") / "seat.h5"
    Store(path).write_recording(rec, "seat")
    return path, data


def test_comfort_json_matches_the_toolkit(capsys, seat_store):
    path, data = seat_store
    assert main(["comfort", str(path), "seat", "--posture", "standing", "--duration-h", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["axes"]) == {"X", "Y", "Z"}
    for axis in out["axes"].values():
        assert {"aw", "crest", "mtvv", "vdv"} <= set(axis)
    ref = comfort_metrics(data, FS, posture="standing", exposure_h=4.0)
    assert out["av"] == pytest.approx(ref.av_m_s2, rel=1e-12)
    assert out["a8"] == pytest.approx(ref.a8_m_s2, rel=1e-12)
    assert out["axes"]["Z"]["aw"] == pytest.approx(ref.axes["Z"].aw_m_s2, rel=1e-12)
    # the 4 Hz tone dominates z: a_w ≈ 0.8/sqrt(2) * 0.967 (Table 3 at 4 Hz), gravity removed
    assert out["axes"]["Z"]["aw"] == pytest.approx(
        math.hypot(0.8 / math.sqrt(2) * 0.967, 0.1 * 0.6), rel=0.05
    )
    assert out["units"]["vdv"] == "m/s^1.75" and out["posture"] == "standing"


def test_comfort_window_and_axes_option(capsys, seat_store):
    path, data = seat_store
    assert (
        main(["comfort", str(path), "seat", "--axes", "Z=seat Z", "--start", "10", "--end", "70", "--json"])
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert list(out["axes"]) == ["Z"] and out["duration_s"] == pytest.approx(60.0)
    assert any("only Z measured" in w for w in out["warnings"])
    assert main(["comfort", str(path), "seat"]) == 0
    assert "A(8)" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "message"), [
    (["--axes", "Q=seat X"], "--axes"),
    (["--duration-h", "-1"], "--duration-h"),
    (["--axes", "Z=nope"], "nope"),
])  # fmt: skip
def test_comfort_bad_input_exits_2(capsys, seat_store, argv, message):
    path, _ = seat_store
    assert main(["comfort", str(path), "seat", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_a_frame_point_is_not_a_seat_unless_declared(capsys, tmp_path):
    """Channels that name no seat: every line says 'not a seat' and 'health' appears only with --seat."""
    z = 2.0 * np.sin(2 * np.pi * 6.3 * np.arange(int(30 * FS)) / FS)  # a_w = 1.05 * 1.41 m/s²
    rec = Recording(fs=FS, start_time=None, raw_header="", source_path="frame.csv", sha256="2" * 64, source_format="csv",
                    channels=(Channel(name="frame Z", unit="m/s²", axis="Z", description="", data=z),))  # fmt: skip
    path = tmp_path / "frame.h5"
    Store(path).write_recording(rec, "frame")
    assert main(["comfort", str(path), "frame"]) == 0
    text = capsys.readouterr().out
    assert "not a seat" in text and "health" not in text.lower() and "caution zone" not in text
    assert main(["comfort", str(path), "frame", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["location"] == "not a seat" and out["health_zone"] is None and "not a seat" in out["a8_status"]
    assert main(["comfort", str(path), "frame", "--seat", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["location"] == "seat" and out["health_zone"]["B.1"]["upper"] == pytest.approx(0.87)
    assert out["health_zone"]["B.2"]["status"].startswith("above")


def test_seat_named_channels_get_the_health_zone(capsys, seat_store):
    path, _ = seat_store
    assert main(["comfort", str(path), "seat", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["seat"] is True and set(out["health_zone"]) >= {"B.1", "B.2", "axis", "aw"}


def test_the_header_reads_as_english_and_seat_over_a_frame_point_is_flagged(capsys, tmp_path):
    """'at a point that is not a seat' (it printed 'at a not a seat point'); --seat on a recording whose
    metadata point is the frame is allowed but warned about."""
    z = np.sin(2 * np.pi * 6.3 * np.arange(int(20 * FS)) / FS)
    rec = Recording(fs=FS, start_time=None, raw_header="", source_path="f.csv", sha256="4" * 64, source_format="csv",
                    channels=(Channel(name="Z", unit="m/s²", axis="Z", description="", data=z),))  # fmt: skip
    path = tmp_path / "f.h5"
    store = Store(path)
    store.write_recording(rec, "f")
    assert main(["meta", str(path), "f", "--set", "point=frame:3.5:0"]) == 0
    capsys.readouterr()
    assert main(["comfort", str(path), "f"]) == 0
    text = capsys.readouterr().out
    assert "at a point that is not a seat," in text.splitlines()[0] and "not a seat point" not in text
    assert "start-up" not in text  # the weighting starts settled (docs/iso2631.md), no caveat about it
    assert main(["comfort", str(path), "f", "--seat", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["where"] == "at a seat" and any("frame:3.5:0" in w and "--seat" in w for w in out["warnings"])
