"""The command line: list, derive, and clean errors for user mistakes."""

import json

import pytest
import sympy as sp

from slowfast.testing import run_cli as run


def test_list(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    for name in ("rob", "stadium", "mushroom"):
        assert name in out


@pytest.mark.parametrize("before", [None, "svg"])
def test_a_command_leaves_the_environment_as_it_was(before):
    """``main`` draws with Agg while it runs, then puts ``MPLBACKEND`` back: it had
    leaked into a test worker, whose Jupyter kernel (the docs notebook's test) then drew
    no inline figure. (A fresh process: matplotlib not imported yet.)"""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    if before is not None:
        env["MPLBACKEND"] = before
    code = ("import os, sys; from slowfast.cli import main; r = main(['list']); "
            "assert 'matplotlib' not in sys.modules or r == 0; "
            "print(repr(os.environ.get('MPLBACKEND')))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == repr(before)


_COUNT_COLLECTIONS = """
import gc, runpy, sys
runs = []
gc.callbacks.append(lambda phase, info: runs.append(1) if phase == "start" else None)
sys.argv = ["slowfast", *sys.argv[1:]]
try:
    runpy.run_module("slowfast", run_name="__main__", alter_sys=True)
finally:
    print("collections", len(runs), gc.get_threshold()[0], file=sys.stderr)
"""


def test_the_command_process_collects_rarely_while_it_imports():
    """``python -m slowfast`` (and the ``slowfast`` executable) raise the collector's
    threshold: a command imports ~1e6 long-lived objects, which CPython's default
    thresholds walk ~400 times (docs/performance.md, Start-up)."""
    import subprocess
    import sys

    from slowfast.own_process import THRESHOLD

    out = subprocess.run([sys.executable, "-c", _COUNT_COLLECTIONS, "list"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    _, count, threshold = out.stderr.strip().splitlines()[-1].split()
    assert int(threshold) == THRESHOLD
    assert int(count) < 40  # ~180 with the default thresholds


def test_main_called_in_a_process_leaves_its_collector_alone():
    import gc

    from slowfast.cli import main

    before = gc.get_threshold()
    assert main(["list"]) == 0
    assert gc.get_threshold() == before


def test_derive_json_rob(capsys):
    code, out, _ = run(capsys, "derive", "rob", "--json")
    assert code == 0
    rep = json.loads(out)
    h = sp.Symbol("h", real=True)
    J_up = sp.sympify(rep["components"]["up"]["J"], locals={"h": h})
    assert sp.simplify(J_up.subs(h, 2) - sp.sympify("sqrt(E_p)*(1 - y)")) == 0
    assert set(rep["components"]["up"]) >= {"J", "force", "U_eff"}
    assert rep["rules"][0]["type"] == "scheduled_split"
    assert isinstance(rep["y_f"], float) and isinstance(rep["J_f"], float)


def test_derive_json_mushroom_numeric_G(capsys):
    code, out, _ = run(capsys, "derive", "mushroom", "--json")
    rep = json.loads(out)
    assert code == 0
    assert rep["components"]["stem"]["G_closed"] is False
    assert "tabulated" in rep["components"]["stem"]["G_numeric"]
    assert rep["y_f"] == pytest.approx(-0.2445, abs=2e-4)
    kinds = [r["type"] for r in rep["rules"]]
    assert kinds == ["leaky_capture", "return_release"]


def test_derive_latex(capsys):
    code, out, _ = run(capsys, "derive", "stadium", "--latex")
    assert code == 0 and "\\pi" in out


@pytest.mark.parametrize("param, needle", [
    ("k=-1", "parameter k = -1.0 is outside its allowed range (0, inf)"),
    ("nope=1", "unknown parameter(s) nope"),
    ("k", "KEY=VALUE"),
    ("k=abc", "must be a number"),
])
def test_bad_param_exits_2_with_one_line(capsys, param, needle):
    code, out, err = run(capsys, "derive", "rob", "--param", param)
    assert code == 2
    assert needle in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_unknown_system(capsys):
    code, _, err = run(capsys, "derive", "nosuch")
    assert code == 2 and "unknown system" in err
