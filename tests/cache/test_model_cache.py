"""A real system: the second process does no sympy work and compiles nothing."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from slowfast.cache import location

RUN = textwrap.dedent("""
    import json, sys
    from slowfast.plugins import load
    from slowfast.model import compile_model
    from slowfast.symbolic import derive, numeric
    from slowfast.cache import cache_stats
    from slowfast.cache.compiled import DISPATCHERS
    calls = []
    real = derive.Derivation.__init__
    def counting(self, *a, **k):
        calls.append(1)
        real(self, *a, **k)
    derive.Derivation.__init__ = counting
    system = load().get("rob")
    params = json.loads(sys.argv[1])
    model = compile_model(system, params)
    chunk = model.simulate(__import__("numpy").random.default_rng(1), 0.9, 4, [0.0, 0.5, 1.0])
    stats = [cache_stats(d) for d in DISPATCHERS]
    print(json.dumps({"hits": sum(h for h, _ in stats), "misses": sum(m for _, m in stats),
                      "derivations": len(calls), "module": model.laws.module.__name__,
                      "y": chunk.samples.y.tolist()}))
""")


def _run(params: dict, env: dict) -> dict:
    out = subprocess.run([sys.executable, "-c", RUN, json.dumps(params)], env=env,
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    return {**json.loads(out.stdout.strip().splitlines()[-1]), "stderr": out.stderr}


@pytest.mark.slow  # compiles the ROB model in a fresh cache (9 s); the fast tier has
# tests/cache/test_cache.py's probe for a second process's hits
def test_rob_model_second_process_compiles_nothing(tmp_path):
    env = {**os.environ, location.ENV_DIR: str(tmp_path / "cache"), "SLOWFAST_CACHE": "1"}
    cold = _run({}, env)
    assert cold["misses"] > 0 and cold["derivations"] == 1
    assert "compiling the rob model" in cold["stderr"]
    warm = _run({}, env)
    assert warm["misses"] == 0 and warm["hits"] > 0
    assert warm["derivations"] == 0  # no sympy work either
    assert "compiling" not in warm["stderr"]
    assert warm["y"] == cold["y"]  # the same numbers from the cached code
    assert warm["module"] == cold["module"]


def test_another_parameter_value_is_another_laws_module(tmp_path, monkeypatch):
    from slowfast.cache import state
    from slowfast.plugins import load
    from slowfast.symbolic.numeric import compile_laws, laws_cached

    monkeypatch.setenv(location.ENV_DIR, str(tmp_path / "cache"))
    state.reset()
    try:
        rob = load().get("rob")
        a = compile_laws(rob, {"k": 81.0})  # functions compile lazily: no compile here
        assert laws_cached(rob, {"k": 81.0}) and not laws_cached(rob, {"k": 49.0})
        b = compile_laws(rob, {"k": 49.0})
        assert a.module.__name__ != b.module.__name__
        changed = {k for k in a.module.META if a.module.META[k] != b.module.META[k]}
        assert changed == {"y_range", "bar_frequency"}
        assert a.module.META["bar_frequency"] == pytest.approx(9.0)
        assert b.module.META["bar_frequency"] == pytest.approx(7.0)
    finally:
        monkeypatch.delenv(location.ENV_DIR)
        state.reset()
