"""Every bad input refused: each option of each ``slowfast`` subcommand, given bad values.

The walk is generated from the parser itself (``slowfast.cli.build_parser()``), so a new
option or subcommand is walked as soon as it is registered. Each case runs in-process,
in an empty working directory, and must end with exactly one line on stderr that names
the option (or the bad value), exit status 2, no traceback, and no file left behind.
Work that costs time (a numba compile, a dask cluster, a sweep) is forbidden during the
walk: a case that reaches it fails, since validation must come first.

Numeric options get every generic bad value (negative, zero, nan, inf, huge, not a number,
empty, a fraction for integers) except those listed in ``VALID`` (with the reason they
are fine). String options get the values in ``BAD_TEXT`` by destination; a string option
missing there fails ``test_every_text_option_has_bad_values`` until its bad values are
written down. Flags get an explicit value (``--json=1``).
"""

from __future__ import annotations

import argparse
import socket
from pathlib import Path

import pytest
from work_guards import ReachedWork, bounded, forbid_work

from slowfast.cli import build_parser, main

#: A cheap valid invocation of each subcommand; each case replaces one option of it.
BASE: dict[str, list[str]] = {
    "list": [],
    "derive": ["rob"],
    "model": ["rob", "--members", "2", "--runs", "1", "--t-max", "0.5"],
    "direct": ["rob", "--members", "2", "--runs", "1", "--t-max", "0.5", "--m", "1e-3"],
    "compare": ["rob", "--masses", "1e-3", "--ensembles", "0.9", "--members", "2", "--runs",
                "1", "--model-members", "2", "--model-runs", "1", "--t-max", "0.5", "--local"],
    "reproduce": ["--quick", "--systems", "rob", "--members", "2", "--runs", "1",
                  "--model-members", "2", "--model-runs", "1", "--no-portraits", "--local"],
    "scan": ["rob", "--vary", "phase=random", "--ensembles", "0.9", "--members", "2",
             "--runs", "1", "--t-max", "0.5", "--local"],
    "cache": ["info"],
    "drive": ["rob", "--motion", "0.1*sin(9*t)", "--method", "model", "--members", "2",
              "--runs", "1", "--t-max", "0.5"],
    "stress": ["rob", "--collisions", "1e4", "--tables", "1", "--members", "2", "--out-dir",
               "stress-out"],
    "draw": ["rob"],
    "check": ["rob", "--points", "1", "--samples", "1000", "--flights", "100"],
}

#: Options that only act with another choice get that base instead.
BASE_FOR: dict[tuple[str, str], list[str]] = {
    ("cache", "systems"): ["warm", "rob"],
    ("cache", "--jobs"): ["warm", "rob"],
}

HUGE_INT, HUGE_FLOAT = str(10**21), "1e300"
GENERIC_NUMBERS = {"negative": "-1", "zero": "0", "nan": "nan", "inf": "inf",
                   "minus-inf": "-inf", "huge": None, "text": "abc", "empty": ""}

#: Generic bad values that are valid for an option, and why.
VALID: dict[str, dict[str, str]] = {
    "seed": {"zero": "any integer >= 0 seeds a SeedSequence",
             "huge": "SeedSequence takes integers of any size"},
    "fit_start": {"zero": "the fit window may start at t = 0"},
    "batch": {"huge": "a batch larger than the ensemble is one batch"},
    "threshold": {"huge": "a threshold never reached is reported as 'rate undefined'"},
    "jobs": {"huge": "cache warm starts at most one process per part"},
    "max_events": {"huge": "a budget of 1e300 events lets every run through"},
    "y_b": {"zero": "the bar's rest position"},
    "y": {"zero": "the bar's rest position"},
}

#: Cases that fail today in code still being written by its owner (reported to them);
#: xfail, not strict, so the summary shows them until they are fixed.
KNOWN_OPEN: dict[tuple[str, str, str], str] = {}

#: Bad values of the options that take text, by destination. ``{file}`` is an existing
#: file that slowfast did not write, ``{dir}`` an existing directory, ``{closed}`` a
#: local port where nothing listens.
BAD_TEXT: dict[str, list[str]] = {
    "name": ["", "no-such-system", "rob "],
    "action": ["", "no-such-action"],
    "param": ["", "k", "=1", "k=", "k=abc", "k=nan", "k=inf", "k=-1", "no_such=1"],
    "motion_param": ["", "a", "=1", "a=abc", "a=nan"],
    "masses": ["", ",", "abc", "0", "-1e-3", "1", "nan", "inf", "1e-3,abc"],
    "ensembles": ["", ",", "abc", "0", "1", "-0.5", "1.5", "nan"],
    "systems": ["", ",", "no-such-system"],
    "vary": ["", "k", "k=", "=1,2", "no_such=1,2", "k=abc", "k=-1", "phase=bogus", "dt=-1"],
    "phase": ["", "bogus", "nan", "inf", "-0.1", "1.5"],
    "initial": ["", "bogus"],
    "method": ["", "bogus"],
    "motion": ["", "sin(", "t**", "no_such_function(t)", "nan", "zoo"],
    # a slow potential: not an expression, an unknown name, no well, not confining
    "potential": ["", "y**", "__import__('os')", "y**2 + z", "2*y", "-y**2", "nan"],
    "out": ["", "{dir}", "{dir}/no-such-dir/x.nc", "{file}/x.nc"],
    "out_dir": ["", "{file}", "{file}/sub"],
    "scheduler": ["", "notanaddress", "tcp://:x", "tcp://127.0.0.1:{closed}"],
    # slowfast direct --replay: a file that does not exist, a directory, one that is not ours
    "replay": ["", "{dir}/no-such-file.json", "{dir}", "{file}"],
}

#: Other words that name an option in a message: a parameter by its own name, a
#: positional by what it is.
ALIASES: dict[str, tuple[str, ...]] = {"name": ("system",), "systems": ("system",),
                                       "action": ("action",)}

NO_VALUE = (argparse._StoreTrueAction, argparse._StoreFalseAction, argparse._CountAction,
            argparse.BooleanOptionalAction)
SKIP = (argparse._HelpAction, argparse._VersionAction)


def subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def numeric_values(action: argparse.Action) -> dict[str, str]:
    values = dict(GENERIC_NUMBERS, huge=HUGE_INT if action.type is int else HUGE_FLOAT)
    if action.type is int:
        values["fraction"] = "1.5"
    for kind in VALID.get(action.dest, {}):
        values.pop(kind)
    return values


def bad_values(action: argparse.Action) -> dict[str, str]:
    if isinstance(action, NO_VALUE):
        return {"explicit-value": "1"}
    if action.type in (int, float):
        return numeric_values(action)
    if action.choices is not None and action.dest not in BAD_TEXT:
        return {"unknown": "no-such-choice", "empty": ""}
    return {v or "empty": v for v in BAD_TEXT.get(action.dest, [])}


def long_name(action: argparse.Action) -> str:
    """``--param`` for ``-p/--param``; a positional's destination."""
    strings = action.option_strings
    return next((s for s in strings if s.startswith("--")), strings[0]) if strings else action.dest


def cases() -> list[tuple[str, str, str, str]]:
    """``(command, option, kind, value)`` for every subcommand, option and bad value."""
    out = []
    for command, parser in subparsers().items():
        for action in parser._actions:
            if isinstance(action, SKIP):
                continue
            option = long_name(action)
            for kind, value in bad_values(action).items():
                out.append((command, option, kind, value))
    return out


CASES = cases()


def argv_for(command: str, option: str, value: str, parser: argparse.ArgumentParser
             ) -> list[str]:
    base = list(BASE_FOR.get((command, option), BASE[command]))
    actions = {s: a for a in parser._actions for s in a.option_strings}
    if not option.startswith("-"):  # a positional: the base's leading words, in order
        positionals = [a.dest for a in parser._actions if not a.option_strings]
        base[positionals.index(option)] = value
        return [command, *base]
    action = actions[option]
    strip = set(action.option_strings)
    if option == "--scheduler":
        strip.add("--local")  # --local with --scheduler is an error of its own
    kept, skip = [], False
    for word in base:
        if skip:
            skip = False
            continue
        if word in strip:
            skip = word in actions and not isinstance(actions[word], NO_VALUE)
            continue
        kept.append(word)
    if option == "--scheduler":
        kept += ["--connect-timeout", "0.5"]
    return [command, *kept, f"{option}={value}"]  # `=`: "-1" and "-inf" stay values


@pytest.fixture
def guarded(monkeypatch):
    """Forbid compiles, dask clusters and sweeps while a bad input is refused."""
    forbid_work(monkeypatch)


@pytest.fixture
def bounded30():
    """A case that missed its check must fail, not take the machine."""
    with bounded(30):
        yield


def closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def files_under(root: Path) -> set[Path]:
    return {p for p in root.rglob("*")}


def params() -> list:
    return [pytest.param(c, o, k, v, id=f"{c} {o} {k}",
                         marks=[pytest.mark.xfail(reason=KNOWN_OPEN[c, o, k], strict=False)]
                         if (c, o, k) in KNOWN_OPEN else [])
            for c, o, k, v in CASES]


@pytest.mark.parametrize("command, option, kind, value", params())
def test_bad_value_is_refused(command, option, kind, value, tmp_path, monkeypatch, capsys,
                              guarded, bounded30):
    work = tmp_path / "cwd"
    work.mkdir()
    afile = tmp_path / "not-ours.txt"
    afile.write_text("a file slowfast did not write\n")
    value = value.format(file=afile, dir=tmp_path, closed=closed_port())
    monkeypatch.chdir(work)
    parser = subparsers()[command]
    argv = argv_for(command, option, value, parser)
    before = files_under(tmp_path)
    try:
        code = main(argv)
    except (ReachedWork, MemoryError) as exc:
        pytest.fail(f"slowfast {argv[0]} {option}={value!r} reached {exc!r} before being "
                    "refused")
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    shown = " ".join(argv)
    assert code == 2, f"{shown}: exit {code}, stderr {err!r}"
    assert "Traceback" not in err, f"{shown}: {err}"
    assert len(lines) == 1, f"{shown}: {len(lines)} lines on stderr:\n{err}"
    action = parser._option_string_actions.get(option)
    names = {option, *(action.option_strings if action else ()), *ALIASES.get(option, ())}
    if value.strip():
        names |= {value.strip(), value.partition("=")[0].strip() or value}
    assert any(n in lines[0] for n in names), f"{shown}: does not name {option}: {lines[0]}"
    assert files_under(tmp_path) == before, f"{shown}: left {files_under(tmp_path) - before}"


def test_every_subcommand_has_a_base_invocation():
    assert set(subparsers()) <= set(BASE), set(subparsers()) - set(BASE)


def test_every_text_option_has_bad_values():
    missing = sorted({f"slowfast {c} {long_name(a)}"
                      for c, p in subparsers().items() for a in p._actions
                      if not isinstance(a, SKIP + NO_VALUE) and a.type not in (int, float)
                      and a.choices is None and a.help != argparse.SUPPRESS
                      and a.dest not in BAD_TEXT})
    assert not missing, missing


def test_the_walk_is_large():
    """A guard against a walk that silently shrank (a parser that failed to build)."""
    commands = {c for c, *_ in CASES}
    assert {"model", "direct", "compare", "scan", "reproduce"} <= commands
    assert len(CASES) > 300
