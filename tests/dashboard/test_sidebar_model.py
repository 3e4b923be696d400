"""The model file is picked once, in the sidebar (dashboard/sidebar.py), and every model page uses that one."""

from __future__ import annotations

from streamlit.testing.v1 import AppTest

from dashboard.session import Key, Session
from toolkit.model import PAPER_MODEL_PATH

TIMEOUT_S = 120


def _app(page: str, store: str) -> AppTest:
    at = AppTest.from_string(
        f"from dashboard.app import main\nmain(page={page!r})", default_timeout=TIMEOUT_S
    )
    at.session_state["store_path"] = store
    return at


def _renamed(tmp_path, name: str):
    path = tmp_path / f"{name}.toml"
    text = PAPER_MODEL_PATH.read_text(encoding="utf-8")
    assert 'name = "potato-harvester-12dof"' in text
    path.write_text(text.replace('name = "potato-harvester-12dof"', f'name = "{name}"', 1), encoding="utf-8")
    return path


def _text(elements) -> str:
    """Their text as shown: without the escapes and joiners of dashboard.safety.plain (user text as text)."""
    return " ".join(e.value for e in elements).replace("\\", "").replace("\u2060", "")


def _captions(at) -> str:
    return _text(at.caption)


def test_the_model_page_uses_the_sidebars_model_path_and_an_upload_wins(small_store, tmp_path):
    at = _app("model", small_store)
    at.run()
    assert not at.exception
    assert "potato-harvester-12dof:" in _captions(at)  # the default: the paper's model
    at.sidebar.text_input(key="model_path").input(str(_renamed(tmp_path, "by-path"))).run()
    assert not at.exception and at.session_state["_model"].name == "by-path"
    assert "by-path:" in _captions(at) and "potato-harvester-12dof:" not in _captions(at)
    upload = _renamed(tmp_path, "by-upload").read_bytes()
    at.sidebar.file_uploader(key="model_upload").set_value([("up.toml", upload, "application/toml")]).run()
    assert not at.exception and at.session_state["_model"].name == "by-upload"


def test_a_page_without_a_model_says_why(small_store, tmp_path):
    at = _app("optimisation", small_store)
    at.run()
    at.sidebar.text_input(key="model_path").input(str(tmp_path / "none.toml")).run()
    assert not at.exception
    assert "no such model file" in _text(at.sidebar.error)
    assert "No model loaded (" in _text(at.info) and "none.toml: no such model file" in _text(at.info)
    assert not at.button  # nothing to run without a model


def test_every_shared_key_is_named_once():
    keys = [v.key for v in vars(Session).values() if isinstance(v, Key)]
    assert len(keys) == len(set(keys)) >= 10
    assert {"store_path", "recording", "model_simulation", "opt_result", "model_path"} <= set(keys)
