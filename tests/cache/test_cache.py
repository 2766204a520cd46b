"""The persistent compile cache: hits across processes, misses on change, bad caches.

Cache statistics come from numba's own per-dispatcher counters (``disp.stats``)
and from the files on disk, never from timings.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from slowfast.cache import location, results, state

# A subprocess that makes (or reuses) a generated module, calls it, and reports the
# numba cache statistics of every slowfast dispatcher it touched.
PROBE = textwrap.dedent("""
    import json, sys
    from slowfast.cache import generated_module, jit, cache_stats
    from slowfast.cache.compiled import DISPATCHERS
    scale = float(sys.argv[1])
    src = f'''
    from slowfast.cache import jit
    @jit
    def g(x):
        return x * {scale!r}
    @jit
    def f(x):
        s = 0.0
        for i in range(10):
            s += g(x + i)
        return s
    '''
    mod = generated_module("probe", src)
    if len(sys.argv) > 2:  # a start line shared with other processes: compile at once
        import os, pathlib, time
        pathlib.Path(sys.argv[2] + f".{os.getpid()}").touch()
        while not pathlib.Path(sys.argv[2]).exists():
            time.sleep(0.001)
    value = mod.f(1.0)
    hits = sum(cache_stats(d)[0] for d in DISPATCHERS)
    misses = sum(cache_stats(d)[1] for d in DISPATCHERS)
    print(json.dumps({"value": value, "hits": hits, "misses": misses,
                      "module": mod.__name__}))
""")


def _run(code: str, *args: str, env: dict[str, str]) -> dict:
    out = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return {**json.loads(out.stdout.strip().splitlines()[-1]), "stderr": out.stderr}


@pytest.fixture
def env(tmp_path: Path) -> dict[str, str]:
    return {**os.environ, location.ENV_DIR: str(tmp_path / "cache"), "SLOWFAST_CACHE": "1"}


def test_second_process_hits_and_a_change_misses(env):
    first = _run(PROBE, "2.0", env=env)
    assert first["value"] == 2.0 * sum(1.0 + i for i in range(10))
    assert first["misses"] >= 1 and first["hits"] == 0
    second = _run(PROBE, "2.0", env=env)
    assert (second["hits"], second["misses"]) == (1, 0)  # f loaded, g never needed
    assert second["module"] == first["module"]
    other = _run(PROBE, "3.0", env=env)  # a baked-in value changed: another module
    assert other["module"] != first["module"]
    assert other["misses"] >= 1 and other["hits"] == 0


def test_processes_that_need_a_function_at_once_compile_it_once(env, tmp_path):
    """Two processes released together onto the same uncompiled functions: one
    compiles them (two misses, ``f`` and its callee ``g``), the other waits on the lock
    and loads what it stored; both get the value, and one valid entry is left."""
    go = tmp_path / "go"
    procs = [subprocess.Popen([sys.executable, "-c", PROBE, "5.0", str(go)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    while len(list(tmp_path.glob("go.*"))) < 2 and all(p.poll() is None for p in procs):
        time.sleep(0.01)
    go.touch()
    outs = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1] for o in outs]
    runs = [json.loads(o[0].strip().splitlines()[-1]) for o in outs]
    assert {r["value"] for r in runs} == {5.0 * sum(1.0 + i for i in range(10))}
    assert sorted((r["hits"], r["misses"]) for r in runs) == [(0, 2), (1, 0)], runs
    gen = Path(env[location.ENV_DIR])
    assert not list(gen.rglob("*.tmp.*")) and not list(gen.rglob(".probe_*"))
    modules = list(gen.rglob("probe_*.py"))
    assert len(modules) == 1
    after = _run(PROBE, "5.0", env=env)
    assert (after["hits"], after["misses"]) == (1, 0)


def test_corrupt_entries_warn_once_and_recompile(env):
    _run(PROBE, "7.0", env=env)
    root = Path(env[location.ENV_DIR])
    damaged = 0
    for f in list(root.rglob("*.nbi")) + list(root.rglob("*.nbc")):
        f.write_bytes(f.read_bytes()[: max(1, f.stat().st_size // 2)])
        damaged += 1
    assert damaged
    out = _run(PROBE, "7.0", env=env)
    assert out["value"] == 7.0 * 55.0
    assert "unreadable compile-cache entry" in out["stderr"]
    assert out["stderr"].count("warning") == 1
    again = _run(PROBE, "7.0", env=env)  # the recompiled entry is valid again
    assert (again["hits"], again["misses"]) == (1, 0)


def test_edited_generated_module_is_rewritten_not_imported(env):
    first = _run(PROBE, "11.0", env=env)
    path = next(Path(env[location.ENV_DIR]).rglob("probe_*.py"))
    path.write_text(path.read_text().replace("11.0", "12.0"))
    out = _run(PROBE, "11.0", env=env)
    assert out["value"] == first["value"]
    assert "11.0" in path.read_text()


def test_read_only_cache_warns_once_and_compiles_in_memory(tmp_path):
    root = tmp_path / "ro"
    root.mkdir()
    root.chmod(0o500)
    try:
        if os.access(root, os.W_OK):  # running as root: permissions are not enforced
            (root / "blocker").write_text("")
            env = {**os.environ, location.ENV_DIR: str(root / "blocker" / "cache")}
        else:
            env = {**os.environ, location.ENV_DIR: str(root / "cache")}
        out = _run(PROBE, "13.0", env=env)
    finally:
        root.chmod(0o700)
    assert out["value"] == 13.0 * 55.0
    assert out["stderr"].count("compile cache at") == 1 and "compiling in memory" in out["stderr"]
    assert out["hits"] == 0


def test_full_disk_during_a_cache_write_is_a_warning(env, monkeypatch):
    code = textwrap.dedent("""
        import errno
        from numba.core import caching
        def full(self, *a, **k):
            raise OSError(errno.ENOSPC, "No space left on device")
        caching.IndexDataCacheFile._save_index = full
        caching.IndexDataCacheFile._save_data = full
    """) + PROBE
    out = _run(code, "17.0", env=env)
    assert out["value"] == 17.0 * 55.0
    assert "cannot write the compile cache" in out["stderr"]
    assert out["stderr"].count("warning") == 1


def test_fingerprint_follows_every_source_file(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(location, "_package_dirs", lambda: [pkg])
    location.fingerprint.cache_clear()
    before = location.fingerprint()
    (pkg / "a.py").write_text("x = 2\n")
    location.fingerprint.cache_clear()
    assert location.fingerprint() != before
    location.fingerprint.cache_clear()


def test_real_packages_are_fingerprinted():
    dirs = {d.name for d in location._package_dirs()}
    assert "slowfast" in dirs
    assert {"slowfast_rob", "slowfast_stadium", "slowfast_mushroom"} <= dirs


def test_listing_the_systems_imports_no_compiler(tmp_path):
    # the fingerprint names the compiler versions; `slowfast list` and `derive` compile
    # nothing, and importing numba to read its version cost them 0.2 s
    code = ("import sys\nfrom slowfast.cache import location\nlocation.fingerprint()\n"
            "from slowfast.plugins import registry\nassert registry().systems\n"
            "print(sorted(m for m in ('numba', 'llvmlite') if m in sys.modules))")
    env = {**os.environ, "SLOWFAST_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_memo_detects_corruption_and_recomputes(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(location.ENV_DIR, str(tmp_path / "c"))
    state.reset()
    try:
        calls = []

        def build():
            calls.append(1)
            return {"answer": 42}

        assert results.memo("demo", (1, "a"), build) == {"answer": 42}
        assert results.memo("demo", (1, "a"), build) == {"answer": 42}
        assert len(calls) == 1
        (f,) = (tmp_path / "c").rglob("demo-*.pkl")
        f.write_bytes(f.read_bytes()[:-3])
        assert results.memo("demo", (1, "a"), build) == {"answer": 42}
        assert len(calls) == 2
        assert "corrupt cache entry" in capsys.readouterr().err
        assert results.memo("demo", (2, "a"), build) == {"answer": 42}  # other key: computed
        assert len(calls) == 3
    finally:
        monkeypatch.delenv(location.ENV_DIR)
        state.reset()


def test_description_text_is_stable_and_sensitive():
    import sympy as sp

    from slowfast.plugins import load

    rob = load().get("rob")
    assert results.describe(rob) == results.describe(rob)
    y = sp.Symbol("y", real=True)
    assert results.describe(sp.sqrt(y)) != results.describe(sp.sqrt(sp.Symbol("y")))
    assert results.key(rob, {"k": 81.0}) != results.key(rob, {"k": 49.0})


def test_info_and_clear(tmp_path, monkeypatch):
    from slowfast import cache

    monkeypatch.setenv(location.ENV_DIR, str(tmp_path / "c"))
    state.reset()
    try:
        results.memo("demo", (3,), lambda: 3)
        info = cache.info()
        assert info["root"] == str(tmp_path / "c") and info["files"] >= 1
        assert info["generations"][0]["current"]
        out = cache.clear()
        assert out["removed_files"] == info["files"]
        assert cache.info()["files"] == 0
    finally:
        monkeypatch.delenv(location.ENV_DIR)
        state.reset()


def test_pruning_keeps_recently_used_generations(tmp_path, monkeypatch):
    monkeypatch.setenv(location.ENV_DIR, str(tmp_path))
    gens = []
    for i in range(6):
        g = tmp_path / f"gen{i}"
        (g / "data").mkdir(parents=True)
        (g / "last-used").write_text("0\n")
        os.utime(g / "last-used", (1000.0 * (i + 1),) * 2)  # long ago, gen5 newest
        gens.append(g)
    os.utime(gens[2] / "last-used")  # gen2 used just now: kept, and counts among the 2
    removed = location.prune(keep=2, current=gens[3])  # current: kept whatever its age
    assert sorted(p.name for p in removed) == ["gen0", "gen1", "gen4", "gen5"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gen2", "gen3"]
    (gens[1] / "data").mkdir(parents=True)
    (gens[1] / "last-used").write_text("0\n")  # used now: beyond keep, but never pruned
    assert [p.name for p in location.prune(keep=1)] == ["gen3"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gen1", "gen2"]


def test_fingerprint_does_not_depend_on_the_order_plugins_are_found(monkeypatch):
    """Entry points come in sys.path order, which differs between a pytest worker and the
    `slowfast cache warm` process that warmed the cache for it: same packages, same
    generation (else the warmed kernels are compiled again)."""
    dirs = location._package_dirs()
    assert len(dirs) >= 4
    fp = location.fingerprint.__wrapped__
    monkeypatch.setattr(location, "_package_dirs", lambda: list(dirs))
    a = fp()
    monkeypatch.setattr(location, "_package_dirs", lambda: list(reversed(dirs)))
    assert fp() == a
    monkeypatch.setattr(location, "_package_dirs", lambda: list(dirs[:-1]))
    assert fp() != a  # a package fewer is another generation


def test_warm_reports_a_failing_part_and_does_the_others():
    """Parts are served to worker processes from one queue; a part that fails is its
    system's ``error``, and the other parts still run (plate: no table, nothing to do)."""
    from slowfast.api.cache import warm_parts

    out = warm_parts(["plate", "nosuch", "plate"], jobs=2, model=False)
    assert out["plate"] == {}
    assert out["nosuch"]["error"].startswith("PluginError: unknown system 'nosuch'")
