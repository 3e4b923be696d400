"""reports.campaign_report: the day's report of a small campaign store (summary, one page per run, RMS vs speed)."""

from __future__ import annotations

import json

import pytest
from campaign_fixtures import RUNS, build_campaign_store, expected_z_rms_si
from pypdf import PdfReader

from harvib.cli.main import main  # noqa: E402
from reports.campaign_report import build_campaign_report, short_labels  # noqa: E402
from reports.pdf import ReportError  # noqa: E402
from toolkit.model import PAPER_MODEL_PATH  # noqa: E402


@pytest.fixture(scope="module")
def day(tmp_path_factory):
    d = tmp_path_factory.mktemp("day")
    store = build_campaign_store(d / "day.h5")
    out = d / "day.pdf"
    summary = build_campaign_report(store, model_path=PAPER_MODEL_PATH, out_path=out, tolerance_percent=50.0)
    return store, out, summary


def test_pages_summary_and_verdicts(day):
    _, out, summary = day
    assert summary.pages == 1 + len(RUNS) + 1  # summary, one page per run, RMS against speed
    pages = [p.extract_text() for p in PdfReader(out).pages]
    assert "Every run of the day" in pages[0]
    # line 1: the campaign verdict over the three compared runs (a 2 Hz sine is not the model's spectrum)
    above_title = pages[0].split("Field-day report")[0]  # the running footer, then line 1
    assert "Campaign verdict: FAIL - pooled goodness of fit of 3 runs" in above_title.split("page 1 of 6")[1]
    cv = summary.to_dict()["campaign_verdict"]
    assert list(summary.to_dict())[0] == "campaign_verdict" and cv["pass"] is False and cv["p_value"] < 1e-6
    # what the pooled test could have seen over these runs (toolkit.campaign_power), in words and in the JSON
    assert "the campaign verdict could not have seen a change of any size" in " ".join(above_title.split())
    assert set(cv["power"]) >= {"k4", "k6", "c6", "road_level"} and cv["power"]["road_level"] == {
        "decrease": None, "increase": None}  # fmt: skip
    assert cv["power_context"]["n_runs"] == 3 and "k4" in cv["power_context"]["not_detectable"]
    assert [r["name"] for r in cv["runs"]] == [r.label for r in summary.runs[:3]]
    # the title names the store file and the day its runs started (not "campaign <stem>")
    assert f"day.h5 · 2025-09-14 · {len(RUNS)} runs, channel Z" in pages[0]
    for (name, *_), page in zip(RUNS, pages[1:-1], strict=True):
        assert name in page
    assert "RMS against forward speed" in pages[-1]
    compared = [r for r in summary.runs if r.check is not None]
    assert [r.name for r in compared] == [r[0] for r in RUNS[:3]]
    assert (
        summary.runs[3].verdict == ""
        and "harvib meta STORE day_run04_front --set point=" in summary.runs[3].note
    )
    for r, run in zip(summary.runs, RUNS, strict=True):
        assert r.rms_m_s2 == pytest.approx(expected_z_rms_si(run[5], run[6]), rel=1e-9)
    # the run's own speed and point went into its check
    assert [r.check.speed_m_s for r in compared] == [0.58, 0.83, 1.11]
    assert all(r.check.point == ("frame", 3.5, 0.0) for r in compared)
    assert len(summary.figures) == 4  # three PSD overlays and RMS against speed


def test_labels():
    assert short_labels(["2025-09-14_field3_run01_frontframe", "2025-09-14_field3_run02_frontframe"]) == [
        "run01",
        "run02",
    ]
    assert short_labels(["a_x", "a_x_2"]) == ["x", "x_2"]
    assert short_labels(["same", "other"]) == ["same", "other"]


def test_cli_and_refusals(day, tmp_path, capsys):
    store, _, _ = day
    out = tmp_path / "d.pdf"
    small = build_campaign_store(
        tmp_path / "small.h5", runs=RUNS[3:] + RUNS[:1]
    )  # one run not compared, one compared
    assert (
        main(["report", small, "--campaign", "--model", str(PAPER_MODEL_PATH), "--out", str(out), "--json"])
        == 0
    )
    payload = json.loads(capsys.readouterr().out)
    assert payload["n_runs"] == 2 and payload["verdicts"]["not compared"] == 1 and out.exists()
    assert {"pass", "statistic", "p_value", "criteria"} <= set(payload["campaign_verdict"])
    assert payload["campaign_verdict"]["criteria"][0]["pass"] == payload["campaign_verdict"]["pass"]
    assert [r["recording"] for r in payload["runs"]] == [RUNS[0][0], RUNS[3][0]]  # in name order
    assert payload["runs"][0]["iso_class"] and payload["runs"][0]["metadata"]["speed_m_s"] == 0.58
    assert main(["report", store, "--campaign", "--out", str(tmp_path / "e.pdf")]) == 2
    assert "--campaign needs --model" in capsys.readouterr().err
    assert main(["report", store, "--out", str(tmp_path / "e.pdf")]) == 2
    assert "or give --campaign" in capsys.readouterr().err
    with pytest.raises(ReportError, match="ending in .pdf"):
        build_campaign_report(store, model_path=PAPER_MODEL_PATH, out_path=tmp_path / "x.txt")
    assert not (tmp_path / "e.pdf").exists()


def test_pdftoppm_renders_every_page(day, tmp_path):
    """poppler renders each page without error, and the figure pages carry drawn figures (not blank boxes)."""
    import shutil
    import subprocess

    from matplotlib.image import imread
    from needs import require

    require(shutil.which("pdftoppm") is not None, "pdftoppm (Debian poppler-utils) is not installed")
    _, out, summary = day
    proc = subprocess.run(["pdftoppm", "-r", "30", "-png", str(out), str(tmp_path / "page")], capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    assert proc.returncode == 0 and "error" not in proc.stderr.lower(), proc.stderr
    pngs = sorted(tmp_path.glob("page-*.png"))
    assert len(pngs) == summary.pages
    ink = [(imread(p)[..., :3] < 0.5).mean() for p in pngs]
    assert all(v > 0.002 for v in ink), ink
    # a run page with its PSD figure holds more ink than the page of the run that was not compared
    assert min(ink[1:4]) > ink[4]


def test_a_long_day_table_starts_on_page_one_and_runs_on():
    """A day of 30 runs: Table 1 starts below the title page's contents and continues on page 2 with its header
    repeated, instead of moving whole to page 2 and leaving page 1 blank below the contents (it did at 10+
    runs); a short table still moves whole."""
    import io

    from pypdf import PdfReader

    from reports import campaign_report as cr
    from reports.pdf import ReportDocument, spacer, styles

    def rendered(n_runs: int, above_mm: float = 150) -> list[str]:
        doc = ReportDocument(title="t", footer="f")
        rows = [cr.RunRow(name=f"day_run{k:02d}", label=f"run{k:02d}", metadata={"point": "frame:3.5:0",
                          "speed_m_s": 0.58}, rms_m_s2=4.5, crest_factor=3.0, kurtosis=3.1, note="not compared")
                for k in range(n_runs)]  # fmt: skip
        doc.add(spacer(above_mm))  # the title page's contents
        doc.add(*cr._summary_table(doc, rows, styles(), "Z"))
        return [p.extract_text() for p in PdfReader(io.BytesIO(doc.render())).pages]

    pages = rendered(30)
    assert "Every run of the day" in pages[0] and "run00" in pages[0], pages[0]
    assert "run29" in pages[-1] and "speed" in pages[-1]  # the header repeated where the table goes on
    assert all(any(f"run{k:02d}" in p for p in pages) for k in range(30))
    short = rendered(cr.KEEP_TOGETHER_ROWS, above_mm=200)
    assert "Every run of the day" not in short[0] and "run00" in short[1]  # moved whole, as before
