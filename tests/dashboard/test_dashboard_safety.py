"""The dashboard's paths and names (issue 17/16): run names are names, stores only under the root, names shown
as text, two sessions queue, uploads within a cap; ``harvib dashboard`` stops its server on SIGTERM."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest
from browser_session import _wait_healthy
from dashboard_helpers import write_export
from needs import require
from streamlit.testing.v1 import AppTest
from test_browser import CHROMIUM, browser_page, shared_server

import ingest
from dashboard import safety, state
from harvib.base.errors import HarvibError
from harvib.cli.main import main

REPO = Path(__file__).resolve().parents[2]
APP = str(REPO / "dashboard" / "app.py")
MARKDOWN_NAME = "[x](http:evil.example) **bold**.txt"


def txt(element) -> str:
    """What the reader sees: escapes resolved, the invisible word joiner that breaks auto-links dropped."""
    return re.sub(r"\\(.)", r"\1", element.value).replace("\u2060", "")


def _simulation():
    from toolkit.excitation import RoadExcitation
    from toolkit.model import PAPER_MODEL_PATH, load_model
    from toolkit.simulate import simulate

    return simulate(
        load_model(PAPER_MODEL_PATH),
        RoadExcitation(road_class="D", speed_m_s=0.58),
        duration_s=5.0,
        fs=100.0,
        seed=0,
    )


@pytest.mark.parametrize("run_name", ["../../x", "/tmp/x/escaped", "..", "a/../../b"])
def test_a_run_name_is_never_a_path(tmp_path, monkeypatch, run_name):
    deep = tmp_path / "a" / "b"
    deep.mkdir(parents=True)
    monkeypatch.setattr(tempfile, "tempdir", str(deep))  # the page's temporary folders are made in here
    before = {p for p in Path("/tmp").glob("x*")}
    at = AppTest.from_string("from dashboard.app import main\nmain(page='model')", default_timeout=60)
    at.session_state["model_simulation"] = _simulation()
    at.run()
    at.text_input(key="model_run_name").input(run_name).run()
    at.button(key="model_prepare").click().run()
    assert not at.exception and not at.error, [txt(e) for e in at.error]
    fname, data = at.session_state["_sim_download"]
    assert "/" not in fname and ".." not in fname and data[:8] == b"\x89HDF\r\n\x1a\n"
    written = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert written == []  # the .h5 was made inside a temporary folder of deep/ and went with it
    assert {p for p in Path("/tmp").glob("x*")} == before
    assert not (tmp_path / "x.h5").exists() and not (tmp_path / "a" / "x.h5").exists()


def test_safe_name():
    assert safety.safe_name("../../x") == "____x" and safety.safe_name("/tmp/x/escaped") == "_tmp_x_escaped"
    assert safety.safe_name("..") == "_" and safety.safe_name(".hidden") == "hidden"
    assert safety.safe_name("run 1.h5") == "run 1.h5" and safety.safe_name("") == "run"


def test_stores_only_under_the_root(tmp_path, monkeypatch):
    root = tmp_path / "root"
    root.mkdir()
    monkeypatch.setenv("HARVIB_ROOT", str(root))
    assert safety.resolve_store("c.h5") == str(root / "c.h5")
    for outside in ("../c.h5", "/etc/passwd", str(tmp_path / "c.h5")):
        with pytest.raises(HarvibError, match="outside the dashboard's root folder"):
            safety.resolve_store(outside)
    (root / "link").symlink_to(tmp_path)  # a symlink out of the root is outside too
    with pytest.raises(HarvibError, match="outside"):
        safety.resolve_store("link/c.h5")
    good = tmp_path / "run_a.txt"
    write_export(good, duration_s=2.0)
    at = AppTest.from_file(APP, default_timeout=60)
    at.session_state["store_path"] = str(tmp_path / "made.h5")
    at.run()
    assert any("outside the dashboard's root folder" in txt(e) for e in at.error)
    at.sidebar.file_uploader(key="upload_exports").set_value([("run_a.txt", good.read_bytes(), "text/plain")])
    at.run()
    at.sidebar.button(key="ingest_uploads").click().run()
    assert not at.exception
    assert any("outside the dashboard's root folder" in txt(e) for e in at.sidebar.error)
    assert not (tmp_path / "made.h5").exists() and not (tmp_path / "made.h5.lock").exists()


def test_a_markdown_upload_name_is_shown_as_text(tmp_path):
    good = tmp_path / "src.txt"
    write_export(good, duration_s=2.0)
    at = AppTest.from_file(APP, default_timeout=60)
    at.run()
    long_name = "r" * 300 + ".txt"  # too long for a file name: stored under a short one, the batch goes on
    at.sidebar.file_uploader(key="upload_exports").set_value(
        [(MARKDOWN_NAME, good.read_bytes(), "text/plain"), (long_name, b"not an export\n", "text/plain")]
    )
    at.run()
    at.sidebar.button(key="ingest_uploads").click().run()
    assert not at.exception
    ok = [s.value for s in at.sidebar.success]
    assert len(ok) == 1 and MARKDOWN_NAME in txt(at.sidebar.success[0])
    # every Markdown-active character is escaped: no link, no emphasis can form
    assert "](" not in ok[0] and "**" not in ok[0] and "\\[x\\]\\(http\\:evil" in ok[0]
    assert len(at.sidebar.error) == 1 and long_name[:50] in txt(at.sidebar.error[0])


def test_two_sessions_queue_instead_of_failing(tmp_path):
    exports = []
    for k in range(4):
        p = tmp_path / f"run_{k}.txt"
        write_export(p, duration_s=2.0, seed=k)
        exports.append(p)
    store = tmp_path / "c.h5"
    ingest.Store(store)
    results: list = []

    def session(paths) -> None:
        results.extend(state.ingest_bytes([(p.name, p.read_bytes()) for p in paths], store))

    threads = [threading.Thread(target=session, args=(exports[k::2],)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(o.ok for o in results), [o.message for o in results]
    assert sorted(r.name for r in ingest.Store(store).list_recordings()) == [f"run_{k}" for k in range(4)]


def test_uploads_over_the_total_cap_are_refused(tmp_path):
    class Big:
        name, size = "big.txt", 600 * 10**6

        def read(self, n=-1):  # pragma: no cover - never read: the cap is checked first
            raise AssertionError("read")

    with pytest.raises(HarvibError, match="more than the 500 MB one ingest takes"):
        safety.save_uploads([Big()], tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_excitation_page_asks_before_overwriting_and_stays_under_the_root(small_store, tmp_path, monkeypatch):
    at = AppTest.from_string("from dashboard.app import main\nmain(page='excitation')", default_timeout=60)
    at.session_state["store_path"] = small_store
    at.run()
    at.button(key="excitation_run").click().run()
    default = at.text_input(key="excitation_out").value
    assert (
        default.startswith(tempfile.gettempdir()) and "harvib-session-" in default
    )  # private, not /tmp/<name>
    out = tmp_path / "existing.toml"
    out.write_text("old")
    at.text_input(key="excitation_out").input(str(out)).run()
    assert at.button(key="excitation_save").disabled  # exists: the overwrite box must be ticked first
    at.checkbox(key="excitation_overwrite").check().run()
    at.button(key="excitation_save").click().run()
    assert not at.exception and "[[sources]]" in out.read_text()
    monkeypatch.setenv("HARVIB_ROOT", str(tmp_path / "elsewhere"))
    (tmp_path / "elsewhere").mkdir()
    at.text_input(key="excitation_out").input(str(tmp_path / "outside.toml")).run()
    assert any("outside the dashboard's root folder" in txt(e) for e in at.error)
    assert not (tmp_path / "outside.toml").exists()


# ---------------------------------------------------------------------------------- harvib dashboard
def test_remote_address_needs_allow_remote(capsys):
    assert main(["dashboard", "--address", "0.0.0.0"]) == 2
    assert "no authentication" in capsys.readouterr().err


def test_a_store_outside_the_root_is_refused(tmp_path, capsys):
    store = tmp_path / "c.h5"
    ingest.Store(store)
    (tmp_path / "root").mkdir()
    assert main(["dashboard", str(store), "--root", str(tmp_path / "root")]) == 2
    assert "outside the dashboard's root folder" in capsys.readouterr().err


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(x) for x in out.split()]


def test_sigterm_stops_the_streamlit_server(tmp_path):
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(REPO), HOME=str(tmp_path))  # a fresh HOME: Streamlit's first run
    proc = subprocess.Popen(
        [sys.executable, "-m", "harvib.cli.main", "dashboard", "--port", str(port)],
        cwd=tmp_path,
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    try:
        _wait_healthy(f"http://127.0.0.1:{port}", proc, 90.0)  # never blocks on a prompt: no input on stdin
        servers = _children(proc.pid)
        assert servers, "streamlit should run as a child of harvib dashboard"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    for pid in servers:  # no Streamlit process of it remains, and the port is free again
        deadline = time.monotonic() + 10
        while os.path.exists(f"/proc/{pid}") and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not os.path.exists(f"/proc/{pid}"), f"streamlit {pid} survived SIGTERM"
    with socket.socket() as s:  # SO_REUSEADDR as servers bind: only a listener (not TIME_WAIT) holds the port
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))


# ---------------------------------------------------------------------------------- in a real browser


@pytest.mark.browser
@pytest.mark.timeout(240)
def test_a_markdown_upload_name_renders_as_plain_text_in_chromium(tmp_path):
    """What the browser draws: the upload name as its literal characters, no link, no bold."""
    require(os.path.exists(CHROMIUM), f"{CHROMIUM} is missing (apt-get install chromium)")  # fails in CI
    export = tmp_path / "src.txt"
    write_export(export, duration_s=2.0)
    # the shared server with no store open (uploads go to a fresh one), its HOME its own: no user Streamlit config
    with browser_page(shared_server()) as page:
        sidebar = page.locator('[data-testid="stSidebar"]')
        uploader = sidebar.get_by_role("region", name="Upload DHDAS exports")  # not the model file's uploader
        uploader.locator('input[type="file"]').set_input_files(
            files=[{"name": MARKDOWN_NAME, "mimeType": "text/plain", "buffer": export.read_bytes()}]
        )
        page.get_by_role("button", name="Ingest uploads").click(timeout=60_000)
        page.wait_for_selector('[data-testid="stSidebar"] [data-testid="stAlert"]', timeout=60_000)
        alert = sidebar.locator('[data-testid="stAlert"]').first
        text = alert.inner_text()
        assert MARKDOWN_NAME in text, text  # the characters as typed, brackets, stars and all
        assert alert.locator("a").count() == 0 and alert.locator("strong").count() == 0
