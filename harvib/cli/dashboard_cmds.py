"""``harvib dashboard [STORE.h5]``: start the Streamlit dashboard bound to localhost."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

from harvib.base.errors import HarvibError

# Found without importing the package (streamlit is loaded only by the server process).
APP_PATH = Path(importlib.util.find_spec("dashboard").origin).parent / "app.py"


def streamlit_command(store: str | None, *, port: int = 8501, address: str = "127.0.0.1",
                      headless: bool = False) -> list[str]:
    """The ``streamlit run`` command line for the dashboard (the store is passed after ``--``)."""
    cmd = [sys.executable, "-m", "streamlit", "run", str(APP_PATH),
           "--server.address", address, "--server.port", str(port),
           "--server.headless", "true" if headless else "false",
           "--browser.gatherUsageStats", "false", "--client.toolbarMode", "viewer"]
    if store:
        cmd += ["--", "--store", os.path.abspath(store)]
    return cmd


def run_dashboard(args) -> int:
    store = args.store
    if store is not None and not os.path.exists(store):
        raise HarvibError(f"{store}: no such store file (create one with harvib ingest FILE --store {store})")
    if not APP_PATH.exists():
        raise HarvibError(f"{APP_PATH}: the dashboard app is missing from this installation")
    cmd = streamlit_command(store, port=args.port, address=args.address, headless=args.headless)
    env = dict(os.environ)
    if store:
        env["HARVIB_STORE"] = os.path.abspath(store)
    print(f"harvib dashboard: http://{args.address}:{args.port}  (Ctrl-C to stop)", file=sys.stderr)
    try:
        return subprocess.call(cmd, env=env)
    except KeyboardInterrupt:
        return 0


def register(sub) -> None:
    p = sub.add_parser("dashboard", help="start the Streamlit dashboard on localhost",
                       description="Start the browser dashboard (streamlit run dashboard/app.py) on localhost.")
    p.add_argument("store", nargs="?", default=None, metavar="STORE.h5", help="campaign store to open")
    p.add_argument("--port", type=int, default=8501, help="local port (default 8501)")
    p.add_argument("--address", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1: only this machine can connect)")
    p.add_argument("--headless", action="store_true", help="do not open a browser window")
    p.set_defaults(func=run_dashboard)
