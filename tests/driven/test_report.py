"""The driven section of ``slowfast reproduce`` (plugins declare Drive experiments)."""

import json
from dataclasses import replace

from slowfast.api.drive_report import driven_section
from slowfast.spec.experiments import Drive


def test_driven_section_rows_files_and_notes(registry, tmp_path):
    rob = next(e for e in registry.experiments if e.system == "rob")
    mush = next(e for e in registry.experiments if e.system == "mushroom")
    assert any(d.reference == 0.03263 for d in rob.driven)  # declared by the plugin
    exps = [replace(rob, driven=(Drive("0.1*sin(9*t)", t_max=10.0, quick_members=50,
                                       methods=("theory", "model", "direct"),
                                       reference=0.03263, quick_direct=(20, 2, 5.0)),)),
            replace(mush, driven=(Drive("sin(t)", t_max=10.0, methods=("theory",)),))]
    lines = driven_section(exps, quick=True, seed=1, out=tmp_path)
    text = "\n".join(lines)
    assert "| rob | `0.1*sin(9*t)` | theory | — | 0.03263 |" in text
    assert "| rob | `0.1*sin(9*t)` | model | 2 × 50, 10 |" in text
    assert "| rob | `0.1*sin(9*t)` | direct | 2 × 20, 5 |" in text
    assert "epsilon 0.01, stop ratio" in text
    assert "mushroom: no closed-form growth rate" in text
    rows = json.loads((tmp_path / "rob_driven.json").read_text())
    assert [r["method"] for r in rows] == ["theory", "model", "direct"]
    assert (tmp_path / "rob_driven.png").stat().st_size > 1000
    assert (tmp_path / "rob_driven_0_model.nc").exists()
    assert (tmp_path / "rob_driven_0_direct.nc").exists()
    assert not (tmp_path / "mushroom_driven.png").exists()  # nothing to draw
