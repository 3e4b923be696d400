"""``harvib frf``: the toolkit's numbers in JSON, --other-recording, the model-mode table, flag errors."""

import json
import re

import numpy as np
import pytest

from harvib.cli.main import main
from ingest import Channel, Recording, Store
from toolkit.excitation import RoadExcitation
from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.simulate import simulate
from toolkit.transfer import frf

FS = 200.0
POINTS = [("frame", 3.5, 0.0), ("frame", 0.6, -1.0)]


def _rec(channels, name):
    return Recording(fs=FS, start_time=None, raw_header="", source_path=f"{name}.csv", sha256=name[0] * 64,
                     source_format="csv", channels=channels)  # fmt: skip


@pytest.fixture(scope="module")
def frf_store(tmp_path_factory):
    sim = simulate(load_model(PAPER_MODEL_PATH), RoadExcitation(), duration_s=200.0, fs=FS, seed=5,
                   internal_sources=False)  # fmt: skip
    q = sim.road["left_track"].to_numpy()
    outs = [sim.point_acceleration(*p) for p in POINTS]
    path = tmp_path_factory.mktemp("frf") / "frf.h5"
    store = Store(path)
    store.write_recording(_rec((Channel(name="hub", unit="m", axis="", description="", data=q),
                                Channel(name="front", unit="m/s²", axis="Z", description="", data=outs[0]),
                                Channel(name="rear", unit="m/s²", axis="", description="", data=outs[1])), "run"),
                          "run")  # fmt: skip
    store.write_recording(_rec((Channel(name="front", unit="m/s²", axis="Z", description="", data=outs[0][:-100]),),
                               "other"), "other")  # fmt: skip
    return path, q, outs


def test_frf_json_is_the_toolkit_frf(capsys, frf_store):
    path, q, outs = frf_store
    assert (
        main(
            ["frf", str(path), "run", "--input", "hub", "--output", "front", "--resolution", "0.1", "--json"]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    ref = frf(q, outs[0], FS, resolution_hz=0.1)
    got = out["outputs"]["front"]
    assert np.allclose(got["h1_mag"], np.abs(ref.h1), rtol=1e-12)
    assert got["unit"] == "(m/s²)/(m)" and got["peaks"]


def test_frf_other_recording_and_mode_table(capsys, frf_store):
    path, _, _ = frf_store
    assert main(["frf", str(path), "run", "--input", "hub", "--output", "front", "--other-recording", "other",
                 "--json"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert any("first samples both hold" in w for w in out["warnings"])
    argv = ["frf", str(path), "run", "--input", "hub", "--output", "front,rear", "--resolution", "0.1", "--fmax", "20",
            "--model", str(PAPER_MODEL_PATH), "--points", "frame:3.5:0;frame:0.6:-1"]  # fmt: skip
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    heave = [row for row in out["mode_table"] if row["model_dominant_dof"] == "x1"]
    assert len(heave) == 1 and heave[0]["mac"] > 0.9
    assert heave[0]["measured_frequency_hz"] == pytest.approx(6.073, rel=0.02)
    assert {"order", "frequency_hz", "damping_ratio", "stable"} <= set(out["stabilisation"][0])
    assert out["modal_band_hz"][1] == 20.0
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "modes identified by pLSCF" in text and "60 % of the orders" in text  # the rule in force, stated
    table_text = text.split("modes identified by pLSCF")[1]
    assert not re.search(r"\bnan\b", table_text)  # an unexplained mode's empty model columns read '-'
    unexplained = [
        r for r in out["mode_table"] if r["model_mode"] is None or r["model_mode"] != r["model_mode"]
    ]
    assert len(table_text.splitlines()) >= 3 + len(out["mode_table"]) and (
        not unexplained or " - " in table_text
    )


@pytest.mark.parametrize(("argv", "message"), [
    (["--output", "front", "--resolution", "0.001"], "--resolution"),
    (["--output", "front", "--model", str(PAPER_MODEL_PATH)], "--points"),
    (["--output", "front,rear", "--model", str(PAPER_MODEL_PATH), "--points", "frame:3.5:0"], "--points"),
    (["--output", "nope"], "nope"),
])  # fmt: skip
def test_frf_bad_input_exits_2(capsys, frf_store, argv, message):
    path, _, _ = frf_store
    assert main(["frf", str(path), "run", "--input", "hub", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
