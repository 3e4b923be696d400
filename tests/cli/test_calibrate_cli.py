"""harvib calibrate: bad input exits 2 with a message naming what is wrong; --json keys on a small run."""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "toolkit"))
from model_files import shared_wheel_paper_model  # noqa: E402

from harvib.cli.main import main  # noqa: E402
from ingest import Store  # noqa: E402
from ingest.recording import Channel, Recording  # noqa: E402
from toolkit.excitation import RoadExcitation  # noqa: E402
from toolkit.model import load_model_text  # noqa: E402
from toolkit.simulate import simulate  # noqa: E402


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    d = tmp_path_factory.mktemp("cal")
    model_path = d / "shared.toml"
    model_path.write_text(shared_wheel_paper_model())
    truth = load_model_text(shared_wheel_paper_model(650000.0, 4500.0))
    store = Store(d / "s.h5")
    for i, fs in enumerate((200.0, 40.0)):
        sim = simulate(truth, RoadExcitation(), duration_s=60.0, fs=fs, seed=i)
        z = sim.point_acceleration("frame", 3.5, 0.0)
        rec = Recording(
            fs=fs,
            start_time=None,
            channels=(Channel(name="Z", unit="m/s^2", axis="Z", description="", data=z),),
            raw_header="",
            source_path=f"r{i}.csv",
            sha256=f"{i:064x}",
            source_format="csv",
        )
        store.write_recording(rec, name=f"r{i}")
    return d, model_path


def run(capsys, args):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--param", "k99=1:2"], "unknown in"),
        (["--param", "k4=-1:2"], "cannot be negative"),
        (["--param", "k4=1000"], "NAME=LOW:HIGH"),
        (["--param", "k4=1000:8000", "--band", "0.5:25", "--recording", "r1"], "below twice --band"),
        (["--param", "k4=1000:8000", "--no-point"], "no point known"),
    ],
)
def test_bad_input_exits_2(setup, capsys, extra, message):
    d, model_path = setup
    args = ["calibrate", str(model_path), "--store", str(d / "s.h5"), "--recording", "r0", "--speed", "0.58"]
    if "--no-point" in extra:
        extra = [x for x in extra if x != "--no-point"]
    else:
        args += ["--point", "frame:3.5:0"]
    code, _, err = run(capsys, args + extra)
    assert code == 2 and message in err and "Traceback" not in err


def test_json_and_updated_copy(setup, capsys):
    d, model_path = setup
    before = model_path.read_text()
    code, out, _ = run(
        capsys,
        [
            "calibrate",
            str(model_path),
            "--store",
            str(d / "s.h5"),
            "--recording",
            "r0",
            "--point",
            "frame:3.5:0",
            "--speed",
            "0.58",
            "--param",
            "ka1=300000:2000000:log",
            "--band",
            "0.5:20",
            "--out",
            str(d / "updated.toml"),
            "--json",
        ],
    )
    assert code == 0
    js = json.loads(out)
    assert {"parameters", "road_gq", "correlation", "before", "after", "objective"} <= set(js)
    ka1 = js["parameters"]["ka1"]
    assert ka1["ci95"][0] <= 650000.0 <= ka1["ci95"][1] and ka1["identifiable"] is True
    assert model_path.read_text() == before  # input untouched
    # the before/after verdicts are toolkit.validation's, with its criteria, as compare gives them
    for when in ("before", "after"):
        v = js[when]["r0"]["validation"]
        assert js[when]["r0"]["verdict"] == ("pass" if v["passed"] else "fail")
        assert [c["name"] for c in v["criteria"]][0] == "RMS error" and v["criteria"][0]["threshold"] == 15.0
    assert "sha256 " + f"{0:064x}" in (d / "updated.toml").read_text()
    code, _, err = run(
        capsys,
        [
            "calibrate",
            str(model_path),
            "--store",
            str(d / "s.h5"),
            "--recording",
            "r0",
            "--point",
            "frame:3.5:0",
            "--speed",
            "0.58",
            "--param",
            "ka1=300000:2000000:log",
            "--out",
            str(model_path),
            "--overwrite",
        ],
    )
    assert code == 2 and "input model file" in err


def test_an_estimate_at_a_range_bound_keeps_the_model_value_unless_accept_bound(setup, capsys):
    """Truth ka1 = 650 kN/m below the range 700 kN/m..2 MN/m (issue 22, item 5): the estimate ends at the bound,
    is reported not identifiable and the updated model keeps 823 kN/m; --accept-bound writes the estimate."""
    from toolkit.model import load_model

    d, model_path = setup
    base = ["calibrate", str(model_path), "--store", str(d / "s.h5"), "--recording", "r0", "--point",
            "frame:3.5:0", "--speed", "0.58", "--param", "ka1=700000:2000000:log", "--band", "0.5:20", "--json"]  # fmt: skip
    for flag, out in (([], d / "kept.toml"), (["--accept-bound"], d / "accepted.toml")):
        code, text, _ = run(capsys, [*base, *flag, "--out", str(out)])
        assert code == 0
        ka1 = json.loads(text)["parameters"]["ka1"]
        assert ka1["value"] == pytest.approx(700000.0, rel=0.02) and ka1["identifiable"] is False
        assert "range bound 700000" in ka1["reason"] and ka1["applied"] is bool(flag)
        written = load_model(out).parameters["ka1"].value
        assert written == (pytest.approx(ka1["value"]) if flag else 823000.0)
