"""The dashboard on crafted sample files (issue 29): a chunk bomb and a chunk that inflates short, read through
the store's fast read path, end in an error message on the page naming the recording and the channel, never a
Streamlit exception, an 8 TiB allocation or a crashed server (SIGSEGV in HDF5); a sentinel beside the store is
unchanged."""

from __future__ import annotations

import hashlib
import json
import zlib

import h5py
import pytest
from dashboard_helpers import build_store
from test_dashboard_pages import no_exception, page_app, txt

from ingest.store import check as store_check


def _craft(store: str, make) -> None:
    """Replace every channel of the store's one recording by ``make(group, key)``, digest rewritten to match."""
    with h5py.File(store) as f:
        (name,) = f["recordings"].keys()
        sample = f["recordings"].get(name, getlink=True).filename
    with h5py.File(f"{store.rsplit('/', 1)[0]}/{sample}", "r+") as f:
        g = f["recording"]
        keys = json.loads(g.attrs["channel_order"])
        for key in keys:
            attrs = dict(g[key].attrs)
            del g[key]
            make(g, key).attrs.update(attrs)
        g.attrs[store_check.DIGEST] = store_check.attributes_digest(g, keys)


def _no_data(g, key):  # (2**40,) samples declared, no chunk stored
    return g.create_dataset(
        key, shape=(2**40,), dtype="f8", chunks=(1 << 16,), compression="gzip", shuffle=True
    )


def _short_chunk(g, key):  # every chunk stored, each a valid zlib stream of too few bytes
    ds = g.create_dataset(key, shape=(4000,), dtype="f8", chunks=(1000,), compression="gzip", shuffle=True)
    for i in range(4):
        ds.id.write_direct_chunk((i * 1000,), zlib.compress(b"\0" * 1000))
    return ds


@pytest.mark.parametrize(
    "make, message",
    [(_no_data, "declares shape (1099511627776,)"), (_short_chunk, "inflates to 1000 bytes, expected 8000")],
    ids=["chunk-bomb", "short-chunk"],
)
@pytest.mark.parametrize("page", ["spectra", "comfort"])
def test_a_crafted_sample_file_is_a_message_on_the_page(tmp_path, make, message, page):
    (tmp_path / "c").mkdir()
    store = build_store(tmp_path / "c")
    sentinel = tmp_path / "sentinel.h5"
    sentinel.write_bytes(b"beside the store\n" * 64)
    before = hashlib.sha256(sentinel.read_bytes()).hexdigest()
    _craft(store, make)
    at = page_app(page, store).run()
    no_exception(at)
    shown = [txt(e) for e in at.error]
    assert any(message in s and "field_run" in s for s in shown), shown
    assert hashlib.sha256(sentinel.read_bytes()).hexdigest() == before
