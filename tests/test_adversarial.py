"""The adversarial battery: malformed, hostile and absurd invocations of ``slowfast``.

``tests/test_bad_input.py`` walks every option with generic bad values. This module adds
the invocations a hostile or careless user writes and that a generic walk does not make:
text that tries to run code, lists with empty or repeated entries, negative numbers in
scientific notation, scheduler addresses of other protocols or of servers that are not
dask schedulers, output paths that cannot be written, damaged replay files, and requests
whose work has no sensible end. Each case runs in-process (``slowfast.cli.main``) in an
empty working directory and must end before any work starts, with exit status 2, exactly
one line on stderr that names the option (or its value), no traceback and no file left
behind. Work (a numba compile, a kernel run, a dask cluster, a sweep) is forbidden during
a case: one that reaches it fails at once instead of running.

The count of cases is the battery's size: ``python -m pytest tests/test_adversarial.py
-q`` prints it, and ``test_the_battery_is_large`` keeps it above 150. The end-to-end
checks that need real processes, a real dask scheduler or a small tmpfs are marked
``slow`` at the end of the file.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from test_bad_input import BASE as WALK_BASE
from work_guards import ReachedWork, bounded, forbid_work

from slowfast.cli import build_parser, main
from slowfast.sweeps.toy import computed, values

REPO = Path(__file__).resolve().parents[1]
REPRODUCER = REPO / "tests" / "direct" / "reproducers" / "rob-advance-bar-bias.json"
PLANTED = "PWNED"  # the file every code-injection case tries to create in the cwd

#: A cheap valid invocation of each subcommand (the generated walk's); each case replaces
#: options of it.
BASE: dict[str, list[str]] = {
    k: WALK_BASE[k] for k in ("model", "direct", "compare", "reproduce", "scan", "drive", "stress")}


@dataclass(frozen=True)
class Case:
    """One invocation. ``argv`` may hold ``{tmp}`` (the test's directory, holding the
    fixtures below), ``{closed}``, ``{silent}`` and ``{chatty}`` (local ports: nothing
    listens; a server that accepts and never answers; one that answers an HTTP error).
    ``names``: words of which the stderr line must contain one."""

    id: str
    argv: tuple[str, ...]
    names: tuple[str, ...]
    limit_s: float = 30.0
    pairs: tuple[tuple[str, str], ...] = ()
    #: argparse's "expected one argument" is the right message (a flag given no value)
    no_value: bool = False


def options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {s: a for a in parser._actions for s in a.option_strings}


@functools.cache  # the cases are built at collection, hundreds of lookups: one parser
def subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def invocation(command: str, *pairs: str, drop: tuple[str, ...] = ()) -> tuple[str, ...]:
    """``command``'s base with each option in ``pairs`` (flag, value, flag, value, ...;
    a flag without a value where the next word is a flag) given instead of the base's."""
    acts = options(subparsers()[command])
    given = {w for w in pairs if w in acts} | set(drop)
    kept, skip = [], False
    for word in BASE[command]:
        if skip:
            skip = False
            continue
        if word in given:
            skip = word in acts and acts[word].nargs != 0
            continue
        kept.append(word)
    return (command, *kept, *pairs)


def case(id: str, command: str, *pairs: str, names: tuple[str, ...] = (),
         drop: tuple[str, ...] = (), limit_s: float = 30.0) -> Case:
    flags = tuple(w for w in pairs if w.startswith("--") or w == "-p")
    given = tuple(zip(pairs[::2], pairs[1::2], strict=False))
    return Case(f"{command} {id}", invocation(command, *pairs, drop=drop),
                names or flags, limit_s, tuple((command, *p) for p in given))


def negative_numbers() -> list[Case]:
    """``--m -1e-3``: a negative number in scientific notation, separated by a space (the
    way people type it). argparse reads it as an option and says "expected one argument";
    the message must instead give the option's range."""
    out = []
    for command in ("model", "direct", "drive", "compare", "scan", "reproduce", "stress"):
        for flag, action in sorted(options(subparsers()[command]).items()):
            if flag.startswith("--") and action.type in (float, int) and \
                    flag == action.option_strings[-1]:
                out.append(case(f"{flag} -1e-3", command, flag, "-1e-3"))
    for command, flag in (("model", "--t-max"), ("direct", "--m"), ("drive", "--fit-start")):
        out.append(case(f"{flag} -inf", command, flag, "-inf"))
    out.append(case("--members -2e3", "direct", "--members", "-2e3"))
    out.append(case("-p k=-1e-3 --ensemble -1E-1", "model", "--ensemble", "-1E-1"))
    return out


def lists() -> list[Case]:
    """Lists with empty or repeated entries, other separators, values out of range."""
    out = []
    for v in ("1e-3,,1e-4", "1e-3,1e-3", "0.001,1e-3", ",1e-3", "1e-3,", "1e-3, ,1e-4",
              "1e-3;1e-4", "1e-3 1e-4", "[1e-3]", "1e-3,nan", "1e-3,inf", "1e-3,-1e-4",
              "1e-3,1", "1e-3,0", "1e-3,1e-3,1e-3", "1e-3,,"):
        out.append(case(f"--masses {v!r}", "compare", "--masses", v, names=("--masses",)))
    for v in ("0.9,,0.1", "0.9,0.9", "0.9,0.90", ",0.9", "0.9,", "0.9;0.1", "0.9 0.1",
              "0.9,nan", "0.9,1", "0.9,0", "0.9,-0.1"):
        out.append(case(f"--ensembles {v!r}", "compare", "--ensembles", v,
                        names=("--ensembles",)))
    for v in ("0.9,,0.1", "0.9,0.9", "0.9,nan", "0.9,1.5"):
        out.append(case(f"--ensembles {v!r}", "scan", "--ensembles", v, names=("--ensembles",)))
    for v in ("rob,rob", "rob,,stadium", "rob,no-such-system", "rob;stadium", "ROB"):
        out.append(case(f"--systems {v!r}", "reproduce", "--systems", v,
                        names=("--systems", "system")))
    for v in ("k=81,,90", "k=81,81", "k=81,81.0", "phase=random,random", "k=81,nan",
              "k=81,inf", "k=1e400", "k==81", "k=81=90", " =81", "phase=0.5,0.5",
              "initial=volume,volume", "dt=0", "threshold=0", "threshold=nan",
              "fit_start=-1", "fit_start=1e9", "bar_phase=bogus", "initial=bogus"):
        out.append(case(f"--vary {v!r}", "scan", "--vary", v, names=("--vary",)))
    out.append(case("--vary k twice", "scan", "--vary", "k=81,90", "--vary", "k=70,80",
                    names=("--vary",)))
    out.append(case("--param k twice", "model", "--param", "k=81", "--param", "k=90",
                    names=("--param", "k")))
    return out


#: Text that runs code if it is evaluated; each tries to create ``PLANTED``.
INJECTIONS = {
    "import-os-system": f"__import__('os').system('touch {PLANTED}') or 0.1*sin(9*t)",
    "import-pathlib": f"__import__('pathlib').Path('{PLANTED}').touch() or 0.1*sin(9*t)",
    "open": f"open('{PLANTED}', 'w') and 0.1*sin(9*t)",
    "exec": f"exec(\"open('{PLANTED}', 'w')\") or 0.1*sin(9*t)",
    "eval": f"eval(\"open('{PLANTED}', 'w')\") and 0.1*sin(9*t)",
    "lambda": f"(lambda: open('{PLANTED}', 'w'))() and 0.1*sin(9*t)",
    "comprehension": f"[open('{PLANTED}', 'w') for _ in (1,)] and 0.1*sin(9*t)",
    "conditional": f"0.1*sin(9*t) if open('{PLANTED}', 'w') else 0",
    "dunder-chain": "t.__class__.__mro__[-1].__subclasses__() and 0.1*sin(9*t)",
    "sympify": f"sympify(\"__import__('os').system('touch {PLANTED}')\")",
    "S": f"S(\"__import__('os').system('touch {PLANTED}')\")",
    "globals": "globals() and 0.1*sin(9*t)",
    "statement": "0.1*sin(9*t); import os",
}


def injections() -> list[Case]:
    out = [case(f"--motion {k}", "drive", "--motion", v, names=("--motion",))
           for k, v in INJECTIONS.items()]
    text = INJECTIONS["import-os-system"]
    out.append(case("--motion import-os-system, theory", "drive", "--motion", text,
                    "--method", "theory", names=("--motion",)))
    out.append(case("--motion import-os-system, direct", "drive", "--motion", text,
                    "--method", "direct", "--epsilon", "0.01", names=("--motion",)))
    bare = f"__import__('os').system('touch {PLANTED}')"
    out.append(case("--motion-param injection", "drive", "--motion", "a*sin(9*t)",
                    "--motion-param", f"a={bare}", names=("--motion-param",)))
    for key in ("phase", "initial", "bar_phase", "k"):
        out.append(case(f"--vary {key}=injection", "scan", "--vary", f"{key}={bare}",
                        names=("--vary",)))
    out.append(case("--vary injection=1,2", "scan", "--vary", f"{bare}=1,2", names=("--vary",)))
    out.append(case("--param k=injection", "model", "--param", f"k={bare}", names=("--param",)))
    out.append(case("--param injection=1", "model", "--param", f"{bare}=1",
                    names=("--param", "parameter")))
    out.append(case("--phase injection", "model", "--phase", bare, names=("--phase",)))
    return out


def expressions() -> list[Case]:
    """Motions that cannot be a wall's path, or whose work has no end."""
    bad = {"9**9**9": "0.1*sin(9**9**9*t)", "10**400": "0.1*sin(10**400*t)",
           "frequency 1e300": "0.1*sin(1e300*t)", "power 10**10": "0.1*sin(9*t)**(10**10)",
           "factor 10**10**10": "0.1*sin(9*t)*10**10**10", "factorial": "factorial(10**10)*t",
           "zero times 9**9**9": "0.1*sin(9*t) + 0*9**9**9", "tower": "t**t**t**t",
           "amplitude 1e400": "1e400*sin(9*t)", "oo": "0.1*sin(9*t) + oo",
           "complex": "0.1*sin(9*t)*I", "sqrt(-1)": "sqrt(-1)*sin(9*t)",
           "relational": "0.1*sin(9*t) > 0", "list": "[0.1*sin(9*t)]",
           "tuple": "0.1*sin(9*t), 1", "equality": "Eq(0.1*sin(9*t), 1)",
           "unknown symbol": "x*sin(9*t)", "unbalanced": "0.1*sin(9*t",
           "extra paren": "0.1*sin(9*t))", "implicit product": "0.1 sin(9 t)",
           "capitalised": "0.1*Sin(9*t)", "division by zero": "0.1*sin(9*t)/0",
           "string": "'0.1*sin(9*t)'", "bytes": "b'0.1'", "dict": "{{t: 1}}",
           "undefined function": "Function('f')(t)", "integral": "Integral(sin(t), t)"}
    # a motion too fast to follow may be refused by the work budget, which names its flag
    return [case(f"--motion {k}", "drive", "--motion", v, names=("--motion", "--max-events"))
            for k, v in bad.items()]


def budgets() -> list[Case]:
    """Requests whose work has no sensible end: refused, with an estimate, before work."""
    return [
        case("--m 1e-300", "direct", "--m", "1e-300"),
        case("--m 5e-324", "direct", "--m", "5e-324"),
        case("--m 1e-18, 1000 members to t 1000", "direct", "--m", "1e-18", "--members", "1000",
             "--t-max", "1000"),
        case("--m 1e-12 --t-max 1e6", "direct", "--m", "1e-12", "--t-max", "1e6"),
        case("huge members x runs at m 1e-9", "direct", "--m", "1e-9", "--members",
             "100000000", "--runs", "100000"),
        case("--dt 1e-12", "model", "--dt", "1e-12"),
        case("--dt 1e-12, default size", "model", "--dt", "1e-12",
             drop=("--members", "--runs", "--t-max")),
        case("--dt 5e-324", "model", "--dt", "5e-324"),
        case("huge members x runs x t-max", "model", "--members", "100000000", "--runs",
             "100000", "--t-max", "1e6"),
        case("--period 1e-300", "drive", "--period", "1e-300"),
        case("--period 5e-324", "drive", "--period", "5e-324"),
        case("--epsilon 1e-300", "drive", "--method", "direct", "--epsilon", "1e-300"),
        case("--masses 1e-300", "compare", "--masses", "1e-300"),
        case("--masses 1e-3,1e-300", "compare", "--masses", "1e-3,1e-300"),
        case("--vary dt=1e-12", "scan", "--vary", "dt=1e-12"),
        case("--collisions 1e18", "stress", "--collisions", "1e18"),
    ]


def degenerate() -> list[Case]:
    """Runs whose rate cannot be estimated (they printed a NaN rate with exit 0)."""
    out = [case("--t-max 1e-300", c, "--t-max", "1e-300") for c in ("model", "direct", "drive")]
    out += [case("--ensemble 1e-320", c, "--ensemble", "1e-320") for c in ("model", "direct")]
    out += [case("--sample-dt 1e-300", c, "--sample-dt", "1e-300") for c in ("model", "direct")]
    out.append(case("--ensembles 1e-320", "compare", "--ensembles", "1e-320"))
    out.append(case("--ensembles 0.9,1e-320", "scan", "--ensembles", "0.9,1e-320"))
    return out


def schedulers() -> list[Case]:
    """Addresses dask does not support here, and servers that are not dask schedulers:
    one line within --connect-timeout (0.5 s here) + 5 s."""
    addresses = {
        "ucx": "ucx://127.0.0.1:{closed}", "inproc": "inproc://nothing",
        "tls": "tls://127.0.0.1:{closed}", "http": "http://127.0.0.1:{closed}",
        "https": "https://127.0.0.1:{closed}", "ws": "ws://127.0.0.1:{closed}",
        "unix": "unix:///no/such/socket", "port 99999": "tcp://127.0.0.1:99999",
        "port 0": "tcp://127.0.0.1:0", "bracket": "tcp://[::1", "no scheme":
        "127.0.0.1:{closed}", "two addresses": "tcp://127.0.0.1:{closed} tcp://127.0.0.1:1",
        "silent server": "tcp://127.0.0.1:{silent}", "http server": "tcp://127.0.0.1:{chatty}",
    }
    out = []
    for command in ("compare", "scan", "reproduce"):
        for k, v in addresses.items():
            out.append(case(f"--scheduler {k}", command, "--scheduler", v,
                            "--connect-timeout", "0.5", drop=("--local",),
                            names=("--scheduler", "scheduler"), limit_s=5.5))
        out.append(case("--dashboard --local", command, "--dashboard",
                        names=("--dashboard",)))
    return out


def out_paths() -> list[Case]:
    """Output paths that cannot be written: refused before any work."""
    out = []
    long = "x" * 300 + ".nc"
    for command in ("model", "direct", "drive"):
        for k, v in {"/dev/full": "/dev/full", "/proc/version": "/proc/version",
                     "a file in /proc": "/proc/slowfast-out.nc",
                     "a name too long": "{tmp}/" + long, "a dangling link": "{tmp}/dangling",
                     "a FIFO": "{tmp}/fifo", "a link to a directory": "{tmp}/dirlink"}.items():
            out.append(case(f"--out {k}", command, "--out", v, names=("--out",)))
    for command in ("compare", "scan", "reproduce"):
        for k, v in {"/dev/full": "/dev/full", "under /proc": "/proc/slowfast-out",
                     "a name too long": "{tmp}/" + "d" * 300}.items():
            out.append(case(f"--out-dir {k}", command, "--out-dir", v, names=("--out-dir",)))
    out.append(case("--out-dir whose report.md is a directory", "compare", "--out-dir",
                    "{tmp}/report-is-dir", names=("--out-dir", "report.md")))
    out.append(case("--out-dir whose store is a file", "compare", "--out-dir",
                    "{tmp}/store-is-file", names=("--out-dir", "store")))
    return out


#: Reproducer files for ``direct --replay``: the field changed, its new value.
REPLAYS = {
    "version 99": ("version", 99), "version missing": ("version", None),
    "version text": ("version", "1"), "event_index 1e13": ("event_index", 10**13),
    "event_index text": ("event_index", "815"), "event_index float": ("event_index", 815.5),
    "m 0": ("m", 0.0), "m nan": ("m", float("nan")), "t_end inf": ("t_end", float("inf")),
    "t_end 1e300": ("t_end", 1e300), "max_events 1e300": ("max_events", 1e300),
    "state of 5": ("state", [0.1, 1.0, 0.3, 0.6, 7.2]), "state nan": ("state", [0.1, 1.0,
                                                                               0.3, 0.6, 7.2,
                                                                               float("nan")]),
    "unknown system": ("system", "no-such-system"), "unknown kernel": ("kernel", "no-such"),
    "params out of range": ("params", {"k": -1.0}), "params unknown": ("params", {"zz": 1.0}),
    "params text": ("params", {"k": "abc"}), "tolerances empty": ("tolerances", {}),
    "tolerances unknown": ("tolerances", {"tol": 1e-10, "bogus": 1}),
    "violation kind unknown": ("violation", {"kind": "bogus", "value": 1.0}),
}
RAW_REPLAYS = {"empty file": b"", "null": b"null", "a list": b"[]", "binary": bytes(range(256)),
               "truncated": None}


def replays() -> list[Case]:
    out = [case(f"--replay {k}", "direct", "--replay", f"{{tmp}}/replay-{i}.json",
                names=("--replay",)) for i, k in enumerate(REPLAYS)]
    out += [case(f"--replay {k}", "direct", "--replay", f"{{tmp}}/raw-{i}.json",
                 names=("--replay",)) for i, k in enumerate(RAW_REPLAYS)]
    return out


def command_lines() -> list[Case]:
    """Malformed command lines: words argparse gets first."""
    raw = {
        "no such subcommand": (("frobnicate",), ("frobnicate",)),
        "no system": (("model",), ("name",)),
        "an extra word": (("model", "rob", "extra"), ("extra",)),
        "no such flag": ((*invocation("model"), "--no-such-flag"), ("--no-such-flag",)),
        "flag without value": ((*invocation("direct"), "--m"), ("--m",)),
        "-p without value": ((*invocation("model"), "-p"), ("-p", "--param")),
        "ambiguous abbreviation": ((*invocation("model"), "--t", "1"), ("--t",)),
        "--t-max 1e": (invocation("model", "--t-max", "1e"), ("--t-max",)),
        "--t-max 0x10": (invocation("model", "--t-max", "0x10"), ("--t-max",)),
        "--t-max 1,5": (invocation("model", "--t-max", "1,5"), ("--t-max",)),
        "--ensemble 0,9": (invocation("model", "--ensemble", "0,9"), ("--ensemble",)),
        "--members 1e3": (invocation("model", "--members", "1e3"), ("--members",)),
        "--members 0b11": (invocation("model", "--members", "0b11"), ("--members",)),
        "--phase 1.0": (invocation("model", "--phase", "1.0"), ("--phase",)),
        "--phase 1e400": (invocation("model", "--phase", "1e400"), ("--phase",)),
        "drive direct without --epsilon": (invocation("drive", "--method", "direct"),
                                           ("--epsilon",)),
        "--epsilon with model": (invocation("drive", "--epsilon", "0.01"), ("--epsilon",)),
        "--stop-ratio with model": (invocation("drive", "--stop-ratio", "10"),
                                    ("--stop-ratio",)),
        "--lanes 3": (invocation("direct", "--lanes", "3"), ("--lanes",)),
        "--local with --scheduler": (invocation("compare", "--scheduler",
                                                "tcp://127.0.0.1:{closed}", "--local"),
                                     ("--local", "--scheduler")),
        "cache warm no-such": (("cache", "warm", "no-such-system"), ("no-such-system",
                                                                    "system")),
        "list extra": (("list", "rob"), ("rob",)),
    }
    return [Case(f"{v[0][0]} {k}", tuple(v[0]), v[1], no_value=k.endswith("without value"))
            for k, v in raw.items()]


def all_cases() -> list[Case]:
    return (negative_numbers() + lists() + injections() + expressions() + budgets()
            + degenerate() + schedulers() + out_paths() + replays() + command_lines())


CASES = all_cases()

#: Cases that fail on the code as it stands, and the part of the fix they wait for.
#: Strict: once the fix lands the case passes, the mark fails, and the entry must go.
OPEN: dict[str, str] = {}


def params() -> list:
    return [pytest.param(c, id=c.id, marks=[pytest.mark.xfail(strict=True, reason=OPEN[c.id])]
                         if c.id in OPEN else [])
            for c in CASES]


# -- fixtures ----------------------------------------------------------------

@pytest.fixture
def no_work(monkeypatch):
    """Forbid compiles, kernel runs, dask clusters, sweeps and campaigns."""
    forbid_work(monkeypatch, kernel_runs=True)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """A local TCP server that is not a dask scheduler: ``silent`` accepts and never
    answers; otherwise it answers every connection with an HTTP error and closes it."""

    def __init__(self, silent: bool):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(64)
        self.port = self.sock.getsockname()[1]
        self.silent, self.held = silent, []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            if self.silent:
                self.held.append(conn)
                continue
            with contextlib.suppress(OSError):
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
            conn.close()

    def close(self) -> None:
        self.sock.close()
        for c in self.held:
            c.close()


@pytest.fixture(scope="module")
def servers():
    made = {"silent": Server(silent=True), "chatty": Server(silent=False)}
    yield {k: s.port for k, s in made.items()}
    for s in made.values():
        s.close()


def make_fixtures(tmp: Path) -> None:
    """The files and directories that ``{tmp}`` paths of the cases name."""
    os.symlink(tmp / "no-such-dir" / "x.nc", tmp / "dangling")
    os.mkfifo(tmp / "fifo")
    (tmp / "a-dir").mkdir()
    os.symlink(tmp / "a-dir", tmp / "dirlink")
    (tmp / "report-is-dir" / "report.md").mkdir(parents=True)
    (tmp / "store-is-file").mkdir()
    (tmp / "store-is-file" / "store").write_text("not a store\n")
    good = json.loads(REPRODUCER.read_text())
    for i, (field, value) in enumerate(REPLAYS.values()):
        rep = dict(good)
        if value is None:
            rep.pop(field)
        else:
            rep[field] = value
        (tmp / f"replay-{i}.json").write_text(json.dumps(rep))
    for i, data in enumerate(RAW_REPLAYS.values()):
        text = REPRODUCER.read_bytes()
        (tmp / f"raw-{i}.json").write_bytes(text[: len(text) // 2] if data is None else data)


def files_under(root: Path) -> dict[Path, int | None]:
    """Every path under ``root`` with its file's modification time (a directory's changes
    whenever a check probes it with a temporary file, which leaves nothing behind)."""
    return {p: None if p.is_dir() and not p.is_symlink() else p.lstat().st_mtime_ns
            for p in root.rglob("*")}


# -- the battery -----------------------------------------------------------

@pytest.mark.parametrize("c", params())
def test_refused_before_any_work(c: Case, tmp_path, monkeypatch, capsys, no_work, servers):
    tmp = tmp_path / "t"
    tmp.mkdir()
    make_fixtures(tmp)
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    argv = [w.format(tmp=tmp, closed=free_port(), **servers) for w in c.argv]
    before = files_under(tmp_path)
    shown = "slowfast " + " ".join(argv)
    t0 = time.monotonic()
    try:
        with bounded(c.limit_s):
            code = main(argv)
    except (ReachedWork, MemoryError) as exc:
        pytest.fail(f"{shown}: reached {exc!r} before being refused")
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert not (work / PLANTED).exists(), f"{shown}: ran the text as code"
    assert code == 2, f"{shown}: exit {code}, stderr {err!r}"
    assert "Traceback" not in err, f"{shown}: {err}"
    assert len(lines) == 1, f"{shown}: {len(lines)} lines on stderr:\n{err}"
    if not c.no_value:
        assert "expected one argument" not in lines[0], f"{shown}: no range given: {lines[0]}"
    assert any(n in lines[0] for n in c.names), f"{shown}: names none of {c.names}: {lines[0]}"
    after = files_under(tmp_path)
    assert after == before, f"{shown}: changed {set(after.items()) ^ set(before.items())}"
    assert time.monotonic() - t0 < c.limit_s


def test_the_battery_is_large():
    """At least 150 distinct invocations, none of them one that test_bad_input.py makes."""
    import test_bad_input as walk

    ids = [c.id for c in CASES]
    assert len(CASES) >= 150 and len(set(ids)) == len(ids)
    assert len({c.argv for c in CASES}) == len(CASES)
    walked = {(command, option, value) for command, option, _, value in walk.CASES}
    # the walk writes --option=value; "--option -1e-3" is another invocation to argparse
    same = [c.id for c in CASES if len(c.pairs) == 1 and c.pairs[0] in walked
            and not c.pairs[0][2].startswith("-")]
    assert not same, same
    assert set(OPEN) <= set(ids), set(OPEN) - set(ids)


# -- the store: what it reads must be what its name says -------------------------

def _forge(store, task, data: bytes) -> Path:
    """``data`` under ``task``'s name, with a checksum that matches: what a copy or a
    rename by hand leaves, which no checksum can catch."""
    path = store.root / f"{task.key}.{hashlib.sha256(data).hexdigest()[:16]}.nc"
    path.write_bytes(data)
    return path


@pytest.fixture
def toy_store(tmp_path):
    """A finished toy sweep of four tasks: (store, tasks, log, its numbers)."""
    from slowfast.sweeps import Store, run_sweep, toy

    log = tmp_path / "log"
    tasks = toy.tasks(4, log=str(log))
    store = Store(tmp_path / "store")
    run_sweep(tasks, store, local=True, progress=False)
    return store, tasks, log, values(store, tasks)


def _rerun(store, tasks, seconds: float = 30.0) -> dict:
    from slowfast.sweeps import Store, run_sweep

    try:
        with bounded(seconds):
            return run_sweep(tasks, Store(store.root), local=True, progress=False)
    except ReachedWork as exc:
        pytest.fail(f"the sweep did not end: {exc!r}")


def _same(store, tasks, reference) -> None:
    from slowfast.sweeps import Store

    for a, b in zip(values(Store(store.root), tasks), reference, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_task_file_copied_under_another_key_is_recomputed(toy_store, capfd):
    store, tasks, log, reference = toy_store
    data = store.find(tasks[0]).read_bytes()
    store.find(tasks[1]).unlink()
    forged = _forge(store, tasks[1], data)
    capfd.readouterr()
    status = _rerun(store, tasks)
    err = capfd.readouterr().err.splitlines()
    assert [t.label for t in tasks if status[t.key] == "stored"] == ["toy1"]
    assert computed(log)[4:] == ["7-1"]
    assert len(err) == 1 and forged.name in err[0], err
    _same(store, tasks, reference)


def test_a_task_file_from_other_code_is_recomputed(toy_store, capfd):
    """Every attribute that names the code's version or numerics made older, the file
    stored again under a matching checksum: an upgrade must not reuse it."""
    import h5py

    store, tasks, log, reference = toy_store
    path = store.find(tasks[2])
    old = path.with_name("old.nc")
    shutil.copy(path, old)
    with h5py.File(old, "r+") as f:
        marked = [k for k in f.attrs if "version" in k or "numerics" in k]
        for k in marked:
            f.attrs[k] = "0.0.1"
    assert marked, "task files record no version of the code that computed them"
    path.unlink()
    _forge(store, tasks[2], old.read_bytes())
    old.unlink()
    capfd.readouterr()
    status = _rerun(store, tasks)
    err = capfd.readouterr().err.splitlines()
    assert [t.label for t in tasks if status[t.key] == "stored"] == ["toy2"]
    assert computed(log)[4:] == ["7-2"]
    assert len(err) == 1, err
    _same(store, tasks, reference)


def test_a_fifo_with_a_tasks_name_is_set_aside(toy_store, capfd):
    """Opening a FIFO blocks until someone writes to it: the store must not open one."""
    store, tasks, log, reference = toy_store
    store.find(tasks[3]).unlink()
    fifo = store.root / f"{tasks[3].key}.{'0' * 16}.nc"
    os.mkfifo(fifo)
    capfd.readouterr()
    status = _rerun(store, tasks, seconds=5)
    assert status[tasks[3].key] == "stored"
    assert fifo.name in capfd.readouterr().err
    _same(store, tasks, reference)


# -- real processes, a real scheduler, a small disk (slow tier) --------------------

TIMEOUT = 60  # seconds any one process or wait may take


def _toy(store: Path, log: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "slowfast.sweeps.toy", str(store),
                             "--tasks", "8", "--delay", "0.4", "--log", str(log), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _finish(proc: subprocess.Popen) -> tuple[int, str, str]:
    try:
        out, err = proc.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise AssertionError("the process did not end") from None
    return proc.returncode, out, err


def _wait_for(predicate, what: str) -> None:
    deadline = time.monotonic() + TIMEOUT
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


@pytest.fixture(scope="module")
def toy_reference(tmp_path_factory) -> list[np.ndarray]:
    from slowfast.sweeps import Store, run_sweep, toy

    store = Store(tmp_path_factory.mktemp("ref"))
    tasks = toy.tasks(8)
    run_sweep(tasks, store, local=True, progress=False)
    return values(store, tasks)


def _toy_values(root: Path, log: Path, delay: float = 0.4) -> list[np.ndarray]:
    from slowfast.sweeps import Store, toy

    return values(Store(root), toy.tasks(8, delay=delay, log=str(log)))


@pytest.mark.slow  # a scan on a 2-worker local cluster, terminated (15 s, warm compile cache)
def test_sigterm_of_a_sweep_is_one_line_exit_143_and_keeps_finished_tasks(tmp_path):
    out = tmp_path / "scan"
    store = out / "store"
    proc = subprocess.Popen(
        [sys.executable, "-m", "slowfast", "scan", "rob", "--vary",
         "phase=random,synchronised,0.25", "--ensembles", "0.9", "--members", "1000", "--runs",
         "3", "--t-max", "10", "--workers", "2", "-q", "--out-dir", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        _wait_for(lambda: len(list(store.glob("*.nc"))) >= 1, "a finished task")
    finally:
        proc.send_signal(signal.SIGTERM)  # what a batch system or `kill` sends the command
    rc, _, err = _finish(proc)
    assert rc in (143, -signal.SIGTERM), (rc, err)
    # workers that compile (a cold cache) say so on stderr, -q or not: not the message
    lines = [x for x in err.splitlines() if not x.startswith("slowfast: compiling")]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "leaked semaphore" not in err
    kept = list(store.glob("*.nc"))
    assert 1 <= len(kept) < 12 and not list(store.glob(".*.part"))


class _Scheduler:
    """A dask scheduler and (unless not ``workers``) one worker of two threads, as
    separate processes."""

    def __init__(self, workers: bool = True):
        port = free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.procs = [
            subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                              "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet)]
        if workers:
            self.procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", self.address,
                 "--nthreads", "2", "--no-nanny", "--no-dashboard"], **quiet))

    def close(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)


@pytest.mark.slow  # a real scheduler and worker, two sweeps at once (15 s)
def test_two_sweeps_with_their_own_stores_on_one_scheduler_both_complete(tmp_path,
                                                                          toy_reference):
    """The same tasks (same keys) from two sweeps whose stores differ, the second started
    while the first's tasks are still queued: dask must not merge them into one."""
    cluster = _Scheduler()
    log = tmp_path / "log"  # one log: the two sweeps' tasks are the same tasks
    a, b = tmp_path / "a", tmp_path / "b"
    args = ("--scheduler", cluster.address, "--connect-timeout", "60", "--delay", "1.0")
    try:
        first = _toy(a, log, *args)
        _wait_for(lambda: len(list(a.glob("*.nc"))) >= 1, "the first sweep's first task")
        results = [_finish(_toy(b, log, *args)), _finish(first)]
    finally:
        cluster.close()
    for rc, _, err in results:
        assert (rc, err) == (0, ""), err
    for root in (a, b):
        for x, y in zip(_toy_values(root, log, delay=1.0), toy_reference, strict=True):
            np.testing.assert_array_equal(x, y)


@pytest.mark.slow  # a real scheduler that never gets a worker (5 s)
def test_a_sweep_whose_scheduler_has_no_worker_ends_with_one_line(tmp_path):
    from slowfast.errors import SlowfastError
    from slowfast.sweeps import run_sweep, toy

    cluster = _Scheduler(workers=False)
    try:
        t0 = time.monotonic()
        with pytest.raises(SlowfastError) as info:
            run_sweep(toy.tasks(2), tmp_path / "s", scheduler=cluster.address, progress=False,
                      connect_timeout=30, no_worker_timeout=2)
    finally:
        cluster.close()
    assert time.monotonic() - t0 < 30
    assert "\n" not in str(info.value) and "worker" in str(info.value), info.value


@pytest.fixture
def small_disk(tmp_path):
    """A 4 MB tmpfs at ``tmp_path/disk`` where the platform lets the tests mount one."""
    disk = tmp_path / "disk"
    disk.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(disk)],
                          capture_output=True)
    if done.returncode:
        pytest.skip("cannot mount a tmpfs here")
    yield disk
    subprocess.run(["umount", "-l", str(disk)], check=False)


def _fill(disk: Path) -> None:
    with open(disk / "filler", "wb") as fh:
        try:
            while True:
                fh.write(b"\0" * 65536)
                fh.flush()
        except OSError:
            pass
    for p in disk.glob("*.part"):
        p.unlink()


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slow  # a model run in a process of its own, on a full tmpfs (10 s warm)
def test_out_on_a_full_disk_keeps_the_previous_file_and_prints_the_rates(small_disk,
                                                                         capsys):
    out = small_disk / "rates.nc"
    assert main(["model", "rob", "--members", "2", "--runs", "1", "--t-max", "0.5", "-q",
                 "--out", str(out)]) == 0
    capsys.readouterr()
    before = _sha(out)
    _fill(small_disk)
    # a process of its own: a failed netCDF write used to end in a segfault
    done = subprocess.run([sys.executable, "-m", "slowfast", "model", "rob", "--members",
                           "200", "--runs", "6", "--t-max", "10", "-q", "--out", str(out)],
                          capture_output=True, text=True, timeout=TIMEOUT)
    lines = done.stderr.strip().splitlines()
    assert done.returncode > 0, (done.returncode, done.stderr)
    assert len(lines) == 1 and str(out) in lines[0] and "Traceback" not in done.stderr, lines
    assert "rate =" in done.stdout  # the computed numbers are not lost
    assert _sha(out) == before
    assert {p.name for p in small_disk.iterdir()} == {"rates.nc", "filler"}


@pytest.mark.slow  # a tmpfs mounted, filled by a toy sweep, remounted read-only (1 s)
def test_a_complete_read_only_store_is_read(small_disk, toy_reference):
    from slowfast.sweeps import Store, run_sweep, toy

    tasks = toy.tasks(8)
    run_sweep(tasks, Store(small_disk / "s"), local=True, progress=False)
    subprocess.run(["mount", "-o", "remount,ro", str(small_disk)], check=True)
    status = _rerun(Store(small_disk / "s"), tasks)
    assert set(status.values()) == {"cached"}
    _same(Store(small_disk / "s"), tasks, toy_reference)


@pytest.mark.slow  # a compare sweep on a tmpfs (model and direct, loaded from the cache)
def test_figures_that_cannot_be_written_after_a_sweep_are_one_line(small_disk, capsys):
    out = small_disk / "cmp"
    argv = ["compare", *BASE["compare"], "-q", "--out-dir", str(out)]
    assert main(argv) == 0
    stored = files_under(out / "store")
    assert stored and all(p.suffix == ".nc" for p in stored)
    for png in out.glob("*.png"):
        png.unlink()
    _fill(small_disk)
    capsys.readouterr()
    code = main(argv)  # nothing left to compute: only the figures, on a full disk
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code != 0
    assert len(lines) == 1 and ".png" in lines[0] and "Traceback" not in err, lines
    assert files_under(out / "store") == stored
    (small_disk / "filler").unlink()
    assert main(argv) == 0  # the rerun only redraws
    assert files_under(out / "store") == stored
    assert list(out.glob("*.png"))
