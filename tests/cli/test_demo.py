"""The README's main command runs end to end on the bundled sample data."""

import json

from pypdf import PdfReader

from harvib.cli.main import main


def test_demo_runs_every_step(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--quick"]) == 0
    text = capsys.readouterr().out
    assert "=== Done" in text and "exit" not in text.split("=== Done")[1]
    for name in ("campaign.h5", "simulation.h5", "optimization.h5", "report.pdf", "paper_reproduction.csv"):
        assert (out / name).exists(), name
    assert len(PdfReader(out / "report.pdf").pages) >= 4
    # every sample export was ingested
    assert main(["list", str(out / "campaign.h5"), "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert len(listing["recordings"]) >= 9
    # a rerun starts clean and succeeds again
    assert main(["demo", "--out", str(out), "--quick"]) == 0
