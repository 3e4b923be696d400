"""The quality screen in the CLI: run at ingest and stored with the recording (in its history), counted by
``list``, shown by ``stats`` and ``quality``; ``fit-sines`` on the sample campaign's hum run flags the 50 Hz
line and does not save it as a source without ``--accept-mains``."""

import json
import tomllib

import pytest

from harvib.cli.main import main
from ingest import Store
from sample_data import CAMPAIGN, PAPER_MODEL

HUM = "2025-09-14_field3_run08_frontframe"
OFFSET = "2025-09-14_field3_run09_frontframe"
CLEAN = ("2025-09-14_field3_run01_frontframe", "2025-09-14_field3_run02_frontframe")


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("quality") / "day.h5"
    files = [str(CAMPAIGN / f"{name}.txt") for name in (*CLEAN, HUM, OFFSET)]
    assert main(["ingest", *files, "--store", str(path)]) == 0
    return str(path)


def _json(capsys, *argv, code=0):
    assert main([*argv, "--json"]) == code
    return json.loads(capsys.readouterr().out)


def test_ingest_stores_the_findings_with_each_recording_and_its_history(store):
    s = Store(store, create=False)
    reports = {i.name: json.loads(i.metadata.extra["quality"]) for i in s.list_recordings()}
    kinds = {name: sorted({f["kind"] for f in r["findings"]}) for name, r in reports.items()}
    assert kinds == {CLEAN[0]: [], CLEAN[1]: [], HUM: ["mains_hum"], OFFSET: ["dc_offset"]}
    hum = [f for f in reports[HUM]["findings"] if f["channel"] == "Z"][0]
    assert "at 50.00 Hz" in hum["message"] and hum["value"] > hum["threshold"] and hum["unit"] == "dB"
    (offset,) = reports[OFFSET]["findings"]
    assert (
        offset["channel"] == "Z" and abs(offset["value"] - 0.335) < 0.03
    )  # 0.3 m/s² + the sensor's own drift
    assert [h["field"] for h in s.metadata_history(HUM)][-1] == "quality"  # after ingest and its metadata


def test_list_counts_the_findings_and_stats_shows_them(store, capsys):
    listing = _json(capsys, "list", store)["recordings"]
    assert {r["name"]: r["quality_findings"] for r in listing} == {
        CLEAN[0]: 0,
        CLEAN[1]: 0,
        HUM: 3,
        OFFSET: 1,
    }
    assert main(["list", store]) == 0
    assert "findings" in capsys.readouterr().out
    stats = _json(capsys, "stats", store, OFFSET)
    assert stats["quality"]["kinds"] == ["dc_offset"]
    assert main(["stats", store, OFFSET]) == 0
    assert "dc_offset: Z: the mean is 0.33" in capsys.readouterr().out


def test_quality_command_exit_code_json_and_spec(store, tmp_path, capsys):
    out = _json(capsys, "quality", store)  # findings are a result, not an error: exit 0
    assert {r["recording"]: r["count"] for r in out["recordings"]} == {
        CLEAN[0]: 0,
        CLEAN[1]: 0,
        HUM: 3,
        OFFSET: 1,
    }
    assert _json(capsys, "quality", store, CLEAN[0])["recordings"][0]["findings"] == []
    spec = tmp_path / "q.toml"
    spec.write_text("[quality]\ndc_offset_max_m_s2 = 0.5\n", encoding="utf-8")
    relaxed = _json(capsys, "quality", store, OFFSET, "--spec", str(spec), "--no-save")
    assert relaxed["recordings"][0]["count"] == 0 and relaxed["saved"] is False
    assert json.loads(Store(store, create=False).recording_metadata(OFFSET).extra["quality"])[
        "findings"
    ]  # kept
    spec.write_text("[quality]\nno_such_key = 1\n", encoding="utf-8")
    assert main(["quality", store, "--spec", str(spec)]) == 2
    assert "no_such_key" in capsys.readouterr().err


def test_fit_sines_flags_the_50_hz_hum_and_does_not_save_it(store, tmp_path, capsys):
    fit = _json(capsys, "fit-sines", store, HUM, "--channel", "Z", "--fmin", "40", "--fmax", "160")
    by_f = {round(s["frequency_hz"]): s for s in fit["sines"]}
    assert 50 in by_f and by_f[50]["mains_hz"] == 50.0 and by_f[50]["mains_harmonic"] == 1
    assert abs(by_f[50]["amplitude"] - 0.25) < 0.02
    out = tmp_path / "with_hum.toml"
    argv = [
        "fit-sines",
        store,
        HUM,
        "--channel",
        "Z",
        "--fmin",
        "40",
        "--fmax",
        "160",
        "--save-source",
        str(PAPER_MODEL),
        "--body",
        "frame",
        "--source-name",
        "hum",
        "--model-out",
        str(out),
    ]
    assert main(argv) == 2
    assert "mains frequency" in capsys.readouterr().err and not out.exists()
    assert main([*argv, "--accept-mains"]) == 0
    capsys.readouterr()
    sources = {s["name"]: s for s in tomllib.loads(out.read_text(encoding="utf-8"))["sources"]}
    assert any(abs(t["frequency_hz"] - 50.0) < 0.01 for t in sources["hum"]["terms"])


def test_compare_says_the_verdict_on_a_clipped_run_is_unsafe(store, tmp_path, capsys):
    import dataclasses

    import numpy as np

    from toolkit.excitation import RoadExcitation
    from toolkit.model import load_model
    from toolkit.quality import screen_store
    from toolkit.simulate import save_simulation, simulate

    s = Store(store, create=False)
    rec = s.read_recording(CLEAN[0])
    z = rec.channel("Z")
    clipped = dataclasses.replace(z, data=np.minimum(z.data, np.quantile(z.data, 0.99)))  # 1 % saturated
    rec = dataclasses.replace(
        rec,
        channels=tuple(clipped if c.name == "Z" else c for c in rec.channels),
        sha256="c" * 64,
        source_path="clipped.txt",
    )
    s.write_recording(rec, "clipped")
    (report,) = screen_store(s, ["clipped"], save=True)
    assert report.kinds == ["clipping"]
    sim = tmp_path / "sim.h5"
    save_simulation(
        simulate(load_model(PAPER_MODEL), RoadExcitation(speed_m_s=0.58), duration_s=30.0, fs=1000.0, seed=1),
        sim,
    )
    argv = ["compare", store, "clipped", "--channel", "Z", "--sim", str(sim), "--point", "frame:3.5:0"]
    out = _json(capsys, *argv)
    assert "clipping on Z" in out["verdict_unsafe"] and "unsafe" in out["verdict_unsafe"]
    assert _json(capsys, *argv[:2], CLEAN[1], *argv[3:])["verdict_unsafe"] is None
    assert main(argv) == 0
    assert "VERDICT UNSAFE: clipped: clipping on Z" in capsys.readouterr().out


def test_frf_peak_table_leaves_out_the_hum_lines(store, capsys):
    """A ground loop on X and Z of a clean run: 50 Hz is a coherent |H1| peak (reported without the hum list),
    and ``frf``'s peak table leaves it out and lists the screen's hum lines (50 and 150 Hz)."""
    import dataclasses

    import numpy as np

    from toolkit.transfer import frf, frf_peaks

    s = Store(store, create=False)
    rec = s.read_recording(CLEAN[1])
    t = np.arange(rec.n_samples) / rec.fs
    hum = 0.4 * np.sin(2 * np.pi * 50.0 * t) + 0.4 * np.sin(2 * np.pi * 150.0 * t + 1.0)
    chans = tuple(dataclasses.replace(c, data=c.data + hum) if c.name in "XZ" else c for c in rec.channels)
    s.write_recording(
        dataclasses.replace(rec, channels=chans, sha256="d" * 64, source_path="hum.txt"), "hum_xz"
    )
    plain = frf_peaks(frf(chans[0].data, chans[2].data, rec.fs), fmax_hz=200)
    assert 50 in {round(p.frequency_hz) for p in plain}  # what the table said before the screen
    out = _json(capsys, "frf", store, "hum_xz", "--input", "X", "--output", "Z", "--fmax", "200")
    assert {50, 150} <= {round(f) for f in out["hum_lines_hz"]}
    peaks = [p["frequency_hz"] for p in out["outputs"]["Z"]["peaks"]]
    assert not any(abs(f - k * 50.0) < 0.5 for f in peaks for k in range(1, 8))
    assert main(["frf", store, "hum_xz", "--input", "X", "--output", "Z", "--fmax", "200"]) == 0
    assert "left out of the peaks (Hz): 50.00, 150.00" in capsys.readouterr().out


def test_the_day_report_says_a_flat_lined_runs_verdict_is_unsafe(tmp_path, capsys):
    """A run whose Z went flat for 2 s (a loose cable) among clean runs: its row says its verdict is unsafe
    and why, the pooled campaign verdict says an unsafe run is in it (JSON and the PDF's line 1 and table)."""
    import dataclasses

    import numpy as np
    from pypdf import PdfReader

    from toolkit.quality import screen_store

    path = tmp_path / "day.h5"
    assert main(["ingest", *(str(CAMPAIGN / f"{n}.txt") for n in CLEAN), "--store", str(path)]) == 0
    s = Store(path, create=False)
    rec = s.read_recording(CLEAN[0])
    data = np.array(rec.channel("Z").data)
    data[10_000:12_000] = 0.0
    chans = tuple(dataclasses.replace(c, data=data) if c.name == "Z" else c for c in rec.channels)
    loose = "2025-09-14_field3_run10_frontframe"
    s.write_recording(
        dataclasses.replace(rec, channels=chans, sha256="e" * 64, source_path="loose.txt"), loose
    )
    s.set_metadata(loose, point="frame:3.5:0", speed_m_s=0.58)
    screen_store(s, [loose], save=True)
    capsys.readouterr()
    argv = ["report", str(path), "--campaign", "--model", str(PAPER_MODEL), "--out", str(tmp_path / "d.pdf")]
    out = _json(capsys, *argv)
    rows = {r["recording"]: r for r in out["runs"]}
    assert "flat line on Z" in rows[loose]["verdict_unsafe"] and rows[loose]["verdict"]
    assert rows[CLEAN[0]]["verdict_unsafe"] is None and rows[CLEAN[1]]["verdict_unsafe"] is None
    assert out["unsafe_runs"] == ["run10"]
    first = " ".join(PdfReader(tmp_path / "d.pdf").pages[0].extract_text().split())
    assert (
        "UNSAFE: the pool holds run10, with clipping" in first and "(unsafe)" in first
    )  # line 1 and the day's table


def test_a_full_scale_stated_in_the_run_metadata_is_checked(store, capsys):
    """``full_scale_Z`` in the run metadata (no export states the range): peaks at 99 % of it are clipping,
    at 90 % not; a value that is not a number, or a channel the recording lacks, is an error naming the key."""
    import numpy as np

    s = Store(store, create=False)
    peak = float(np.max(np.abs(s.read_recording(CLEAN[1]).channel("Z").data)))
    argv = ["quality", store, CLEAN[1], "--no-save"]
    try:
        s.set_metadata(CLEAN[1], full_scale_Z=f"{peak / 0.99:.6f}")
        (f,) = _json(capsys, *argv)["recordings"][0]["findings"]
        assert (
            f["kind"] == "clipping" and f["channel"] == "Z" and f["threshold"] == pytest.approx(peak / 0.99)
        )
        assert f["value"] == pytest.approx(peak) and "full scale" in f["message"]
        s.set_metadata(CLEAN[1], full_scale_Z=f"{peak / 0.9:.6f}")
        assert _json(capsys, *argv)["recordings"][0]["findings"] == []
        for key, value in (("full_scale_Z", "abc"), ("full_scale_Q", "50")):
            s.set_metadata(CLEAN[1], **{"full_scale_Z": "", key: value})
            assert main(argv) == 2
            assert f"{key} = '{value}': expected full_scale_<channel>" in capsys.readouterr().err
    finally:
        s.set_metadata(CLEAN[1], full_scale_Z="", full_scale_Q="")
    assert _json(capsys, *argv)["recordings"][0]["findings"] == []
