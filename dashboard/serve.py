"""``python -m dashboard.serve ARGS``: ``streamlit run ARGS`` with the pages' libraries imported while the server
starts, so that the first page a user opens does not pay them.

Streamlit imports a page's modules on the first script run of the first session: pandas, plotly, pyarrow,
scipy and the toolkit, 1.5-2.5 s of CPU on the 2-core machine (issue 28: the Campaign page's first render at
2000 recordings). Here a background thread imports every module under ``dashboard/views`` (and through them
what they use) and :data:`LAZY` as soon as Streamlit's runtime exists, while the server binds its port; a
session that starts before it is done waits on Python's per-module import lock for the rest only. (Importing
them before Streamlit starts was measured too: the first page alone was drawn 3.8-4.0 s after its request
instead of 4.2-5.3 s, but the server answered 2.5 s later, and every later session took 0.5 s more.) A
module that fails to import here fails again, with its message, where the page imports it.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import threading

# what a first script run still imports after the page modules (seen with sys.modules): the tables'
# serialisation, the charts, and Streamlit's navigation icons and magic
LAZY = ("pyarrow", "plotly.graph_objects", "streamlit.material_icon_names",
        "streamlit.runtime.scriptrunner.magic_funcs")  # fmt: skip


def warm_imports() -> list[str]:
    """Import the dashboard's page modules and :data:`LAZY`; the names of the page modules that failed (their
    pages will say why; a library of ``LAZY`` that is missing is imported, and reported, where it is used)."""
    import dashboard.views

    failed = []
    for info in pkgutil.iter_modules(dashboard.views.__path__):
        try:
            importlib.import_module(f"dashboard.views.{info.name}")
        except Exception:  # noqa: BLE001 -- the page reports its own import error when it is opened
            failed.append(info.name)
    for name in LAZY:
        try:
            importlib.import_module(name)
        except ImportError:
            pass
    return failed


def _warm_once_serving(timeout_s: float = 60.0) -> None:
    """Wait for Streamlit's runtime (the pages' caches register with it), then :func:`warm_imports`."""
    import time

    from streamlit import runtime

    deadline = time.monotonic() + timeout_s
    while not runtime.exists():
        if time.monotonic() > deadline:
            return
        time.sleep(0.02)
    warm_imports()


def main() -> int:
    threading.Thread(target=_warm_once_serving, name="harvib-warm-imports", daemon=True).start()
    from streamlit.web import cli

    sys.argv = ["streamlit", *sys.argv[1:]]
    return cli.main()


if __name__ == "__main__":
    sys.exit(main())
