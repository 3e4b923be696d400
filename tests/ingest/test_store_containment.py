"""The store touches only its own files (docs/store.md, "What the store touches").

Crafted stores are made here: external links in the index to an absolute path, ``../victim.h5``,
``outside/victim.h5``, ``<store>.d/../victim.h5`` and to an own-named symlink in the data folder; and a
data folder that is a symlink to another folder. Every writing command (meta --set, rename, relabel,
delete, compact, ingest) runs through the CLI; sentinel files beside the store, behind each link and in the
folder a symlink points at are hashed before and after: none may change, and each command ends in a
correct result (exit 0) or a message (exit 2).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import h5py
import pytest
from ingest_helpers import START, xyz_channels

from harvib.cli.main import main
from ingest import Store
from ingest.writers import write_dhdas_txt

OWN_NAME = "0123456789abcdef.h5"  # a name the store could have given, but a symlink


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def tree_digest(root: Path, skip: Path | None = None) -> dict[str, str]:
    """SHA-256 of every regular file under ``root`` (symlinks as their target text), ``skip`` left out."""
    out = {}
    for path in sorted(root.rglob("*")):
        if skip is not None and (path == skip or skip in path.parents):
            continue
        if path.is_symlink():
            out[str(path)] = "-> " + os.readlink(path)
        elif path.is_file():
            out[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def make_store(d: Path, capsys) -> Path:
    write_dhdas_txt(d / "run01.txt", xyz_channels(2000, 1), 1000.0, START)
    write_dhdas_txt(d / "run02.txt", xyz_channels(2000, 2), 1000.0, START)
    store = d / "s.h5"
    code, _, err = run(capsys, "ingest", d / "run01.txt", d / "run02.txt", "--store", store)
    assert code == 0, err
    return store


@pytest.fixture
def linked(tmp_path, capsys):
    """A store whose index also links files that are not its own; returns (store, sentinels folder, victims)."""
    d = tmp_path / "campaign"
    d.mkdir()
    store = make_store(d, capsys)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    victims = {
        "abs": elsewhere / "victim.txt",
        "up": tmp_path / "victim.h5",
        "sub": d / "outside" / "victim.h5",
        "dotdot": d / "victim.h5",
        "ownsym": elsewhere / "behind_symlink.h5",
    }
    for k, path in victims.items():
        path.parent.mkdir(exist_ok=True)
        path.write_bytes(f"sentinel {k}\n".encode() * 100)
    (d / "s.h5.d" / OWN_NAME).symlink_to(victims["ownsym"])  # an own-looking name that is a symlink
    (d / "s.h5.d" / "fedcba9876543210.h5").symlink_to(victims["abs"])  # the same, linked from nowhere
    (d / "s.h5.d" / "notes.txt").write_text("not a sample file\n")  # a foreign file in the data folder
    with h5py.File(store, "r+") as f:
        r = f["recordings"]
        r["e_abs"] = h5py.ExternalLink(str(victims["abs"]), "/recording")
        r["e_up"] = h5py.ExternalLink("../victim.h5", "/recording")
        r["e_sub"] = h5py.ExternalLink("outside/victim.h5", "/recording")
        r["e_dotdot"] = h5py.ExternalLink("s.h5.d/../victim.h5", "/recording")
        r["e_ownsym"] = h5py.ExternalLink(f"s.h5.d/{OWN_NAME}", "/recording")
    return store, tmp_path, victims


WRITERS = [
    ("meta", "run01", "--set", "field=north"),
    ("rename", "run01", "first"),
    ("relabel", "run02", "--channel", "Z", "--unit", "g"),
    ("compact",),
    ("delete", "run02", "--yes"),
]


@pytest.mark.parametrize("link", ["e_abs", "e_up", "e_sub", "e_dotdot", "e_ownsym"])
def test_deleting_a_foreign_link_drops_only_the_link(linked, capsys, link):
    store, root, victims = linked
    before = tree_digest(root, skip=store.parent / "s.h5.d")
    code, out, err = run(capsys, "delete", store, link, "--yes", "--json")
    assert code == 0, err
    assert json.loads(out)["deleted"] == link
    assert "only the link was removed, that file was not touched" in err and link in err
    after = tree_digest(root, skip=store.parent / "s.h5.d")
    changed = {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)}
    assert changed == {str(store)}  # the index, nothing else
    assert all(p.exists() for p in victims.values())
    assert link not in {r.name for r in Store(store).list_recordings()}
    assert os.path.islink(store.parent / "s.h5.d" / OWN_NAME)  # the symlink itself is left too


def test_every_writer_leaves_everything_behind_links_untouched(linked, capsys):
    store, root, victims = linked
    data = store.parent / "s.h5.d"
    own_files = {p.name for p in data.iterdir() if p.is_file() and not p.is_symlink() and p.suffix == ".h5"}
    write_dhdas_txt(store.parent / "run03.txt", xyz_channels(2000, 3), 1000.0, START)
    before = tree_digest(root, skip=data)
    for argv in WRITERS:
        code, _, err = run(capsys, argv[0], store, *argv[1:])
        assert code == 0, (argv, err)
    code, _, err = run(capsys, "ingest", store.parent / "run03.txt", "--store", store)  # sweeps orphans too
    assert code == 0, err
    after = tree_digest(root, skip=data)
    assert {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)} == {str(store)}
    # in the data folder: the two symlinks and the foreign file stay; of the own files only run02's went
    left = {p.name for p in data.iterdir()}
    assert {OWN_NAME, "fedcba9876543210.h5", "notes.txt"} <= left
    assert len(own_files & left) == 1
    assert all(p.read_bytes().startswith(b"sentinel") for p in victims.values())


@pytest.fixture
def symlinked_data(tmp_path, capsys):
    """A store whose ``<store>.d`` is a symlink to a folder holding its sample file and other files."""
    d = tmp_path / "campaign"
    d.mkdir()
    store = make_store(d, capsys)
    other = tmp_path / "other"
    (d / "s.h5.d").rename(other)
    (d / "s.h5.d").symlink_to(other)
    (other / "aaaaaaaaaaaaaaaa.h5").write_bytes(b"not linked by the index\n")
    (other / ".hidden").write_bytes(b"a dot file\n")
    (other / "keep.h5").write_bytes(b"someone else's\n")
    return store, tmp_path


@pytest.mark.parametrize("argv", [*WRITERS, ("ingest",)], ids=lambda a: a[0])
def test_a_symlinked_data_folder_is_refused_for_writing(symlinked_data, capsys, argv):
    store, root = symlinked_data
    before = tree_digest(root)
    if argv[0] == "ingest":
        write_dhdas_txt(root / "run03.txt", xyz_channels(2000, 3), 1000.0, START)
        before = tree_digest(root)
        code, _, err = run(capsys, "ingest", root / "run03.txt", "--store", store)
    else:
        code, _, err = run(capsys, argv[0], store, *argv[1:])
    assert code == 2
    assert "is a symlink" in err and "refused for writing" in err and "Traceback" not in err
    assert tree_digest(root) == before


def test_a_symlinked_data_folder_is_still_read(symlinked_data, capsys):
    store, _ = symlinked_data
    code, out, err = run(capsys, "list", store, "--json")
    assert code == 0, err
    assert sorted(r["name"] for r in json.loads(out)["recordings"] if not r["problem"]) == ["run01", "run02"]
    code, out, err = run(capsys, "meta", store, "run01", "--json")
    assert code == 0 and json.loads(out)["recording"] == "run01"


def test_two_names_linking_one_sample_file_keep_it_until_the_last(tmp_path, capsys):
    store = make_store(tmp_path, capsys)
    with h5py.File(store, "r+") as f:
        link = f["recordings"].get("run01", getlink=True)
        f["recordings"]["twin"] = h5py.ExternalLink(link.filename, link.path)
    sample = store.parent / link.filename
    assert run(capsys, "delete", store, "run01", "--yes")[0] == 0
    assert sample.exists()  # twin still links it
    assert Store(store).read_recording("twin").channels[0].data.size == 2000
    assert run(capsys, "delete", store, "twin", "--yes")[0] == 0
    assert not sample.exists()
