"""Every ``harvib`` command shown in the README, the per-package READMEs and docs/ runs as written.

Where commands are found (``DOCS``): README.md, ``*/README*.md``, ``sample_data/*/README.md`` and
``docs/*.md``. In each file,

- a line of a fenced code block that starts with ``harvib`` is a command; a following line that
  is indented (or after a trailing ``\\``) continues it; ``# ...`` ends it;
- an inline code span that starts with ``harvib`` and is in a table row, or holds a value (a path,
  a number, a placeholder), is a command;
- an inline span in prose that only names a subcommand and flags (``harvib compare``,
  ``harvib ingest --merge-channels``) is a *mention*: the subcommand and each flag must be in
  ``harvib SUB --help``.

A command is run with its optional ``[...]`` groups left out and the first of ``a|b``
alternatives; the flags of the optional groups must exist (``--help``). Placeholders are filled
from the sample campaign: the store built once per session by ingesting ``sample_data/campaign``
(``--merge-channels``, as the README does), a 30 s road simulation and a short optimisation of
the paper's model. Files a command writes (``--out``, ``--csv``, ``--model-out``, an ingest's
``--store``) go to a fresh folder per command; ``sample_data/`` paths are the repository's.
An unknown placeholder fails the test by name: add it to ``PLACEHOLDERS``.
``harvib dashboard`` is not run: it serves until stopped (tests/dashboard/test_browser.py drives it).
"""

from __future__ import annotations

import json
import os
import re
import resource
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted(
    {
        *ROOT.glob("README.md"),
        *ROOT.glob("*/README*.md"),
        *ROOT.glob("sample_data/*/README.md"),
        *ROOT.glob("docs/*.md"),
    }
)
HARVIB = [str(Path(sys.executable).with_name("harvib"))]  # the console script of this environment
RUN = "2025-09-14_field3_run01_frontframe"
SENSOR = "frame:3.5:0"
NOT_RUN = {"dashboard": "serves until stopped; tests/dashboard/test_browser.py drives it in Chromium"}
OUTPUT_FLAGS = {"--out", "--csv", "--model-out", "--out-dir"}
TIMEOUT_S = 240


@dataclass(frozen=True)
class Shown:
    """A command as a document shows it: where, the text, and whether it is only a mention."""

    doc: str
    line: int
    text: str
    mention: bool = False
    table_only: bool = False  # a bare `harvib SUB` in a table: run when SUB needs no argument, else a mention

    @property
    def id(self) -> str:
        return f"{self.doc}:{self.line}:{self.text[:60]}"


# ------------------------------------------------------------------------------------------- extraction
_SPAN = re.compile(r"`(harvib(?:\s[^`]*)?)`", re.S)


def _is_mention(text: str, subcommands: set[str] | None = None) -> bool:
    """Only a subcommand and flags (no value, no path, no placeholder): a mention, not a command."""
    tokens = text.replace("…", " ... ").split()[1:]
    if not tokens:
        return False
    if tokens[0].startswith("-"):
        # `harvib --help`, `harvib --version`: run; `harvib --allow-external …`: a global option, mentioned
        return "..." in tokens and all(t.startswith("--") or t == "..." for t in tokens)
    for tok in tokens[1:]:
        if tok.startswith("--") or tok in ("|", "...", "[", "]") or (subcommands and tok in subcommands):
            continue
        if re.fullmatch(r"[a-z][a-z-]*", tok) and subcommands is None:
            continue
        return False
    return True


def shown_commands(path: Path) -> list[Shown]:
    """The harvib commands and mentions of one Markdown file, in order."""
    rel = str(path.relative_to(ROOT))
    lines = path.read_text(encoding="utf-8").splitlines()
    out: list[Shown] = []
    in_block = False
    lang = ""
    current: list[str] = []
    start = 0

    def flush():
        nonlocal current
        if current:
            text = " ".join(current)
            text = text.split(" # ")[0].strip() if " # " in text else text.strip()
            out.append(Shown(rel, start, re.sub(r"\s+", " ", text)))
        current = []

    for i, line in enumerate(lines, 1):
        if line.lstrip().startswith("```"):
            if in_block:
                flush()
            in_block = not in_block
            lang = line.strip()[3:].strip()
            continue
        if in_block:
            if lang not in ("", "sh", "bash", "shell", "console"):
                continue
            body = line.rstrip()
            cont = bool(current) and (line[:1].isspace() or current[-1].endswith("\\"))
            if cont and body.strip():
                current[-1] = current[-1].rstrip("\\").rstrip()
                current.append(body.strip())
                continue
            flush()
            stripped = body.strip().removeprefix("$ ")
            if stripped.startswith("harvib ") or stripped == "harvib":
                current, start = [stripped], i
            continue
    flush()
    # Inline spans: join the file's prose (spans may wrap), remember which line each starts on.
    text = "\n".join(lines)
    blocks = [(m.start(), m.end()) for m in re.finditer(r"^```.*?^```", text, re.S | re.M)]
    for m in _SPAN.finditer(text):
        if any(a <= m.start() < b for a, b in blocks):
            continue
        line_no = text.count("\n", 0, m.start()) + 1
        span = re.sub(r"\s+", " ", m.group(1)).strip()
        if span == "harvib":
            continue  # the package's name, not a command
        in_table = lines[line_no - 1].lstrip().startswith("|")
        # a span in prose that elides part of the command (`harvib meta ... --set point=…`) cannot run as
        # written: it is a mention, and its subcommand and flags are checked
        bare = _is_mention(span) or (not in_table and ("..." in span or "…" in span))
        out.append(Shown(rel, line_no, span, mention=bare and not in_table, table_only=bare and in_table))
    return out


ALL = [c for doc in DOCS for c in shown_commands(doc)]


# ------------------------------------------------------------------------------------------- filling in
def _drop_optional(text: str) -> tuple[str, list[str]]:
    """The text without its [...] groups of flags (nested too), and the flags those groups show.

    A group that holds only a positional placeholder (``[RECORDING]``, ``[STORE.h5]``) is kept: the
    sample campaign has several recordings, so the command needs the name.
    """
    flags = re.findall(r"--[a-z][a-z0-9-]*", " ".join(re.findall(r"\[[^\]]*\]?", text)))
    text = re.sub(r"\[([A-Z][A-Za-z0-9_.]*)\]", r"\1", text)
    while True:
        new = re.sub(r"\[[^\[\]]*\]", " ", text)
        if new == text:
            break
        text = new
    return re.sub(r"\s+", " ", text).strip(), flags


def placeholders(work: Path, fx: dict[str, str]) -> dict[str, str]:
    """Placeholder -> value (the sample campaign's files and names)."""
    model = str(ROOT / "sample_data" / "harvester_paper.toml")
    return {
        "MODEL.toml": model,
        "MODEL": model,
        "campaign.h5": fx["store"],
        "STORE.h5": fx["store"],
        "STORE": fx["store"],
        "RUN": RUN,
        "RECORDING": RUN,
        "REC": RUN,
        "CH": "Z",
        "B": "frame",
        "BODY": "frame",
        "NAME": "frontframe",
        "sim.h5": fx["sim"],
        "SIM.h5": fx["sim"],
        "bo.h5": fx["bo"],
        "BO.h5": fx["bo"],
        "exports/": str(ROOT / "sample_data" / "campaign"),
        "FILE": str(ROOT / "sample_data" / "campaign"),
        "FOLDER": str(ROOT / "sample_data" / "campaign"),
        "GLOB": str(ROOT / "sample_data" / "campaign" / "*.txt"),
        "HZ": "1000",
        "S": "5",
        "K": "3",
        "N": "0",
        "M_S": "0.58",
        "M_S2": "3.22",
        "A..H": "D",
        "BODY:LONG_M:LAT_M": SENSOR,
        "BODY:LONG:LAT": SENSOR,
        "NAME=VALUE": "k4=3000",
        "R": RUN,
        "NAME=LOW:HIGH": "k4=2000:4000",
        "OUT": str(work / "out.csv"),
        "OUT.toml": str(work / "out.toml"),
        "REPORT.pdf": str(work / "report.pdf"),
    }


_PLACEHOLDER = re.compile(r"[A-Z][A-Z0-9_.:=]*[A-Z0-9](\.[a-z0-9]+)?/?")


def filled(cmd: Shown, work: Path, fx: dict[str, str]) -> tuple[list[str], list[str]]:
    """(argv to run, flags of the optional groups) of a shown command."""
    text, optional_flags = _drop_optional(cmd.text.replace("…", "..."))
    values = placeholders(work, fx)
    argv: list[str] = []
    tokens = shlex.split(text)
    sub = tokens[1] if len(tokens) > 1 else ""
    for k, tok in enumerate(tokens[1:], 1):
        if tok in ("...", "\\"):
            continue
        tok = tok.removesuffix("...")
        if "|" in tok and tok not in values:
            tok = tok.split("|")[0]
        prev = tokens[k - 1]
        if prev in OUTPUT_FLAGS or (sub == "ingest" and prev == "--store"):
            name = Path(values.get(tok, tok)).name
            out = work / name
            if sub == "ingest" and prev == "--store":
                shutil.copy(fx["store"], out)  # re-ingest into a copy of the session's store
            tok = str(out)
        elif tok in values:
            tok = values[tok]
        elif tok.startswith("sample_data/"):
            tok = str(ROOT / tok)
        elif _PLACEHOLDER.fullmatch(tok) and not re.fullmatch(r"[XYZ](,[XYZ])*|[A-H]", tok):
            raise AssertionError(
                f"{cmd.doc}:{cmd.line}: placeholder {tok!r} in `{cmd.text}` has no value; "
                "add it to PLACEHOLDERS in tests/test_readme_commands.py"
            )
        if "*" in tok:
            import glob

            matches = sorted(glob.glob(tok))
            assert matches, f"{cmd.doc}:{cmd.line}: {tok} matches no file"
            argv += matches
            continue
        argv.append(tok)
    return argv, optional_flags


# The modules a zygote imports before it forks a command (tests/forked_cli.py): what the README's commands
# import between them. A forked command skips 1.5-2.5 s of imports; 60 distinct commands took 180 s of CPU.
WARM_MODULES = ["numpy", "pandas", "h5py", "scipy.signal", "scipy.stats", "scipy.optimize", "scipy.linalg",
                "ingest", "toolkit.simulate", "toolkit.compare_workflow", "toolkit.campaign", "toolkit.calibrate",
                "toolkit.optimize.search", "reports.build", "reports.campaign_report"]  # fmt: skip
_ZYGOTES: list = []  # idle zygotes (one per thread running a command), started on first use
_ZYGOTE_LOCK = threading.Lock()


def _zygote():
    """An idle zygote, or a new one (``harvib`` in a process forked from a warm interpreter, the same as the
    console script from the command's point of view: its argv, cwd, environment, stdin from /dev/null)."""
    from forked_cli import Zygote

    with _ZYGOTE_LOCK:
        if _ZYGOTES:
            return _ZYGOTES.pop()
    folder = Path(tempfile.mkdtemp(prefix="harvib-readme-zygote-"))
    (folder / "modules.json").write_text(json.dumps(WARM_MODULES))
    return Zygote(str(folder / "modules.json"), dict(os.environ, HARVIB_NO_PROGRESS="1"), str(folder))


def _run(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """``harvib ARGV`` in ``cwd``: its exit code, stdout and stderr (TimeoutExpired after ``TIMEOUT_S``)."""
    zygote = _zygote()
    try:
        with tempfile.TemporaryDirectory(prefix="harvib-readme-out-") as out:
            got = zygote.run(argv, cwd=str(cwd), stdout=f"{out}/stdout", stderr=f"{out}/stderr",
                             timeout_s=TIMEOUT_S, address_space=resource.RLIM_INFINITY)  # fmt: skip
            stdout = Path(f"{out}/stdout").read_text(errors="replace")
            stderr = Path(f"{out}/stderr").read_text(errors="replace")
    except BaseException:
        zygote.close()
        raise
    with _ZYGOTE_LOCK:
        _ZYGOTES.append(zygote)
    if got["code"] is None:
        raise subprocess.TimeoutExpired([*HARVIB, *argv], TIMEOUT_S, output=stdout, stderr=stderr)
    return subprocess.CompletedProcess([*HARVIB, *argv], got["code"], stdout, stderr)


# ------------------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="session")
def campaign(tmp_path_factory) -> dict[str, str]:
    """The sample campaign's store and the 30 s road simulation as the demo makes them (its own argv), and a
    4-evaluation optimisation (built once)."""
    from harvib.cli.demo_cmds import demo_steps

    d = tmp_path_factory.mktemp("readme_campaign")
    demo = {argv[0]: argv for _, argv in demo_steps(d, quick=True) if argv[0] in ("ingest", "simulate")}
    fx = {"store": str(d / "campaign.h5"), "sim": str(d / "simulation.h5"), "bo": str(d / "bo.h5")}
    assert fx["store"] in demo["ingest"] and fx["sim"] in demo["simulate"], demo  # the demo's own outputs
    steps = [
        demo["ingest"],
        demo["simulate"],
        [
            "optimize",
            "--n-calls",
            "4",
            "--n-initial-points",
            "2",
            "--fs",
            "200",
            "--no-progress",
            "--out",
            fx["bo"],
        ],
    ]
    for argv in steps:
        r = _run(argv, d)
        assert r.returncode == 0, f"harvib {' '.join(argv)}: exit {r.returncode}\n{r.stderr[-2000:]}"
    return fx


_HELP: dict[str, str] = {}


def needs_arguments(sub: str, cwd: Path) -> bool:
    """Whether ``harvib SUB`` has a required positional argument (from its usage line)."""
    usage = help_text(sub, cwd).split("\n\n")[0].replace("\n", " ")
    while True:
        new = re.sub(r"\[[^\[\]]*\]", " ", usage)
        if new == usage:
            break
        usage = new
    tokens = usage.split()[3:]  # after "usage: harvib SUB"
    required, skip = [], False
    for tok in tokens:
        if skip:
            skip = False
        elif tok.startswith("-"):
            skip = True  # a required option's value
        elif tok not in ("...", "|"):
            required.append(tok)
    return bool(required)


def help_text(sub: str, cwd: Path) -> str:
    if sub not in _HELP:
        r = _run([sub, "--help"] if sub else ["--help"], cwd)
        assert r.returncode == 0, (
            f"harvib {sub} --help: exit {r.returncode} (no such subcommand?)\n{r.stderr[-500:]}"
        )
        _HELP[sub] = r.stdout
    return _HELP[sub]


# ------------------------------------------------------------------------------------------- the tests
def test_the_documents_show_commands():
    """The harness finds the README's commands (an empty list would make every other test vacuous)."""
    readme = [c for c in ALL if c.doc == "README.md" and not c.mention]
    assert len(readme) >= 10, [c.text for c in readme]
    assert {"ingest", "stats", "spectrum", "compare", "report"} <= {c.text.split()[1] for c in readme}


@pytest.mark.parametrize("cmd", [c for c in ALL if c.mention], ids=lambda c: c.id)
def test_a_mentioned_command_exists(cmd, tmp_path):
    tokens = cmd.text.replace("…", " ... ").split()
    # the subcommand is the first word; words after a flag are its values, not subcommands
    subs = [t for t in tokens[1:2] if not t.startswith("-") and t not in ("|", "...")]
    for sub in subs:
        help_text(sub, tmp_path)
    where = subs[0] if subs else ""  # a global option (`harvib --allow-external …`): the top-level help
    for flag in (t for t in tokens if t.startswith("--")):
        assert flag in help_text(where, tmp_path), (
            f"{cmd.doc}:{cmd.line}: harvib {where} has no {flag}".replace("  ", " ")
        )


RUNNABLE = [c for c in ALL if not c.mention]
WORKERS = 2  # distinct commands run two at a time (each is one process, mostly one core)


def _sub(cmd: Shown) -> str:
    return cmd.text.split()[1] if len(cmd.text.split()) > 1 else ""


def run_key(argv: list[str], work: Path) -> str:
    """What a run depends on: its argv with each file it writes in its own folder named by its suffix only, so
    commands that differ only in an output's name (``--out day.pdf``, ``--out DAY.pdf``) run once."""

    def token(t: str) -> str:
        if t.startswith(f"{work}/"):
            return "WORK/*" + Path(t).suffix.lower()
        return t

    return shlex.join(token(t) for t in argv)


@pytest.fixture(scope="session")
def results(campaign, tmp_path_factory) -> dict[str, tuple[list[str], object]]:
    """Each runnable command's (argv, CompletedProcess or the error filling it in); distinct commands
    (``run_key``) run once."""
    from concurrent.futures import ThreadPoolExecutor

    base = tmp_path_factory.mktemp("readme_runs")
    help_dir = base / "help"
    help_dir.mkdir()
    plan: dict[str, tuple[list[str], Path]] = {}
    out: dict[str, tuple[list[str], object]] = {}
    for i, cmd in enumerate(RUNNABLE):
        sub = _sub(cmd)
        if sub in NOT_RUN or (cmd.table_only and needs_arguments(sub, help_dir)):
            continue
        work = base / f"cmd{i:03d}"
        work.mkdir()
        try:
            argv, _ = filled(cmd, work, campaign)
        except AssertionError as exc:
            out[cmd.id] = ([], exc)
            continue
        key = run_key(argv, work)
        plan.setdefault(key, (argv, work))
        out[cmd.id] = (argv, key)
    import time

    def timed(aw):
        t0 = time.monotonic()
        return _run(*aw), time.monotonic() - t0

    with ThreadPoolExecutor(WORKERS) as pool:
        ran = dict(zip(plan, pool.map(timed, plan.values()), strict=True))
    done = {k: r for k, (r, _) in ran.items()}
    slowest = sorted(ran.items(), key=lambda kv: -kv[1][1])[:5]
    print(
        f"\nREADME commands: {len(plan)} distinct runs (forked from warm interpreters); slowest (wall): "
        + "; ".join(f"{k.split(' /')[0][:40]} {dt:.0f} s" for k, (_, dt) in slowest)
    )
    return {k: (argv, done[v] if isinstance(v, str) else v) for k, (argv, v) in out.items()}


@pytest.mark.timeout(900)
@pytest.mark.parametrize("cmd", RUNNABLE, ids=lambda c: c.id)
def test_a_shown_command_runs(cmd, results, tmp_path):
    sub = _sub(cmd)
    if sub in NOT_RUN:
        help_text(
            sub, tmp_path
        )  # it exists; it is not run, for the reason in NOT_RUN (reported, not skipped)
        assert NOT_RUN[sub]
        return
    if cmd.table_only and needs_arguments(sub, tmp_path):
        for flag in (t for t in cmd.text.split() if t.startswith("--")):
            assert flag in help_text(sub, tmp_path), f"{cmd.doc}:{cmd.line}: harvib {sub} has no {flag}"
        return  # a mention in a table (`harvib report` in a list of sections): it exists, with these flags
    _, optional_flags = _drop_optional(cmd.text)
    for flag in optional_flags:
        assert flag in help_text(sub if not sub.startswith("-") else "", tmp_path), (
            f"{cmd.doc}:{cmd.line}: harvib {sub} has no {flag}"
        )
    argv, r = results[cmd.id]
    if isinstance(r, AssertionError):
        raise r
    assert r.returncode == 0, (
        f"{cmd.doc}:{cmd.line}: `{cmd.text}` ran as harvib {shlex.join(argv)}\n"
        f"exit {r.returncode}\n{r.stderr[-3000:]}"
    )
