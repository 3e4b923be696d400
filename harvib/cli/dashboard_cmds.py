"""``harvib dashboard [STORE.h5]``: start the Streamlit dashboard bound to localhost.

- Streamlit runs as a child that gets SIGTERM/SIGINT/SIGHUP forwarded; this command waits for it, so
  stopping ``harvib dashboard`` (systemd, docker, a terminal) stops the server and frees the port. A signal
  that cannot be forwarded (``kill -9``) still ends the server: on Linux the child asks the kernel for a
  parent-death signal (``prctl(PR_SET_PDEATHSIG, SIGTERM)``), so it gets SIGTERM when this command dies.
- The server is always headless: Streamlit never shows its first-run e-mail prompt, and the browser is
  opened by this command only with ``--browser``.
- Stores are opened only under the root folder (``--root``; default the folder of the store given on the
  command line, else the current folder).
- Binding to an address other than loopback needs ``--allow-remote`` and prints that there is no
  authentication.
"""

from __future__ import annotations

import ipaddress
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

from harvib.base.errors import HarvibError

ENV_ROOT = "HARVIB_ROOT"  # read by dashboard.state: stores are opened only under this folder
# Largest upload (MB) per file; the readers handle it within their memory bound (ingest/README.md).
UPLOAD_LIMIT_MB = 200
FORWARDED = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)


def app_path() -> Path:
    import dashboard

    return Path(dashboard.__file__).resolve().parent / "app.py"


def streamlit_command(store: str | None, *, port: int = 8501, address: str = "127.0.0.1") -> list[str]:
    """The ``streamlit run`` command line for the dashboard (the store is passed after ``--``), through
    ``dashboard.serve`` (the pages' imports done while the server starts).

    The server is always headless: no e-mail prompt, no browser of its own."""
    cmd = [
        sys.executable,
        "-m",
        "dashboard.serve",
        "run",
        str(app_path()),
        "--server.address",
        address,
        "--server.port",
        str(port),
        "--server.headless",
        "true",
        "--server.maxUploadSize",
        str(UPLOAD_LIMIT_MB),
        "--browser.gatherUsageStats",
        "false",
        "--client.toolbarMode",
        "viewer",
    ]
    if store:
        cmd += ["--", "--store", os.path.abspath(store)]
    return cmd


def is_loopback(address: str) -> bool:
    if address == "localhost":
        return True
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:
        return False


def under_root(path: str, root: str) -> bool:
    """True if ``path`` (symlinks resolved) lies inside the folder ``root``."""
    real, top = os.path.realpath(path), os.path.realpath(root)
    return os.path.commonpath([real, top]) == top


def _open_browser_when_up(url: str, port: int, address: str, child: subprocess.Popen) -> None:
    import socket
    import time
    import webbrowser

    host = "127.0.0.1" if address in ("0.0.0.0", "::", "") else address
    for _ in range(300):
        if child.poll() is not None:
            return
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
            s.settimeout(0.2)
            if s.connect_ex((host, port)) == 0:
                webbrowser.open(url)
                return
        time.sleep(0.1)


def run_dashboard(args) -> int:
    store = args.store
    # a store named on the command line is the user's choice: its folder is the natural root
    default_root = (
        os.path.dirname(os.path.realpath(store))
        if store is not None and os.path.exists(store)
        else os.getcwd()
    )
    root = os.path.abspath(args.root or default_root)
    if not os.path.isdir(root):
        raise HarvibError(f"--root {args.root}: no such folder")
    if store is not None and not os.path.exists(store):
        raise HarvibError(f"{store}: no such store file (create one with harvib ingest FILE --store {store})")
    if store is not None and not under_root(store, root):
        raise HarvibError(
            f"{store}: outside the dashboard's root folder {root}; the dashboard opens stores only "
            "under it (give --root FOLDER holding the store, or start it from that folder)"
        )
    if not is_loopback(args.address) and not args.allow_remote:
        raise HarvibError(
            f"--address {args.address}: not a loopback address; the dashboard has no authentication, "
            "so anyone who can reach the port can read the stores under the root and write to them. "
            "Add --allow-remote to bind it anyway"
        )
    if not app_path().exists():
        raise HarvibError(f"{app_path()}: the dashboard app is missing from this installation")
    cmd = streamlit_command(store, port=args.port, address=args.address)
    env = dict(os.environ, **{ENV_ROOT: root})
    if store:
        env["HARVIB_STORE"] = os.path.abspath(store)
    url = f"http://{args.address if ':' not in args.address else f'[{args.address}]'}:{args.port}"
    if not is_loopback(args.address):
        print(
            f"harvib dashboard: WARNING: listening on {args.address}, and there is no authentication: anyone who "
            f"can reach port {args.port} can read and change the stores under {root}",
            file=sys.stderr,
        )
    print(f"harvib dashboard: {url}  (stores under {root}; Ctrl-C to stop)", file=sys.stderr)
    return run_forwarding_signals(
        cmd, env, browser_url=url if args.browser else None, port=args.port, address=args.address
    )


PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with_parent(parent_pid: int):
    """A ``preexec_fn`` that makes the child get SIGTERM when its parent dies, whatever killed it (Linux
    ``prctl(PR_SET_PDEATHSIG)``; kept across ``exec``). None where there is no prctl (the forwarding of
    SIGTERM/SIGINT/SIGHUP still works there)."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        prctl = libc.prctl
    except (OSError, AttributeError):
        return None

    def arm() -> None:  # runs in the child between fork and exec: only async-signal-safe calls
        prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before the request took effect
            os.kill(os.getpid(), signal.SIGTERM)

    return arm


def run_forwarding_signals(
    cmd: list[str], env: dict, *, browser_url: str | None = None, port: int = 0, address: str = "127.0.0.1"
) -> int:
    """Run ``cmd``, pass SIGTERM/SIGINT/SIGHUP on to it and wait for it to end; its exit code (0 when stopped)."""
    child = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent(os.getpid()))
    previous = {}

    def forward(signum, _frame) -> None:
        if child.poll() is None:
            child.send_signal(signum)

    for sig in FORWARDED:
        previous[sig] = signal.signal(sig, forward)
    try:
        if browser_url:
            threading.Thread(
                target=_open_browser_when_up, args=(browser_url, port, address, child), daemon=True
            ).start()
        while True:
            try:
                code = child.wait()
                break
            except KeyboardInterrupt:  # pragma: no cover - SIGINT is handled by forward()
                forward(signal.SIGINT, None)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0 if code in (0, -signal.SIGTERM, -signal.SIGINT, -signal.SIGHUP) else code


def register(sub) -> None:
    p = sub.add_parser(
        "dashboard",
        help="start the Streamlit dashboard on localhost",
        description="Start the browser dashboard (streamlit run dashboard/app.py) on localhost. "
        "It opens stores only under the root folder.",
    )
    p.add_argument("store", nargs="?", default=None, metavar="STORE.h5", help="campaign store to open")
    p.add_argument("--port", type=int, default=8501, help="local port (default 8501)")
    p.add_argument(
        "--address",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1: only this machine can connect)",
    )
    p.add_argument(
        "--allow-remote",
        action="store_true",
        help="allow an --address other than loopback (there is no authentication)",
    )
    p.add_argument(
        "--root",
        default=None,
        metavar="DIR",
        help="open stores only under this folder (default: the folder of STORE.h5 when given, "
        "else the current folder)",
    )
    p.add_argument("--browser", action="store_true", help="open a browser window once the server is up")
    p.add_argument("--headless", action="store_true", help=argparse_suppress())
    p.set_defaults(func=run_dashboard)


def argparse_suppress() -> str:
    import argparse

    return argparse.SUPPRESS  # kept so that old command lines still parse; the server is always headless
