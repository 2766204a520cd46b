"""The table held against the description: installed systems pass, planted mistakes fail.

Everything here is numpy on the frozen table (no kernel compile), a second or so each.
"""

from __future__ import annotations

import dataclasses
import json

import pytest
import sympy as sp

import slowfast
from slowfast.cli import main
from slowfast.direct.held import table_checks
from slowfast.errors import ParameterError
from slowfast.spec import Ergodic
from slowfast.testing import check_table, described


@pytest.mark.parametrize("name", ["rob", "stadium", "mushroom", "sinai"])
def test_installed_systems_pass(name, capsys):
    code = main(["check", name, "--points", "3", "--samples", "50000", "--flights", "5000",
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    failed = [r for r in out["rows"] if not r["passed"]]
    assert code == 0 and out["passed"] and not failed, failed
    checks = {r["check"] for r in out["rows"]}
    assert {"area", "perimeter", "santalo", "spring:U"} <= checks
    assert any(c.startswith("volume:") for c in checks)


def _sinai_without_disk():
    spec, _ = described(slowfast.system("sinai"))
    a, top, l0 = sp.symbols("a top l0", real=True)
    wrong = 2 * sp.pi * 2 * a * (top + l0 - slowfast.spec.y)  # the disk left out
    return dataclasses.replace(spec, components=(Ergodic("billiard", wrong),))


def test_a_disk_left_out_of_the_volume_fails_naming_the_area():
    wrong = _sinai_without_disk()
    with pytest.raises(AssertionError, match="volume:billiard"):
        check_table(wrong, points=2, samples=50000)
    rows = table_checks(wrong, wrong.resolve(None), points=2, samples=50000, flights=2000)
    failed = {r.check for r in rows if not r.passed}
    assert failed == {"volume:billiard"}  # the table itself is right: area, Santalo hold


def test_a_spring_off_the_bar_rest_is_refused():
    # the wall comes from the description, so the only way a spring can disagree with the
    # table is a minimum away from the bar's rest
    spec, _ = described(slowfast.system("sinai"))
    k = sp.Symbol("k", real=True)
    wrong = dataclasses.replace(spec, potential=k * (slowfast.spec.y - sp.Rational(1, 10))**2)
    with pytest.raises(ParameterError, match="minimum at y = 0.1.*cannot be built"):
        table_checks(wrong, wrong.resolve(None), points=2, samples=20000, flights=2000)


def test_mushroom_trapped_fraction_is_measured_where_the_throat_narrows():
    spec, p = described(slowfast.system("mushroom"))
    rows = table_checks(spec, p, points=1, at=(p["y_f"],), samples=100000, flights=2000)
    (row,) = [r for r in rows if r.check == "fraction:stem:trapped" and r.y == p["y_f"]]
    assert row.passed and row.expected > 0.05 and row.error > 0
    (stays,) = [r for r in rows if r.check == "fraction:stem:stays" and r.y == p["y_f"]]
    assert stays.passed and "of 500 traced" in stays.note


def test_a_wrong_lost_volume_fails():
    spec, p = described(slowfast.system("mushroom"))
    stem = spec.components[0]
    wrong = dataclasses.replace(spec, components=(
        dataclasses.replace(stem, lost_volume=2 * stem.lost_volume), *spec.components[1:]))
    rows = table_checks(wrong, p, points=1, at=(p["y_f"],), samples=100000, flights=2000)
    assert "fraction:stem:trapped" in {r.check for r in rows if not r.passed}


def test_cli_check_refuses_a_position_outside_the_range(capsys):
    assert main(["check", "rob", "--y", "0.5"]) == 2
    err = capsys.readouterr().err
    assert "--y" in err and len(err.strip().splitlines()) == 1


def test_cli_check_exits_1_naming_the_area_mismatch(monkeypatch, capsys):
    import slowfast.cli.check as check

    monkeypatch.setattr(check, "bound_system", lambda args: slowfast.system(
        _sinai_without_disk()))
    code = main(["check", "sinai", "--points", "2", "--samples", "20000", "--flights", "2000"])
    out, err = capsys.readouterr()
    assert code == 1
    assert "volume:billiard" in err and "fail" in err
    assert sum("FAIL" in line for line in out.splitlines()) == 2


def test_a_system_without_a_table_refuses_its_volumes_for_a_reason(capsys):
    # the plate is d = 3: the direct simulation takes planar tables only
    code = main(["check", "plate", "--json"])
    out, err = capsys.readouterr()
    rows = json.loads(out)["rows"]
    assert code == 0 and {r["check"] for r in rows} == {"volume:up", "volume:down",
                                                         "volume:open"}
    assert all(r["passed"] is None and "d = 3" in r["refused"] for r in rows)
    assert "no row could be measured" in err
    code = main(["check", "plate"])
    assert code == 0 and capsys.readouterr().out.count("refused") == 3


def test_a_table_of_another_dimension_fails_and_refuses_the_volumes():
    spec, p = described(slowfast.system("sinai"))
    wrong = dataclasses.replace(spec, d=3)
    rows = table_checks(wrong, p, points=1, samples=20000, flights=2000)
    assert {r.check for r in rows if r.failed} == {"dimension"}
    (vol,) = [r for r in rows if r.check == "volume:billiard"]
    assert vol.refused and not vol.failed and "d = 2" in vol.refused


@pytest.mark.slow  # runs the sinai's own direct kernel (a compile on an empty cache)
def test_dynamics_rows_hold_energy_and_containment(capsys):
    code = main(["check", "sinai", "--points", "1", "--samples", "20000", "--flights",
                 "2000", "--dynamics", "--json"])
    rows = {r["check"]: r for r in json.loads(capsys.readouterr().out)["rows"]}
    assert code == 0
    for name in ("energy", "containment:walls", "containment:bar", "aborted"):
        assert rows[name]["passed"], rows[name]
    assert 0 < rows["energy"]["value"] < 1e-10 and "events" in rows["energy"]["note"]
