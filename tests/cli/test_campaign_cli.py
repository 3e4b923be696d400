"""harvib stats --all and harvib export: JSON, CSV, exit codes (the numbers are tested in toolkit/ingest)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
from campaign_fixtures import RUNS, build_campaign_store, expected_z_rms_si

from harvib.cli.main import main  # noqa: E402


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return build_campaign_store(tmp_path_factory.mktemp("cli") / "day.h5")


def test_stats_all_json_and_csv(store, tmp_path, capsys):
    out_csv = tmp_path / "stats.csv"
    assert main(["stats", store, "--all", "--channel", "Z", "--csv", str(out_csv), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["n_recordings"] == len(RUNS) and len(payload["rows"]) == len(RUNS)
    row = payload["rows"][2]
    assert row["recording"] == RUNS[2][0] and row["speed_m_s"] == 1.11 and row["unit"] == "m/s²"
    assert row["rms"] == pytest.approx(expected_z_rms_si(RUNS[2][5], RUNS[2][6]), rel=1e-9)
    table = pd.read_csv(out_csv)
    assert list(table["recording"]) == [r[0] for r in RUNS] and table.loc[1, "point"] == "frame:3.5:0"
    assert main(["stats", store, "--all"]) == 0
    text = capsys.readouterr().out
    assert f"{len(RUNS)} recording(s), {3 * len(RUNS)} row(s)" in text and "field4" in text


def test_stats_all_refusals(store, capsys):
    assert main(["stats", store, RUNS[0][0], "--all"]) == 2
    assert "leave out the recording name" in capsys.readouterr().err
    assert main(["stats", store, RUNS[0][0], "--csv", "x.csv"]) == 2
    assert "--csv goes with --all" in capsys.readouterr().err


def test_export_cli(store, tmp_path, capsys):
    out = tmp_path / "mat"
    assert (
        main(["export", store, RUNS[0][0], RUNS[1][0], "--format", "mat", "--out", str(out), "--json"]) == 0
    )
    payload = json.loads(capsys.readouterr().out)
    assert [Path(f["path"]).name for f in payload["files"]] == [
        f"{RUNS[0][0]}.mat",
        f"{RUNS[1][0]}.mat",
        "recordings.csv",
    ]
    assert main(["export", store, "nope", "--format", "csv", "--out", str(tmp_path / "x")]) == 2
    assert "no recording 'nope'" in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_stats_all_rows_without_pandas_equal_the_tables_records():
    """``stats --all --json`` builds its rows without pandas (toolkit.campaign.records); they must be what the
    table's ``to_dict(orient="records")`` gave, value for value and type for type (ints in a column with NaN
    become floats, None and text stay)."""
    import math

    import numpy as np

    from toolkit.campaign import records, table

    rows = [
        {"recording": "a", "n": 3, "rms": np.float64(0.5), "point": None, "extra.k": "x", "flag": True},
        {"recording": "b", "n": 4, "rms": 1.5, "point": "frame:1:0", "quality_findings": 2, "flag": False},
        {"recording": "c", "n": np.int64(5), "rms": math.nan, "point": None, "flag": True},
    ]
    want = table(rows).to_dict(orient="records")
    got = records(rows)

    def typed(recs):
        return [{k: (type(v).__name__, "nan" if isinstance(v, float) and math.isnan(v) else v)
                 for k, v in r.items()} for r in recs]  # fmt: skip

    assert typed(got) == typed(want)
    assert json.dumps(got) == json.dumps(want)
