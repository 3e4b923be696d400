"""``python -m dashboard.serve ARGS``: ``streamlit run ARGS``, with a fresh server's first-page work done while the
server starts and between the sessions' script runs (issue 28: the Campaign page's first render at 2000 recordings).

A fresh server's first session paid, on top of what every later session pays (docs/speed.md, fourth session): the
pages' imports (pandas, scipy, matplotlib, the toolkit: 2-3 s of CPU on the 2-core machine), Streamlit's one-off check
whether it runs in a REPL (``inspect.stack()`` of the script thread's deep stack, 0.3 s) and the store's listing for
the run table (0.25 s at 2000 recordings). A background thread does them as soon as Streamlit's runtime exists:

1. that check, then :data:`FIRST`: what every page's first run imports;
2. the listing of the store given on the command line (``cache.list_recordings``, shared by every session);
3. once a first session's script run is over (or :data:`FIRST_SESSION_WAIT_S` passed without one), :data:`STEPS`
   and every page module, one import at a time, each started only after the server was idle for :data:`QUIET_S`:
   no session's script ran and its other threads used under :data:`IDLE_SHARE` of a core (Python runs one thread
   at a time: an import beside a script run, or beside the server sending a browser the code of the elements it
   draws, slows them as much; a browser drawing a page asks for more code after pauses of up to a second);
4. ``gc.freeze()`` after 2 and after 3: the modules' objects are left out of the full collection Streamlit runs after
   every script run (0.11-0.14 s each with every page's libraries loaded, and again every later run).

The navigation (dashboard/app.py) imports a page's module when the page runs, so a first page waits for its own
libraries only. (Importing everything before Streamlit starts was measured too: the server answered 2.5 s later and
every later session took 0.5 s more.) A module that fails to import here fails again, with its message, on its page.
"""

from __future__ import annotations

import dataclasses
import gc
import importlib
import os
import pkgutil
import sys
import threading
import time

# what every page's first run imports beyond the server's own (seen with sys.modules): the app and its sidebar, the
# tables, the tables' serialisation and the charts, Streamlit's navigation icons and magic
FIRST = ("dashboard.app", "pandas", "pyarrow", "plotly.graph_objects", "streamlit.material_icon_names",
         "streamlit.runtime.scriptrunner.magic_funcs")  # fmt: skip
# the large libraries of some pages, in steps of 0.1-0.3 s of CPU (scipy.signal for Spectra and Model, matplotlib and
# reportlab for Report) so that a session arriving meanwhile waits for one step at most; then every page module
STEPS = ("scipy.linalg", "scipy.special", "scipy.fft", "scipy.sparse", "scipy.optimize", "scipy.interpolate",
         "scipy.stats", "scipy.signal", "matplotlib", "matplotlib.figure", "matplotlib.backends.backend_pdf",
         "reportlab.platypus")  # fmt: skip
SCRIPT_THREAD = "ScriptRunner.scriptThread"  # Streamlit's name of the thread a session's script runs in
MAX_WAIT_S = 30.0  # a script running longer than this (an optimisation) no longer holds the warm-up back
# how long the pages' libraries wait for a first session (harvib dashboard --browser opens one)
FIRST_SESSION_WAIT_S = 10.0
QUIET_S = 1.0  # an import starts after the rest of the server used under IDLE_SHARE of a core for this long
IDLE_SHARE = 0.05
SAMPLE_S = 0.05  # how often the warm-up looks


@dataclasses.dataclass
class Warmed:
    """What :func:`warm_up` did: page modules that failed to import, the store it listed (None: none given or not
    readable) and its runs, the seconds it waited (for a first session, for the server to be idle), and the objects
    ``gc.freeze`` froze."""

    failed: list[str]
    listed: str | None = None
    runs: int = 0
    waited_s: float = 0.0
    frozen: int = 0


def script_running() -> bool:
    """Whether a session's script is running in this process (Streamlit runs each in a thread of its own)."""
    return any(t.name.startswith(SCRIPT_THREAD) for t in threading.enumerate())


def others_cpu_s() -> float:
    """CPU seconds used so far by this process's other threads alive now (each thread's CPU clock; 0 where the
    platform has none)."""
    me = threading.get_ident()
    total = 0.0
    for t in threading.enumerate():
        if t.ident is not None and t.ident != me:
            try:
                total += time.clock_gettime(time.pthread_getcpuclockid(t.ident))
            except (AttributeError, OSError):  # no per-thread clock here, or the thread has just ended
                pass
    return total


class Quiet:
    """Whether the server has been idle for a while: :meth:`wait` returns once no session's script ran and the
    other threads of the process (the server answering a browser, a script) used under :data:`IDLE_SHARE` of a core
    for ``quiet_s`` (the warm-up's own CPU is not counted)."""

    def __init__(self) -> None:
        self.t = time.monotonic()
        self.cpu = others_cpu_s()
        self.busy_at = self.t

    def sample(self) -> bool:
        """Look now; whether the server was busy since the last look."""
        t, cpu = time.monotonic(), others_cpu_s()
        busy = script_running() or cpu - self.cpu > IDLE_SHARE * (t - self.t)
        self.t, self.cpu = t, cpu
        if busy:
            self.busy_at = t
        return busy

    def wait(self, quiet_s: float = QUIET_S, max_wait_s: float = MAX_WAIT_S) -> float:
        """Until the server has been idle for ``quiet_s`` (at most ``max_wait_s``); the seconds waited."""
        t0 = time.monotonic()
        self.sample()
        while time.monotonic() - self.busy_at < quiet_s and time.monotonic() - t0 < max_wait_s:
            time.sleep(SAMPLE_S)
            self.sample()
        return time.monotonic() - t0


def after_first_run(max_wait_s: float = FIRST_SESSION_WAIT_S) -> float:
    """Wait until a session's script has run and stopped (at most ``max_wait_s``); the seconds waited."""
    t0 = time.monotonic()
    seen = False
    while time.monotonic() - t0 < max_wait_s:
        running = script_running()
        if seen and not running:
            break
        seen = seen or running
        time.sleep(SAMPLE_S / 2)
    return time.monotonic() - t0


def _import(name: str) -> bool:
    try:
        importlib.import_module(name)
    except Exception:  # noqa: BLE001 -- a page reports its own import error when it is opened
        return False
    return True


def page_modules() -> list[str]:
    """Every module under ``dashboard/views``, the navigation's pages first in their order."""
    import dashboard.views
    from dashboard.app import PAGES

    names = [m for m, *_ in PAGES]
    return [f"dashboard.views.{n}" for n in names + sorted(
        i.name for i in pkgutil.iter_modules(dashboard.views.__path__) if i.name not in names)]  # fmt: skip


def warm_imports() -> list[str]:
    """Import :data:`FIRST`, :data:`STEPS` and every page module now (no waiting); the page modules that failed."""
    for name in (*FIRST, *STEPS):
        _import(name)
    return [m.rsplit(".", 1)[1] for m in page_modules() if not _import(m)]


def _streamlit_once() -> None:
    """Streamlit's one-off check on the first element of the process (whether it runs in a REPL: ``inspect.stack()``,
    0.3 s from a script thread's deep stack, a few ms here)."""
    from streamlit import delta_generator

    check = getattr(delta_generator, "_maybe_print_use_warning", None)
    if check is not None:
        check()


def list_store(store: str | None) -> tuple[str | None, int]:
    """``cache.list_recordings`` of the store given on the command line, as a session opens it (the path resolved
    under the root folder): (its path, its runs), or (None, 0) when none is given or it cannot be listed (the page
    says why)."""
    from dashboard import cache, safety
    from harvib.base.errors import HarvibError

    if not store:
        return None, 0
    try:
        path = safety.resolve_store(store)
        if not os.path.exists(path):
            return None, 0
        return path, len(cache.list_recordings(path))
    except (HarvibError, OSError):
        return None, 0


def warm_up(
    store: str | None,
    first_session_wait_s: float = FIRST_SESSION_WAIT_S,
    quiet_s: float = QUIET_S,
    max_wait_s: float = MAX_WAIT_S,
) -> Warmed:
    """Steps 1-4 of the module's docstring, in this thread; ``store`` as ``state.initial_store_path()`` gives it."""
    _streamlit_once()
    for name in FIRST:
        _import(name)
    listed, runs = list_store(store)
    gc.freeze()  # before a first session's script run
    out = Warmed(failed=[], listed=listed, runs=runs, waited_s=after_first_run(first_session_wait_s))
    quiet = Quiet()
    for name in (*STEPS, *page_modules()):
        out.waited_s += quiet.wait(quiet_s, max_wait_s)
        if not _import(name) and name.startswith("dashboard."):
            out.failed.append(name.rsplit(".", 1)[1])
    out.waited_s += quiet.wait(quiet_s, max_wait_s)
    gc.freeze()
    out.frozen = gc.get_freeze_count()
    return out


def _warm_once_serving(timeout_s: float = 60.0) -> Warmed | None:
    """Wait for Streamlit's runtime (the pages' caches register with it; ``sys.argv`` is the script's), then
    :func:`warm_up` with the store of the command line; one line on stderr says what it did."""
    from streamlit import runtime

    t0 = time.monotonic()
    while not runtime.exists():
        if time.monotonic() - t0 > timeout_s:
            return None
        time.sleep(0.02)
    from dashboard import state

    out = warm_up(state.initial_store_path())
    print(f"harvib: pages warmed in {time.monotonic() - t0:.1f} s ({out.waited_s:.1f} s of it waiting for sessions)"
          + (f", {out.listed} listed ({out.runs} runs)" if out.listed else "")
          + (f"; page modules that failed to import (their pages say why): {', '.join(out.failed)}"
             if out.failed else ""), file=sys.stderr, flush=True)  # fmt: skip
    return out


def main() -> int:
    threading.Thread(target=_warm_once_serving, name="harvib-warm-up", daemon=True).start()
    from streamlit.web import cli

    sys.argv = ["streamlit", *sys.argv[1:]]
    return cli.main()


if __name__ == "__main__":
    sys.exit(main())
