"""Streamlit servers and headless Chromium for the browser tests, started once and shared (docs/browser_testing.md).

- ``serve_dashboard`` starts one server of the dashboard and stops it after (a context manager): for a test
  about the server itself, and for the benchmarks.
- ``shared_server(store, env=...)`` gives the URL of a server started once per test session for these
  arguments (``store`` given to ``-- --store``, or None) and kept until the end of the session; tests on
  other stores open theirs with ``browser_page(url, store=...)``, which types it into the sidebar's store box.
- ``browser_page(url)`` opens a fresh browser context (its own cookies and Streamlit session) on one Chromium
  shared by the tests while ``sharing()`` is active (tests/dashboard/conftest.py), else on a browser of its own.

A shared server's store is read by every test that opens it: a test that writes into a store (a delete, an
accepted fit) builds its own and opens it through the sidebar.
"""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "dashboard" / "app.py"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
RUNNING = '[data-testid="stStatusWidgetRunningIcon"]'
STEP_TIMEOUT_MS = 60_000
VIEWPORT = {"width": 1400, "height": 1000}
STORE_BOX = "Store file (.h5)"  # the sidebar's store path box (dashboard/sidebar.py)
NO_STORE = "No store open."  # what a page says before (dashboard/state.py open_store)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_healthy(url: str, proc: subprocess.Popen, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"streamlit exited with code {proc.returncode}")
        try:
            with urllib.request.urlopen(f"{url}/_stcore/health", timeout=2) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.2)
    raise TimeoutError(f"{url}/_stcore/health did not answer within {timeout_s:g} s")


_PROCESSES: dict[str, subprocess.Popen] = {}  # URL -> server process of every running serve_dashboard


@contextlib.contextmanager
def serve_dashboard(
    store: str | None,
    log: Path,
    root: str | None = None,
    *,
    cwd: Path = ROOT,
    env: dict | None = None,
    app: Path = APP,
):
    """A Streamlit server of the dashboard ``app`` on ``store`` (None: no store open) at a free localhost port, run
    in ``cwd`` with ``env`` added to the environment; yields its URL, stops it after. (Another tree's app, with its
    ``PYTHONPATH`` in ``env``: a benchmark's old code.)"""
    port = _free_port()
    env = {
        **os.environ,
        "PYTHONPATH": str(ROOT),
        **({"HARVIB_ROOT": str(root)} if root else {}),
        **(env or {}),
    }
    cmd = [
        sys.executable,
        "-m",
        "dashboard.serve",  # as harvib dashboard runs it (streamlit run, the pages' imports warmed)
        "run",
        str(app),
        "--server.headless",
        "true",
        "--server.address",
        "127.0.0.1",
        "--server.port",
        str(port),
        "--browser.gatherUsageStats",
        "false",
        "--client.toolbarMode",
        "viewer",
        "--server.fileWatcherType",
        "none",
        *(["--", "--store", str(store)] if store is not None else []),
    ]
    with open(log, "w") as fh:
        proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=fh, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    _PROCESSES[url] = proc
    try:
        _wait_healthy(url, proc)
        yield url
    finally:
        _PROCESSES.pop(url, None)
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


class _Shared:
    """The servers and the browser of one ``sharing()`` block, started on first use."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.stack = contextlib.ExitStack()
        self.servers: dict[tuple, str] = {}
        self.browser = None

    def server(self, store: str | None, env: dict | None) -> str:
        key = (store, tuple(sorted((env or {}).items())))
        if key not in self.servers:
            d = Path(tempfile.mkdtemp(prefix=f"server{len(self.servers)}-", dir=self.folder))
            # run in a folder of its own with HOME there: no user or repository Streamlit config applies
            full = {"HOME": str(d), **(env or {})}
            self.servers[key] = self.stack.enter_context(
                serve_dashboard(store, d / "streamlit.log", cwd=d, env=full)
            )
        return self.servers[key]

    def terminate_servers(self) -> None:
        """SIGTERM to every server at once (each takes about a second to exit); the stack then waits for each."""
        for url in self.servers.values():
            proc = _PROCESSES.get(url)
            if proc is not None and proc.poll() is None:
                proc.terminate()

    def chromium(self):
        if self.browser is None:
            from playwright.sync_api import sync_playwright

            playwright = self.stack.enter_context(sync_playwright())
            self.browser = playwright.chromium.launch(
                executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS
            )
            self.stack.callback(self.browser.close)
        return self.browser


_SHARED: list[_Shared] = []


@contextlib.contextmanager
def sharing(folder: Path):
    """While inside: ``shared_server`` servers and ``browser_page``'s Chromium are started once and reused;
    all are stopped at the end. The servers' logs are under ``folder``."""
    shared = _Shared(Path(folder))
    _SHARED.append(shared)
    try:
        with shared.stack:
            try:
                yield shared
            finally:
                shared.terminate_servers()
    finally:
        _SHARED.remove(shared)


def shared_server(store: str | None = None, *, env: dict | None = None) -> str:
    """URL of the dashboard served with ``-- --store STORE`` (None: none) and ``env`` added to the environment,
    started on first use and shared until the end of the ``sharing()`` block (tests/dashboard/conftest.py).
    Its root folder is the environment's ``HARVIB_ROOT`` (the tests' temporary folder)."""
    if not _SHARED:
        raise RuntimeError("shared_server() outside browser_session.sharing() (tests/dashboard/conftest.py)")
    return _SHARED[-1].server(store, env)


def _settle(page) -> None:
    """Wait until the script run is over: no running icon for two checks in a row."""
    deadline = time.monotonic() + STEP_TIMEOUT_MS / 1000
    quiet = 0
    while quiet < 2:
        if time.monotonic() > deadline:
            raise TimeoutError("the Streamlit script kept running")
        time.sleep(0.4)
        if page.locator(RUNNING).count() == 0:
            quiet += 1
        else:
            quiet = 0
            page.wait_for_selector(RUNNING, state="detached", timeout=STEP_TIMEOUT_MS)


def open_store(page, store: str, *, timeout_ms: int = STEP_TIMEOUT_MS) -> None:
    """Type ``store`` into the sidebar's store box, as a user opens a store, and wait for the page's rerun."""
    none_open = page.get_by_text(NO_STORE)
    was_none = none_open.count() > 0
    box = page.locator('[data-testid="stSidebar"]').get_by_label(STORE_BOX, exact=True)
    box.fill(str(store))
    box.press("Enter")
    if was_none:  # the rerun on the store has begun once the page stops saying that none is open
        none_open.first.wait_for(state="detached", timeout=timeout_ms)
    _settle(page)


@contextlib.contextmanager
def _chromium():
    if _SHARED:
        yield _SHARED[-1].chromium()
        return
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            yield browser
        finally:
            browser.close()


@contextlib.contextmanager
def browser_page(
    url: str, *, plot: bool = False, store: str | None = None, timeout_ms: int = STEP_TIMEOUT_MS
):
    """A headless Chromium page on the dashboard at ``url``, on ``store`` if given (typed into the sidebar's
    store box), its Recordings page drawn (and its first plot when ``plot``) and the script stopped; its
    browser context (or its own browser, outside ``sharing()``) is closed after. ``timeout_ms``: for the first draw."""
    with _chromium() as browser:
        context = browser.new_context(viewport=VIEWPORT)
        try:
            page = context.new_page()
            page.goto(url)
            page.wait_for_selector('h1:has-text("Recordings")', timeout=timeout_ms)
            _settle(page)
            if store is not None:
                open_store(page, store, timeout_ms=timeout_ms)
            if plot:
                page.wait_for_selector('[data-testid="stPlotlyChart"] .main-svg', timeout=timeout_ms)
            _settle(page)
            yield page
        finally:
            context.close()
