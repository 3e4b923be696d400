"""``dashboard.serve``'s warm-up of a fresh server (issue 28) and the navigation's lazy page imports: the titles of
dashboard/app.py are the pages' own, a first run imports its own page only, the warm-up lists the command line's
store into the sessions' cache and imports every page, it waits while a session's script runs, and a real first
session in Chromium is drawn beside it and its other pages open after it."""

from __future__ import annotations

import importlib
import inspect
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_browser import (
    _open,
    chromium,  # noqa: F401 - the fixture that requires Chromium (skip off CI, fail in CI)
)

from dashboard import serve

ROOT = Path(__file__).resolve().parents[2]


def test_the_navigation_titles_are_the_pages_own():
    from dashboard.app import PAGES

    assert len(PAGES) == 12
    for module, title, _url, _icon in PAGES:
        assert importlib.import_module(f"dashboard.views.{module}").TITLE == title


def test_a_first_run_imports_its_own_page_only():
    """The default page (Recordings) runs; the navigation imports no other page's module (it imported all
    twelve, so a fresh server's first page waited for scipy.signal and matplotlib)."""
    code = (
        "import sys; from streamlit.testing.v1 import AppTest; at = AppTest.from_file('dashboard/app.py'); "
        "at.run(timeout=120); assert not at.exception, at.exception; "
        "print(at.title[0].value, sorted(m for m in sys.modules if m.startswith('dashboard.views.')))"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.startswith("Recordings ")
    views = out.stdout.split(" ", 1)[1]
    assert "dashboard.views.recordings" in views
    assert "dashboard.views.report" not in views and "dashboard.views.model" not in views, views


def test_streamlit_runs_scripts_in_the_thread_the_warm_up_waits_for():
    """A newer Streamlit naming its script thread otherwise would make the warm-up compete with every script."""
    from streamlit.runtime.scriptrunner.script_runner import ScriptRunner

    assert f'name="{serve.SCRIPT_THREAD}"' in inspect.getsource(ScriptRunner)
    from streamlit import delta_generator

    assert callable(delta_generator._maybe_print_use_warning)  # the one-off check it does early


def _script_thread(after_s: float, run_s: float) -> threading.Thread:
    def run():
        time.sleep(run_s)

    t = threading.Thread(target=run, name=serve.SCRIPT_THREAD, daemon=True)
    threading.Timer(after_s, t.start).start()
    return t


def test_the_warm_up_waits_while_a_script_runs_or_the_server_works():
    # an idle server: quiet_s and no more
    assert 0.2 <= serve.Quiet().wait(quiet_s=0.2, max_wait_s=5.0) < 1.0
    # a script running 0.4 s (it sleeps: its thread is what counts), then quiet_s
    t = _script_thread(0.0, 0.4)
    time.sleep(0.05)
    assert serve.script_running()
    assert 0.45 <= serve.Quiet().wait(quiet_s=0.2, max_wait_s=5.0) < 2.0
    t.join()
    assert not serve.script_running()

    # another thread at work for 0.5 s (the server sending a browser its files), not a script: waited for too
    def spin(until):
        while time.monotonic() < until:
            pass

    threading.Thread(target=spin, args=(time.monotonic() + 0.5,), daemon=True).start()
    assert 0.6 <= serve.Quiet().wait(quiet_s=0.2, max_wait_s=5.0) < 2.5
    # a first session arriving 0.2 s after the start, its run 0.3 s
    _script_thread(0.2, 0.3)
    assert 0.45 <= serve.after_first_run(max_wait_s=5.0) < 2.0
    # no session: the libraries wait no longer than max_wait_s
    assert 0.2 <= serve.after_first_run(max_wait_s=0.2) < 1.0
    # a script that never stops holds the imports back for max_wait_s only
    _script_thread(0.0, 1.5)
    time.sleep(0.05)
    assert 0.3 <= serve.Quiet().wait(quiet_s=0.2, max_wait_s=0.3) < 1.0


def test_the_warm_up_lists_the_store_into_the_cache_and_imports_every_page(tmp_path):
    """In a fresh interpreter (the sessions' cache without a runtime is a process's memory, as in a server): the
    listing of the store is cached (read again with the store's listing broken), every page module imported,
    the modules' objects frozen; a store outside the root folder is left to the page."""
    from campaign_fixtures import RUNS, build_campaign_store

    store = build_campaign_store(tmp_path / "day.h5")
    code = f"""
import os, sys, warnings
warnings.simplefilter("ignore")
os.environ["HARVIB_ROOT"] = {str(tmp_path)!r}
from dashboard import cache, serve
w = serve.warm_up({store!r}, first_session_wait_s=0.0, quiet_s=0.0)
import ingest
def broken(self):
    raise RuntimeError("listed again")
ingest.Store.list_recordings = broken
rows = cache.list_recordings({store!r})
outside = serve.warm_up("/elsewhere/day.h5", first_session_wait_s=0.0, quiet_s=0.0)
views = sorted(m for m in sys.modules if m.startswith("dashboard.views."))
print(w.listed, w.runs, w.failed, w.frozen > 10000, len(rows), outside.listed, len(views))
"""
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr[-2000:]
    n_pages = len(list((ROOT / "dashboard" / "views").glob("[a-z]*.py")))
    assert out.stdout.split() == [store, str(len(RUNS)), "[]", "True", str(len(RUNS)), "None", str(n_pages)]


@pytest.mark.browser
@pytest.mark.timeout(240)
@pytest.mark.usefixtures("chromium")
def test_a_fresh_servers_first_campaign_session_beside_the_warm_up(tmp_path):
    """The Campaign page opened the moment a fresh server answers (the warm-up running): drawn with every run;
    the warm-up then finishes (its line in the server's log: the store listed, no page failed) and the same
    session opens the Report page, whose libraries the warm-up imported. Screenshot to
    ``$HARVIB_SCREENSHOTS/campaign_fresh_server.png``."""
    import os

    import browser_session as bs
    from campaign_fixtures import RUNS, build_campaign_store

    store = build_campaign_store(tmp_path / "day.h5")
    log = tmp_path / "streamlit.log"
    with bs.serve_dashboard(store, log, root=str(tmp_path)) as url, bs._chromium() as browser:
        context = browser.new_context(viewport=bs.VIEWPORT)
        try:
            page = context.new_page()
            page.goto(f"{url}/campaign")
            page.wait_for_selector('h1:has-text("Campaign")', timeout=bs.STEP_TIMEOUT_MS)
            page.wait_for_selector('[data-testid="stDataFrame"]', timeout=bs.STEP_TIMEOUT_MS)
            bs._settle(page)
            assert page.get_by_text(f"{len(RUNS)} of {len(RUNS)} runs").count() == 1
            shots = os.environ.get("HARVIB_SCREENSHOTS")
            if shots:
                page.screenshot(path=str(Path(shots) / "campaign_fresh_server.png"), full_page=True)
            deadline = time.monotonic() + 120
            while "harvib: pages warmed" not in log.read_text() and time.monotonic() < deadline:
                time.sleep(0.2)
            text = log.read_text()
            assert f"{store} listed ({len(RUNS)} runs)" in text, text[-3000:]
            assert "failed to import" not in text and "Traceback" not in text, text[-3000:]
            _open(page, "Report")
            page.wait_for_selector('h1:has-text("Report")', timeout=bs.STEP_TIMEOUT_MS)
            assert page.get_by_text("unexpected error").count() == 0
        finally:
            context.close()
