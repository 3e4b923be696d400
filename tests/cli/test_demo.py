"""The README's main command runs end to end on the bundled sample data."""

import json
import os

from pypdf import PdfReader

from harvib.cli.demo_cmds import CAMPAIGN
from harvib.cli.main import main


def test_demo_runs_every_step(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--quick"]) == 0
    text = capsys.readouterr().out
    assert "=== Done" in text and "exit" not in text.split("=== Done")[1]
    for name in ("campaign.h5", "simulation.h5", "optimization.h5", "report.pdf", "paper_reproduction.csv"):
        assert (out / name).exists(), name
    report_pages = [p.extract_text() for p in PdfReader(out / "report.pdf").pages]
    assert len(report_pages) >= 4
    # no page holds only its footer and a line carried over (in the full demo the title page's contents ran
    # one line onto a page of their own before section 1's page break: 149 characters; pages hold 600+)
    assert min(len(t) for t in report_pages) > 400, [len(t) for t in report_pages]
    # every lock goes with the command that took it (issue 11): no empty .lock file, no temporary copy
    assert sorted(p.name for p in out.iterdir() if p.name.endswith(".lock") or ".tmp-" in p.name) == []
    # every sample export was ingested; run 03's three one-channel files are one recording
    assert main(["list", str(out / "campaign.h5"), "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)["recordings"]
    sources = sorted(os.path.basename(s["path"]) for r in listing for s in r["sources"])
    assert sources == sorted(p.name for p in CAMPAIGN.iterdir() if p.suffix not in (".md", ".toml"))
    # campaign.toml gave every run the point and speed it was generated at, and named the MAT's columns
    assert {(r["metadata"]["point"], r["metadata"]["speed_m_s"]) for r in listing} == {("frame:3.5:0", 0.58)}
    assert all(r["channels"] == ["X", "Y", "Z"] for r in listing)
    run03 = [r for r in listing if len(r["sources"]) > 1]
    assert len(listing) == len(sources) - 2 and len(run03) == 1 and run03[0]["channels"] == ["X", "Y", "Z"]
    # the quality screen stored its findings at ingest: the hum run and the offset run, nothing else
    assert {r["name"].split("_")[2]: r["quality_findings"] for r in listing if r["quality_findings"]} == {
        "run08": 3,
        "run09": 1,
    }
    # the day's report: summary, one page per run, RMS against speed; every run compared at its own point
    pages = [p.extract_text() for p in PdfReader(out / "day.pdf").pages]
    assert len(pages) == 1 + len(listing) + 1
    assert "3: mains hum" in pages[0] and "1: DC offset" in pages[0]  # the day's table's quality column
    import pandas as pd

    stats = pd.read_csv(out / "campaign_stats.csv")
    assert len(stats) == len(listing) and set(stats["point"]) == {"frame:3.5:0"}
    assert len(list((out / "export_mat").glob("*.mat"))) == len(listing)
    # a rerun starts clean and succeeds again
    assert main(["demo", "--out", str(out), "--quick"]) == 0
