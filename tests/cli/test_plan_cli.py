"""harvib plan, modes --points, point.<channel> metadata and calibrate --joint end to end (issue 23)."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from pypdf import PdfReader

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "toolkit"))

from harvib.cli.main import main  # noqa: E402
from ingest import Store  # noqa: E402
from ingest.recording import Channel, Recording  # noqa: E402
from toolkit.excitation import RoadExcitation  # noqa: E402
from toolkit.model import PAPER_MODEL_PATH, load_model  # noqa: E402
from toolkit.simulate import simulate  # noqa: E402

POINTS = {"Z1": "frame:3.5:0", "Z2": "soil_cutting_disc:0:0", "Z3": "lifting_chain:0:0"}


def run(capsys, args):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_plan_json_and_the_frame_blind_sentence(capsys):
    args = [
        "plan",
        "--param",
        "k4",
        "--param",
        "c4",
        "--param",
        "k6",
        "--param",
        "c6",
        "--candidates",
        "frame:3.5:0",
        "--fs",
        "200",
    ]
    code, out, _ = run(capsys, args + ["--json"])
    assert code == 0
    js = json.loads(out)
    assert {"candidates", "best", "duration_for_target_s"} <= set(js)
    assert len(js["candidates"]) == 36  # 2 of 9 points (8 bodies + frame:3.5:0)
    c = js["candidates"][0]
    assert {"points", "halfwidth", "log_det"} <= set(c) and set(c["halfwidth"]) == {"k4", "c4", "k6", "c6"}
    best = js["best"]["d_optimal"]
    assert all(v is not None for v in best["halfwidth"].values())
    power = js["verdict_power"]  # the verdict of one run with the best set: per sensor, and jointly
    assert power["points"] == js["best"]["fewest_for_target"]["points"] and set(power["per_point"]) == set(
        power["points"]
    )
    p_i = [v["false_fail_probability"] for v in power["per_point"].values()]
    assert all(0 < p < 1 for p in p_i) and power["joint_false_fail_bound"] >= max(p_i)
    assert abs(power["joint_false_fail_bound"] - (1 - (1 - p_i[0]) * (1 - p_i[1]))) < 1e-12
    assert set(power["unseen"]) <= {"k4", "c4", "k6", "c6"}
    frame_alone = [x for x in js["candidates"] if "frame:3.5:0" in x["points"] and "frame:0:0" in x["points"]]
    assert frame_alone and js["duration_for_target_s"] > 0
    code, out, _ = run(capsys, args)
    assert code == 0
    assert "D-optimal set of 2: soil_cutting_disc:0:0 + lifting_chain:0:0 (all identifiable)" in out
    assert "validation verdict of one 60 s run at" in out and "(Šidák)" in out
    blind = next(line for line in out.splitlines() if line.startswith("no single frame sensor"))
    # k4 and k6 not at all; c4's best single frame interval spans more than a factor 2 (toolkit.identifiability)
    assert blind.endswith("can see: k4, c4, k6")


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--param", "k99"], "unknown parameter"),
        (["--param", "ka1"], "gives it no range"),
        (["--param", "k4", "--candidates", "frane:0:0"], "no body named"),
        (["--param", "k4", "--candidates", "frame:x:0"], "BODY:LONGITUDINAL_M:LATERAL_M"),
        (["--param", "k4", "--sensors", "0"], "sensors"),
        (["--param", "k4", "--noise", "0"], "noise"),
    ],
)
def test_plan_bad_input_exits_2(capsys, extra, message):
    code, _, err = run(capsys, ["plan", *extra])
    assert code == 2 and message in err and "Traceback" not in err


def test_modes_points_lists_every_body(capsys):
    code, out, _ = run(capsys, ["modes", "--points", "--json"])
    js = json.loads(out)
    model = load_model(PAPER_MODEL_PATH)
    assert code == 0 and [b["body"] for b in js["bodies"]] == [b.name for b in model.bodies]
    frame = js["bodies"][0]
    assert frame["dofs"] == ["x1", "alpha", "beta"] and "frame:0.632:-1.07" in frame["points"]


@pytest.fixture(scope="module")
def three_channel_store(tmp_path_factory):
    """One recording, three channels at three points, of the paper's model with k4 x 1.8 (100 Hz, 2 x 60 s)."""
    d = tmp_path_factory.mktemp("plan")
    nominal = load_model(PAPER_MODEL_PATH)
    truth = nominal.with_params({"k4": 1.8 * nominal.parameters["k4"].value})
    store = Store(d / "s.h5")
    rng = np.random.default_rng(0)
    for r in range(2):
        sim = simulate(
            truth, RoadExcitation(road_class="D", speed_m_s=0.58), duration_s=60.0, fs=100.0, seed=r
        )
        chans = []
        for name, p in POINTS.items():
            body, lon, lat = p.split(":")
            z = sim.point_acceleration(body, float(lon), float(lat)) + 0.05 * rng.standard_normal(sim.t.size)
            chans.append(Channel(name=name, unit="m/s^2", axis="", description="", data=z))
        rec = Recording(
            fs=100.0,
            start_time=None,
            channels=tuple(chans),
            raw_header="",
            source_path=f"r{r}.csv",
            sha256=f"{r:064x}",
            source_format="csv",
        )
        store.write_recording(rec, name=f"r{r}")
    return d, truth


def test_point_per_channel_and_joint_calibration(three_channel_store, capsys):
    d, truth = three_channel_store
    store = str(d / "s.h5")
    for r in ("r0", "r1"):
        code, _, err = run(
            capsys,
            [
                "meta",
                store,
                r,
                "--set",
                "point=frame:3.5:0",
                "--set",
                "speed_m_s=0.58",
                "--set",
                "point.Z2=soil_cutting_disc",
                "--set",
                "point.Z3=lifting_chain:0:0",
            ],
        )
        assert code == 0, err
    assert Store(store, create=False).recording_metadata("r0").extra["point.Z2"] == "soil_cutting_disc:0:0"
    code, _, err = run(capsys, ["meta", store, "r0", "--set", "point.Z2=disc:x"])
    assert code == 2 and "point.Z2" in err
    # compare: each channel against the simulation at its own point; the report on the three-channel run
    sim = str(d / "sim.h5")
    assert (
        run(capsys, ["simulate", "--set", "k4=4176", "--fs", "100", "--duration", "60", "--out", sim])[0] == 0
    )
    for ch, body in (("Z1", "frame"), ("Z2", "soil_cutting_disc"), ("Z3", "lifting_chain")):
        code, out, err = run(capsys, ["compare", store, "r0", "--channel", ch, "--sim", sim])
        assert code == 0, err
        assert f"vs simulated point on {body} " in out
    code, _, err = run(
        capsys, ["report", store, "r0", "--channel", "Z2", "--sim", sim, "--out", str(d / "r0.pdf")]
    )
    assert code == 0 and (d / "r0.pdf").stat().st_size > 10_000, err
    code, out, err = run(
        capsys,
        [
            "calibrate",
            str(PAPER_MODEL_PATH),
            "--store",
            store,
            "--recording",
            "r0",
            "--recording",
            "r1",
            "--joint",
            "--channels",
            "Z1",
            "Z2",
            "Z3",
            "--param",
            "k4=1000:8000:log",
            "--band",
            "0.5:20",
            "--out",
            str(d / "cal.toml"),
            "--json",
        ],
    )
    assert code == 0, err
    js = json.loads(out)
    k4 = js["parameters"]["k4"]
    # coverage is measured over 20 seeds in benchmarks/coverage_joint.py; one seed must fall within 3 sd
    sd = (k4["ci95"][1] - k4["ci95"][0]) / (2 * 1.96)
    assert k4["identifiable"] and abs(k4["value"] - truth.parameters["k4"].value) < 3 * sd
    assert k4["ci95"][1] - k4["ci95"][0] < 0.02 * truth.parameters["k4"].value
    assert [x["points"] for x in js["recordings"]][0] == list(POINTS.values())
    assert {f["channel"] for f in js["after"].values()} == {"Z1", "Z2", "Z3"} and "r1/Z3" in js["after"]
    assert "point frame:3.5:0+soil_cutting_disc:0:0+lifting_chain:0:0" in (d / "cal.toml").read_text()
    # every channel judged before and after at its own point, as compare judges it (one road per recording)
    fits = [*js["before"].values(), *js["after"].values()]
    assert all(f["verdict"] in ("pass", "fail") and "criteria" in f["validation"] for f in fits)
    assert {k: f["validation"]["seed"] for k, f in js["after"].items()} == {
        f"r{r}/Z{c}": r for r in (0, 1) for c in (1, 2, 3)
    }
    # the saved result reads as harvib calibrate's: the report's calibration section takes it
    code, _, err = run(
        capsys,
        [
            "report",
            store,
            "r0",
            "--channel",
            "Z2",
            "--calibration",
            str(d / "cal.calibration.json"),
            "--out",
            str(d / "cal.pdf"),
        ],
    )
    assert code == 0, err
    text = " ".join(p.extract_text() for p in PdfReader(d / "cal.pdf").pages).replace("\n", " ")
    for key, b in js["before"].items():  # the before/after table: a verdict in every row
        assert f"{b['verdict']} / {js['after'][key]['verdict']}" in text, key
    assert "each channel's RMS at the channel's own point" in text and "holds no verdict" not in text
    # a point on a body the model does not have is an error naming the bodies
    code, _, err = run(capsys, ["meta", store, "r1", "--set", "point.Z3=sieve"])
    assert code == 0
    code, _, err = run(
        capsys,
        [
            "calibrate",
            str(PAPER_MODEL_PATH),
            "--store",
            store,
            "--recording",
            "r1",
            "--joint",
            "--param",
            "k4=1000:8000:log",
            "--band",
            "0.5:20",
        ],
    )
    assert code == 2 and "no body named 'sieve'" in err


def test_campaign_toml_gives_channel_points(tmp_path):
    from ingest.campaign_file import metadata_for
    from ingest.metadata import RunMetadata, channel_points, split_changes

    (tmp_path / "campaign.toml").write_text(
        '[defaults]\npoint = "frame:3.5:0"\n"point.Z2" = "soil_cutting_disc"\n'
        '[[files]]\nglob = "*run05*"\n"point.Z3" = "lifting_chain:0.2:0"\n'
    )
    given = metadata_for(str(tmp_path / "day_run05.txt"))
    run_meta, per_channel = split_changes(given)
    assert per_channel == {}
    md = RunMetadata().with_changes(run_meta)
    assert channel_points(md) == {"Z2": "soil_cutting_disc:0:0", "Z3": "lifting_chain:0.2:0"}
    (tmp_path / "campaign.toml").write_text('[defaults]\n"point.Z2" = "disc:one:0"\n')
    with pytest.raises(Exception, match="point.Z2"):
        metadata_for(str(tmp_path / "x.txt"))


def test_a_channel_point_must_name_one_of_the_recordings_channels(tmp_path, capsys):
    store = str(tmp_path / "s.h5")
    sample = (
        Path(__file__).resolve().parents[2]
        / "sample_data"
        / "campaign"
        / "2025-09-14_field3_run01_frontframe.txt"
    )
    assert main(["ingest", str(sample), "--store", store]) == 0
    name = Store(store).recording_names()[0]
    capsys.readouterr()
    assert main(["meta", store, name, "--set", "point.Z2=soil_cutting_disc"]) == 2
    err = capsys.readouterr().err
    assert "no channel 'Z2'" in err and "X, Y, Z" in err
    assert "point.Z2" not in Store(store).recording_metadata(name).extra
    assert main(["meta", store, name, "--set", "point.Z=soil_cutting_disc"]) == 0
    assert Store(store).recording_metadata(name).extra["point.Z"] == "soil_cutting_disc:0:0"
