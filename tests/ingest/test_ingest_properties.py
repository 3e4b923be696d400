"""Property test: mutated and truncated exports are read or refused with IngestError, never anything else,
and a refused ingest leaves the store byte-for-byte unchanged."""

from __future__ import annotations

import hashlib
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ingest_helpers import START, xyz_channels

from ingest import IngestError, IngestWarning, Recording, Store, read_file
from ingest.writers import write_dasylab_asc, write_dhdas_mat, write_dhdas_txt, write_dhdas_uff

pytestmark = pytest.mark.filterwarnings("ignore::ingest.errors.IngestWarning")  # checked via .warnings

CHANS = xyz_channels(60, seed=3)


def _export(tmp_path_factory, kind: str) -> bytes:
    path = tmp_path_factory.mktemp("src") / f"x.{kind.split('-')[0]}"
    if kind == "txt-zh":
        write_dhdas_txt(path, CHANS, 1000.0, START)
    elif kind == "txt-stats":
        write_dhdas_txt(path, CHANS[:1], 1280.0, START, language="en", statistics=True, encoding="gb18030")
    elif kind == "txt-abs":
        write_dhdas_txt(path, CHANS, 1000.0, START, time_column="absolute", delimiter=";", decimal_comma=True)
    elif kind == "asc":
        write_dasylab_asc(path, CHANS, 1000.0, START)
    elif kind == "uff":
        write_dhdas_uff(path, CHANS, 1000.0, START)
    elif kind == "mat":
        write_dhdas_mat(path, CHANS, 1000.0)
    return path.read_bytes()


KINDS = ["txt-zh", "txt-stats", "txt-abs", "asc", "uff", "mat"]


@st.composite
def mutations(draw, size: int):
    """A list of edits: truncate, delete a span, insert bytes, overwrite a byte, duplicate or drop a line."""
    ops = []
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["truncate", "delete", "insert", "byte", "dupline", "dropline"]))
        at = draw(st.integers(0, max(size - 1, 0)))
        if op == "delete":
            ops.append((op, at, draw(st.integers(1, 40))))
        elif op == "insert":
            ops.append((op, at, draw(st.sampled_from([b"\t", b";", b"\r\n", b"NaN", b"abc", b"-", b"1e999", b"\xff\xfe",
                                                       b"\x00", b"\xe2\x80", "：".encode(), b"[", b"    -1\n"]))))
        else:
            ops.append((op, at, draw(st.integers(0, 255))))
    return ops


def apply(data: bytes, ops) -> bytes:
    for op, at, arg in ops:
        at = min(at, len(data))
        if op == "truncate":
            data = data[:at]
        elif op == "delete":
            data = data[:at] + data[at + arg :]
        elif op == "insert":
            data = data[:at] + arg + data[at:]
        elif op == "byte" and data:
            i = min(at, len(data) - 1)
            data = data[:i] + bytes([arg]) + data[i + 1 :]
        elif op in ("dupline", "dropline"):
            lines = data.split(b"\n")
            i = at % max(len(lines), 1)
            if op == "dupline":
                lines.insert(i, lines[i])
            elif len(lines) > 1:
                del lines[i]
            data = b"\n".join(lines)
    return data


@pytest.mark.parametrize("kind", KINDS + ["txt-zh-ranges"])
def test_mutated_exports_are_read_or_refused_cleanly(tmp_path_factory, kind, monkeypatch):
    if kind.endswith("-ranges"):  # the streaming path, in byte ranges of a few rows
        import ingest.table

        monkeypatch.setattr(ingest.table, "WHOLE_READ_BYTES", 0)
        monkeypatch.setattr(ingest.table, "RANGE_BYTES", 150)
        kind = kind.removesuffix("-ranges")
    original = _export(tmp_path_factory, kind)
    work = tmp_path_factory.mktemp("work")
    store = Store(work / "c.h5")
    store.write_recording(read_file(_write(work / f"good.{kind[:3]}", original)))
    with open(work / "c.h5", "rb") as fh:
        before = hashlib.sha256(fh.read()).hexdigest()
    outcomes = {"read": 0, "refused": 0}

    @settings(max_examples=60, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
    @given(ops=mutations(len(original)))
    def check(ops):
        path = _write(work / f"mutant.{kind[:3]}", apply(original, ops))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IngestWarning)
            try:
                rec = read_file(path, fs=1280.0 if kind == "txt-stats" else None)  # as its header says
            except IngestError as exc:
                assert exc.path.endswith(f"mutant.{kind[:3]}") and str(exc)
                outcomes["refused"] += 1
                try:
                    with store.batch() as batch:
                        batch.write_recording(read_file(work / f"good.{kind[:3]}"), name="again")
                        raise exc  # an ingest that fails after a good file: nothing may stay
                except IngestError:
                    pass
                with open(work / "c.h5", "rb") as fh:
                    assert hashlib.sha256(fh.read()).hexdigest() == before
                return
        assert isinstance(rec, Recording) and rec.n_samples >= 1 and rec.fs > 0
        outcomes["read"] += 1

    check()
    assert outcomes["refused"] > 0  # the mutations do reach the error paths


def _write(path, data: bytes):
    with open(path, "wb") as fh:
        fh.write(data)
    return path
