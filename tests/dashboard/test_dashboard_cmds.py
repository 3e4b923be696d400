"""``harvib dashboard``: the streamlit command it builds, and a missing store is a clear exit-2 error."""

from harvib.cli import dashboard_cmds
from harvib.cli.main import main


def test_command_binds_localhost_and_passes_the_store(tmp_path):
    store = tmp_path / "c.h5"
    cmd = dashboard_cmds.streamlit_command(str(store), port=8765)
    assert cmd[1:4] == ["-m", "dashboard.serve", "run"]
    assert cmd[4].endswith("dashboard/app.py") and dashboard_cmds.app_path().exists()
    assert cmd[cmd.index("--server.address") + 1] == "127.0.0.1"
    assert cmd[cmd.index("--server.port") + 1] == "8765"
    assert cmd[-3:] == ["--", "--store", str(store)]
    assert "--" not in dashboard_cmds.streamlit_command(None)


def test_missing_store_exits_2_with_the_path(tmp_path, capsys):
    missing = tmp_path / "none.h5"
    assert main(["dashboard", str(missing)]) == 2
    err = capsys.readouterr().err
    assert str(missing) in err and "no such store" in err


def test_the_server_wrapper_imports_every_page_and_runs_streamlits_cli():
    """dashboard.serve: every page module imports in its warm-up (none fails), and the wrapper hands its
    arguments to Streamlit's own command line (``--version`` answers as ``streamlit --version`` does)."""
    import subprocess
    import sys

    code = (
        "import sys, dashboard.serve as s; failed = s.warm_imports(); "
        "print(failed, sorted(m for m in sys.modules if m.startswith('dashboard.views.')))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    failed, _, modules = out.stdout.partition("] ")
    assert failed == "[", out.stdout
    assert "dashboard.views.campaign" in modules and "dashboard.views.recordings" in modules
    version = subprocess.run([sys.executable, "-m", "dashboard.serve", "--version"], capture_output=True,
                             text=True, timeout=120, check=True)  # fmt: skip
    assert version.stdout.startswith("Streamlit, version")
