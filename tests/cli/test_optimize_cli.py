"""``harvib optimize``: docs/cli.md JSON keys, exit code 2 on bad input, stored and resumed runs."""

import json

import pytest

from harvib.cli.main import main
from toolkit.model import PAPER_MODEL_PATH
from toolkit.optimize import load_optimization

MODEL = str(PAPER_MODEL_PATH)
FAST = ["--fs", "200", "--no-progress"]


def run_json(capsys, *argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_optimize_json_contract_and_store(capsys, tmp_path):
    store = tmp_path / "bo.h5"
    out = run_json(
        capsys,
        "optimize",
        MODEL,
        "--param",
        "c4=150:2000",
        "--param",
        "c6=1000:3500",
        "--n-calls",
        "8",
        "--n-initial-points",
        "4",
        "--seed",
        "1",
        "--out",
        str(store),
        *FAST,
    )
    assert set(out) >= {"best", "best_objective", "best_rms", "history", "n_calls"}
    assert set(out["best"]) == {"c4", "c6"} and out["n_calls"] == 8 and len(out["history"]) == 8
    assert set(out["history"][0]) >= {"params", "objective"}
    assert min(h["objective"] for h in out["history"]) == out["best_objective"]
    assert out["best_objective"] == pytest.approx(
        0.46 * out["best_rms"]["x1"] - 0.16 * out["best_rms"]["x4"] - 0.38 * out["best_rms"]["x6"]
    )
    stored = load_optimization(store, out["name"])
    assert stored.best == out["best"] and stored.n_calls == 8
    # the same command again with --resume and a larger budget continues the stored run
    more = run_json(
        capsys,
        "optimize",
        MODEL,
        "--param",
        "c4=150:2000",
        "--param",
        "c6=1000:3500",
        "--n-calls",
        "10",
        "--n-initial-points",
        "4",
        "--seed",
        "1",
        "--out",
        str(store),
        "--resume",
        *FAST,
    )
    assert more["n_calls"] == 10 and more["history"][:8] == out["history"]


def test_human_output_and_baselines(capsys):
    assert main(["optimize", MODEL, "--method", "grid", "--points-per-dim", "2", *FAST]) == 0
    text = capsys.readouterr().out
    assert "grid search, 16 calls" in text and "0.46·rms(x1)" in text
    out = run_json(
        capsys, "optimize", MODEL, "--method", "random", "--n-calls", "5", "--excitation", "road", *FAST
    )
    assert out["method"] == "random" and out["n_calls"] == 5


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--param", "k4=4000:2000"], "low < high"),
        (["--param", "k99=1:2"], "k99"),
        (["--weights", "x1=0.5,x99=1"], "x99"),
        (["--weights", "x1"], "DOF=NUMBER"),
        (["--resume"], "--out"),
    ],
)
def test_bad_input_exits_2(capsys, argv, message):
    assert main(["optimize", MODEL, "--n-calls", "2", "--n-initial-points", "2", *argv, *FAST]) == 2
    assert message in capsys.readouterr().err


def test_optimize_names_the_tuned_parameters_the_stored_points_cannot_see(capsys, tmp_path):
    """--store: toolkit.power at every stored run's point, speed and length (road level fitted per run)."""
    from campaign_fixtures import build_campaign_store

    store = build_campaign_store(tmp_path / "day.h5")
    out = run_json(
        capsys,
        "optimize",
        MODEL,
        "--param",
        "ka1=400000:1200000",
        "--param",
        "k4=2000:4000",
        "--method",
        "random",
        "--n-calls",
        "2",
        "--store",
        str(store),
        *FAST,
    )
    unseen = out["unseen_by_measurements"]
    assert unseen["parameters"] == ["k4"]  # the frame sensor sees the wheel, not the soil-cutting disc
    # pooled over the three runs (toolkit.campaign_power): the wheel is seen, the disc's k4 still not
    assert unseen["pooled_parameters"] == ["k4"]
    assert {(p["point"], p["speed_m_s"]) for p in unseen["points"]} == {
        ("frame:3.5:0", 0.58),
        ("frame:3.5:0", 0.83),
        ("frame:3.5:0", 1.11),
    }
    empty = build_campaign_store(tmp_path / "none.h5", runs=(("r", None, None, "f", "", 1.0, "m/s²"),))
    assert (
        main(
            [
                "optimize",
                MODEL,
                "--param",
                "k4=2000:4000",
                "--method",
                "random",
                "--n-calls",
                "2",
                "--store",
                empty,
                *FAST,
            ]
        )
        == 2
    )
    assert "no recording has a point and a speed" in capsys.readouterr().err
