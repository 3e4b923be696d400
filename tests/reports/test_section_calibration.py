"""The report's calibration section from a real calibration's JSON: tables carry its numbers, a bad
file is a ReportError naming the key."""

import json

import pytest
from pypdf import PdfReader
from report_fixtures import SAMPLE_RUN

from ingest import Store, read_file
from reports import build_report
from reports.pdf import ReportError
from toolkit import calibrate
from toolkit.calibrate_check import with_verdicts
from toolkit.calibrate_inputs import series_from_store, spectra_from_store
from toolkit.model import PAPER_MODEL_PATH, load_model
from toolkit.model_update import save_result


@pytest.fixture(scope="module")
def cal(tmp_path_factory):
    d = tmp_path_factory.mktemp("cal_report")
    store = d / "store.h5"
    Store(store).write_recording(read_file(SAMPLE_RUN), "run01")
    model = load_model(PAPER_MODEL_PATH)
    spectra = spectra_from_store(
        store, ["run01"], model, point="frame:3.5:0", speed_m_s=0.58, band=(0.5, 20.0)
    )
    result = calibrate.calibrate(
        model, spectra, [calibrate.parse_range("ka1=300000:2000000:log")], maxiter=10
    )
    result = with_verdicts(result, series_from_store(store, ["run01"]))
    path = save_result(result, d / "cal.json")
    return {"store": store, "json": path, "result": result, "folder": d}


def test_section_prints_the_estimate_and_its_interval(cal):
    out = cal["folder"] / "report.pdf"
    summary = build_report(cal["store"], "run01", out_path=out, calibration_path=cal["json"])
    assert any("Model calibration" in s for s in summary.sections)
    text = "\n".join(p.extract_text() for p in PdfReader(out).pages)
    est = cal["result"].estimates[0]
    assert f"{est.value:.4g}" in text and f"{est.ci95[0]:.4g} to {est.ci95[1]:.4g}" in text
    before, after = cal["result"].before[0], cal["result"].after[0]
    assert {before.verdict, after.verdict} <= {"pass", "fail"}  # checked, by toolkit.validation
    assert f"{after.rms_error_pct:.4g}" in text and f"{before.verdict} / {after.verdict}" in text
    assert "validation rule of the report's comparison" in text and "holds no verdict" not in text
    assert any("expected Welch" in c for c in summary.figures)


def test_bad_calibration_file_names_the_key(cal, tmp_path):
    data = json.loads(open(cal["json"]).read())
    del data["curves"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ReportError, match="'curves' missing"):
        build_report(cal["store"], "run01", out_path=tmp_path / "r.pdf", calibration_path=bad)
    assert not (tmp_path / "r.pdf").exists()


def test_a_file_without_verdicts_shows_a_dash_and_says_why(cal, tmp_path):
    """A result saved without verdicts (a joint calibration before harvib judged each channel): '-' in the
    verdict cell and a footnote with the reason, not an empty cell."""
    data = json.loads(open(cal["json"]).read())
    for fit in (*data["before"].values(), *data["after"].values()):
        del fit["verdict"], fit["validation"]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(data))
    out = tmp_path / "r.pdf"
    build_report(cal["store"], "run01", out_path=out, calibration_path=old)
    text = " ".join(p.extract_text() for p in PdfReader(out).pages).replace("\n", " ")
    assert "- / -" in text and "'-' in the verdict column: the result holds no verdict for this fit" in text
    assert "pass / " not in text and "fail / " not in text
