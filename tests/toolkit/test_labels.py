"""toolkit.labels: headers in words with units."""

import pandas as pd

from toolkit.labels import header, labelled


def test_headers_say_quantity_and_unit():
    assert header("lower_hz") == "lower edge (Hz)"
    assert header("measured_rms", "m/s²") == "measured RMS (m/s²)"
    assert header("psd", "g") == "PSD ((g)²/Hz)"
    assert header("rms", None) == "RMS"  # the unit column of the table says it
    assert header("not_a_known_column", "m") == "not_a_known_column"


def test_labelled_renames_columns_and_index_keeps_data_and_attrs():
    frame = pd.DataFrame({"lower_hz": [1.0], "rms": [2.0]}, index=pd.Index(["1-2 Hz"], name="band"))
    frame.attrs["resolution_hz"] = 0.5
    out = labelled(frame, "m/s²")
    assert list(out.columns) == ["lower edge (Hz)", "RMS (m/s²)"]
    assert out.index.name == "band" and out.attrs == {"resolution_hz": 0.5}
    assert out.iloc[0, 1] == 2.0 and list(frame.columns) == ["lower_hz", "rms"]
