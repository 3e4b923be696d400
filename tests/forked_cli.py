"""``harvib`` commands in fresh processes forked from a warm one (a zygote), for tests that run many.

A real ``harvib ingest`` imports numpy, pandas, h5py and scipy.signal before it reads a byte: about 2.5 s
of CPU per process, most of the hostile corpus's cost (tests/ingest/test_hostile_corpus.py). A zygote
imports the modules a real run imported, in the order it imported them, and then runs nothing; each
command is a child forked from it that sets its limits, points its stdin, stdout and stderr at files and
leaves through ``sys.exit(main(argv))`` and the interpreter's normal shutdown (atexit handlers and all), as
``python -c`` would. The zygote times the child, kills it at the timeout and reports its exit status.
The zygote freezes its objects (``gc.freeze``) before forking, so that a child's collections and shutdown
do not copy every page it shares with the zygote.

The child's peak resident size (VmHWM) starts at its size when forked (Linux sets a forked process's
high-water mark to its resident size), the size a fresh process reaches by importing the same modules.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ZYGOTE = r"""
import importlib, json, os, resource, sys, time
with open(sys.argv[1]) as fh:
    for name in json.load(fh):
        if name not in sys.modules and name != "__main__":
            try:
                importlib.import_module(name)
            except Exception:  # a module only importable in context: the run imports it if it needs it
                pass
from harvib.cli.main import main
import gc
gc.freeze()  # the imported objects never collected: a child's shutdown copies far fewer pages (1.2 s -> 0.45 s)
proto = os.fdopen(os.dup(1), "w")
requests = os.fdopen(os.dup(0), "r")
proto.write("ready\n")
proto.flush()
for line in requests:
    req = json.loads(line)
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:
        proto.close()
        requests.close()
        os.chdir(req["cwd"])
        resource.setrlimit(resource.RLIMIT_AS, (req["address_space"], req["address_space"]))
        for fd, path, flags in ((0, os.devnull, os.O_RDONLY), (1, req["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
                                (2, req["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC)):
            f = os.open(path, flags, 0o644)
            os.dup2(f, fd)
            os.close(f)
        # new text streams on the new descriptors, with the encodings and error handlers of the zygote's
        sys.stdin = open(0, closefd=False, encoding=sys.__stdin__.encoding, errors=sys.__stdin__.errors)
        sys.stdout = open(1, "w", closefd=False, encoding=sys.__stdout__.encoding, errors=sys.__stdout__.errors)
        sys.stderr = open(2, "w", closefd=False, encoding=sys.__stderr__.encoding, errors=sys.__stderr__.errors,
                          buffering=1)
        sys.argv = ["harvib", *req["argv"]]
        if req.get("hwm"):
            import atexit

            def _hwm(path=req["hwm"]):
                with open("/proc/self/status") as fh, open(path, "w") as out:
                    out.write(fh.read().split("VmHWM:")[1].split()[0])

            atexit.register(_hwm)
        sys.exit(main(req["argv"]))  # an uncaught exception prints its traceback and exits 1, as in python -c
    status = None
    while time.monotonic() - t0 < req["timeout_s"]:
        done, status, _ = os.wait4(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.01)
    else:
        os.kill(pid, 9)
        os.wait4(pid, 0)
        status = None
    code = None if status is None else os.waitstatus_to_exitcode(status)
    proto.write(json.dumps({"code": code, "seconds": time.monotonic() - t0}) + "\n")
    proto.flush()
"""

# What the real run prints at exit for the zygote to import: sys.modules in import order.
MODULES_AT_EXIT = """
import atexit, json, sys
out = sys.argv.pop(1)
atexit.register(lambda: json.dump(list(sys.modules), open(out, "w")))
from harvib.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


class Zygote:
    """One warm interpreter forking ``harvib`` commands, one at a time (use one per thread)."""

    def __init__(self, modules_json: str, env: dict, cwd: str):
        self.proc = subprocess.Popen(
            [sys.executable, "-c", ZYGOTE, modules_json],
            cwd=cwd,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        ready = self.proc.stdout.readline()
        if ready != "ready\n":
            raise RuntimeError(f"the zygote did not start (exit {self.proc.poll()})")

    def run(
        self,
        argv: list[str],
        *,
        cwd: str,
        stdout: str,
        stderr: str,
        timeout_s: float,
        address_space: int,
        hwm: str | None = None,
    ) -> dict:
        """``harvib ARGV`` in a forked child: {"code": exit code or None if killed at ``timeout_s``, "seconds"}."""
        req = {
            "argv": argv,
            "cwd": cwd,
            "stdout": stdout,
            "stderr": stderr,
            "timeout_s": timeout_s,
            "address_space": address_space,
            "hwm": hwm,
        }
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        answer = self.proc.stdout.readline()
        if not answer:
            raise RuntimeError(f"the zygote exited ({self.proc.poll()})")
        return json.loads(answer)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def warm_modules(folder: Path, argv: list[str], env: dict) -> str:
    """Run ``harvib ARGV`` (which must succeed) in a fresh interpreter in ``folder``; the path of the JSON list
    of the modules it imported, in import order."""
    out = str(folder / "modules.json")
    r = subprocess.run(
        [sys.executable, "-c", MODULES_AT_EXIT, out, *argv],
        cwd=folder,
        env=env,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        raise RuntimeError(f"harvib {' '.join(argv)}: exit {r.returncode}\n{r.stderr[-2000:]}")
    return out
