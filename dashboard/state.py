"""Dashboard state: which store is open, uploads ingested into it, cached reads, error display.

The store path comes, in this order, from the sidebar text box (kept in ``st.session_state``),
the command line (``streamlit run dashboard/app.py -- --store PATH``), or the ``HARVIB_STORE``
environment variable (set by ``harvib dashboard``). Uploaded DHDAS exports are ingested into the
open store, or into a store in a temporary folder when none is open.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import streamlit as st

from dashboard import cache, safety
from dashboard.session import Session, session
from harvib.base.errors import HarvibError

ENV_STORE = "HARVIB_STORE"


def store_path_from_argv(argv: Sequence[str] | None = None) -> str | None:
    """The ``--store PATH`` given after ``--`` to ``streamlit run``, if any."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--store", default=None)
    ns, _ = parser.parse_known_args(list(sys.argv[1:] if argv is None else argv))
    return ns.store


def initial_store_path() -> str:
    """Store path before the user typed one: command line, then ``HARVIB_STORE``, else empty."""
    return store_path_from_argv() or os.environ.get(ENV_STORE, "") or ""


def current_store() -> str | None:
    """The store path the user chose, made absolute under the root folder (may not exist yet: pages check it).

    ``HarvibError`` if it lies outside the root folder (``dashboard.safety.resolve_store``)."""
    if not Session.store_path.is_set():
        session.store_path = initial_store_path()
    path = (session.store_path or "").strip()
    if not path:
        return None
    return safety.resolve_store(path, also_allowed=(session.upload_store or "",))


def allowed_store() -> str | None:
    """``current_store()``, or None when it lies outside the root folder (``open_store`` says why)."""
    try:
        return current_store()
    except HarvibError:
        return None


# -------------------------------------------------------------------------------- errors
@contextlib.contextmanager
def shown_errors(what: str = "") -> Iterator[None]:
    """Show any error raised inside as an ``st.error`` message instead of a traceback."""
    try:
        yield
    except HarvibError as exc:
        st.error(safety.plain(f"{what + ': ' if what else ''}{exc}"))
    except (ValueError, OSError, KeyError, TypeError, RuntimeError, ArithmeticError) as exc:
        st.error(safety.plain(f"{what + ': ' if what else ''}{type(exc).__name__}: {exc}"))


# -------------------------------------------------------------------------------- uploads
@dataclass(frozen=True)
class IngestOutcome:
    """What happened to one uploaded file: the store name it got, or the error message."""

    filename: str
    ok: bool
    message: str
    name: str | None = None
    warnings: tuple[str, ...] = ()


def ingest_bytes(
    files: Sequence, store_path: str | os.PathLike, *, fs: float | None = None
) -> list[IngestOutcome]:
    """Ingest uploaded exports into the store as ``harvib ingest --keep-going`` does: every good file is
    stored (one commit), every bad file gives its message, not an exception.

    ``files`` are uploads (``name``/``size``/``read``, as Streamlit's) or ``(filename, bytes)`` pairs. They
    are copied to disk in blocks under short safe names in a temporary folder (format sniffing reads the
    name and the content), within ``safety.UPLOAD_TOTAL_MB``, and read one at a time with
    ``ingest.read_file``; the recording is named after the uploaded file's stem and records the uploaded file's
    name (not the temporary copy's path) as its source. Sessions of one server
    queue on ``safety.WRITE_LOCK``.
    """
    import ingest

    out: list[IngestOutcome] = []
    with tempfile.TemporaryDirectory(prefix="harvib-upload-") as tmp:
        saved = safety.save_uploads(files, tmp)
        with safety.WRITE_LOCK:
            store = ingest.Store(store_path)
            with store.batch() as batch:
                _ingest_saved(saved, batch, store, fs, tmp, out)
    cache.list_recordings.clear()
    return out


def _ingest_saved(saved, batch, store, fs, tmp: str, out: list[IngestOutcome]) -> None:
    """Read each saved upload and write it into ``batch``; a bad one becomes its message in ``out``."""
    import ingest

    for upload in saved:
        safe, path = upload.path.name, upload.path
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                # the source is the file the user uploaded, not the temporary copy it was read from
                rec = replace(ingest.read_file(path, fs=fs), source_path=upload.filename)
                result = batch.write_recording(rec, name=Path(safe).stem)
        except HarvibError as exc:
            out.append(IngestOutcome(upload.filename, False, str(exc).replace(str(tmp) + os.sep, "")))
            continue
        except Exception as exc:  # noqa: BLE001 - any unreadable upload becomes a message, not a traceback
            out.append(
                IngestOutcome(
                    upload.filename, False, f"{upload.filename}: cannot be read ({type(exc).__name__}: {exc})"
                )
            )
            continue
        notes = tuple(str(w.message) for w in caught) + tuple(store.notes)
        store.notes.clear()
        out.append(IngestOutcome(upload.filename, True, result.message, result.name, notes))


def upload_store_path() -> str:
    """A store in a temporary folder for uploads made while no store is open (one per session)."""
    if session.upload_store is None:
        session.upload_store = str(Path(tempfile.mkdtemp(prefix="harvib-dashboard-")) / "uploads.h5")
    return session.upload_store


# -------------------------------------------------------------------------------- selections shared by pages
def open_store() -> str | None:
    """The open store if it exists and is readable, else None after saying why on the page."""
    try:
        path = current_store()
    except HarvibError as exc:
        st.error(safety.plain(exc))
        return None
    if path is None:
        st.info("No store open. Type a store path in the sidebar, or upload DHDAS exports there.")
        return None
    if not os.path.exists(path):
        st.error(
            safety.plain(
                f"{path}: no such store file. Check the path in the sidebar, or upload exports to create it."
            )
        )
        return None
    try:
        cache.list_recordings(path)
    except HarvibError as exc:
        st.error(safety.plain(exc))
        return None
    return path


def select_recording(store: str, *, key_suffix: str = "", samples: bool = True) -> tuple[str, object] | None:
    """Recording picker shared by all pages (the choice is remembered across pages and store changes): the
    name and the ``Recording``, or without ``samples`` its ``RecordingHeader`` (nothing of an hour is read)."""
    from dashboard import choices

    rows = cache.list_recordings(store)
    if not rows:
        st.warning(
            safety.plain(f"{store}: the store holds no recordings yet; upload exports in the sidebar.")
        )
        return None
    names = [r["name"] for r in rows]
    key = f"recording_select{key_suffix}"
    if key not in st.session_state and session.recording in names:
        st.session_state[key] = session.recording
    choices.restore(key, names, names[0])
    name = st.selectbox("Recording", names, key=key)
    choices.remember(key, names)
    session.recording = name
    return name, cache.read_recording(store, name) if samples else cache.recording_header(store, name)


def default_channel(rec) -> str:
    """The channel a page shows first: the Z axis, else the first channel."""
    z = [c.name for c in rec.channels if c.axis == "Z"]
    return z[0] if z else rec.channel_names[0]


def same_axis(rec, wanted) -> list[str]:
    """The channels of ``rec`` for the channel names ``wanted`` (chosen on another recording): a name ``rec``
    has stays; another goes to ``rec``'s only channel on the axis it had (``Y`` -> ``1-02`` when that is
    rec's Y), and is dropped when there is none. Names are kept in order, without repeats."""
    axes = session.channel_axes
    names = list(rec.channel_names)
    out: list[str] = []
    for w in wanted or []:
        on_axis = [c.name for c in rec.channels if axes.get(w) and c.axis == axes.get(w)]
        hit = w if w in names else (on_axis[0] if len(on_axis) == 1 else None)
        if hit is not None and hit not in out:
            out.append(hit)
    return out


def learn_axes(rec) -> None:
    """Remember the axis of each channel of ``rec`` (for ``same_axis`` on the next recording)."""
    session.channel_axes = {**session.channel_axes, **{c.name: c.axis for c in rec.channels if c.axis}}


def select_channel(rec, *, label: str = "Channel", key: str = "channel_select") -> str:
    """Channel picker (default: the channel last chosen on any page, else the channel on its axis, else the Z
    axis, else the first)."""
    from dashboard import choices

    names = list(rec.channel_names)
    if st.session_state.get(key) not in names and session.channel in names:
        st.session_state[key] = session.channel
    wanted = choices.last(key) or session.channel
    if wanted is not None and wanted not in names and same_axis(rec, [wanted]):
        st.session_state[key] = same_axis(rec, [wanted])[0]  # another recording: the channel on the same axis
    learn_axes(rec)
    choices.restore(key, names, default_channel(rec))
    choice = st.selectbox(label, names, key=key)
    choices.remember(key, names)
    session.channel = choice
    return choice


def select_store_recording(*, samples: bool = True) -> tuple[str, str, object] | None:
    """(store, recording name, Recording, or without ``samples`` its header) from the shared pickers; None,
    said on the page, when one is missing."""
    store = open_store()
    if store is None:
        return None
    picked = select_recording(store, samples=samples)
    if picked is None:
        return None
    return store, *picked


def select_store_recording_channel(*, label: str = "Channel", samples: bool = True):
    """(store, recording name, Recording or its header, channel name) from the shared pickers; None when one
    is missing."""
    picked = select_store_recording(samples=samples)
    if picked is None:
        return None
    store, name, rec = picked
    return store, name, rec, select_channel(rec, label=label)


def selected_window(store: str, name: str, duration_s: float) -> tuple[float, float]:
    """The analysis window chosen on the Recordings page (the whole record by default)."""
    return session.window(store, name) or (0.0, float(duration_s))
