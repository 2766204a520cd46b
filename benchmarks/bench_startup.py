"""What the user waits for: whole commands in fresh processes, cold cache then warm.

Run: ``python benchmarks/bench_startup.py [--baseline REV] [--json]``.

Each command of ``COMMANDS`` runs twice in a fresh process with an empty
compile cache of its own (``SLOWFAST_CACHE_DIR`` set to a temporary folder): the
first call compiles (and fills the cache), the second is what every later call
costs. Reported per call: wall time, and the CPU time of the process
(``RUSAGE_CHILDREN``), which stays honest on a shared machine.

``--baseline REV`` also times the same commands from git revision ``REV`` (e.g.
``HEAD~10`` or a tag), installed into a throw-away virtual environment
(created once under ``--venvs``, default ``/tmp/slowfast-bench-venvs``); old and
new calls alternate, so both see the same machine load.

``--e2e`` adds the end-to-end throughput check: ``slowfast direct rob --m 1e-7
--ensemble 0.9 --members 6000 --runs 1 --t-max 50 --json`` (warm), its bar
collisions per process CPU-second, beside the kernel's own rate measured in a
warm process on the same states (``--e2e-members`` scales it down).

``--bytecode`` lets the timed processes write Python's bytecode cache (``__pycache__``)
where the environment forbids it (``PYTHONDONTWRITEBYTECODE``, set on the machines
these figures come from): a user's editable install caches slowfast's bytecode on its
first run, whereas under that variable every command compiles slowfast's and the
plugins' modules from source again (third-party packages bring theirs from pip).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = (
    "derive mushroom --json",
    "direct rob --m 1e-5 --members 8 --t-max 0.1",
    "model rob --members 10 --t-max 1",
    "direct mushroom --m 1e-5 --members 8 --t-max 1",
    "model mushroom --members 10 --t-max 1",
)


def timed(argv: list[str], env: dict[str, str]) -> tuple[float, float, str]:
    """``(wall_s, cpu_s, stdout)`` of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    # a neutral working directory: `python -m` puts it first on sys.path, and a checkout
    # there would shadow the installed version being timed
    out = subprocess.run(argv, env=env, capture_output=True, text=True,
                         cwd=tempfile.gettempdir())
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({out.returncode}):\n{out.stderr[-2000:]}")
    return wall, cpu, out.stdout


def baseline_python(rev: str, venvs: Path) -> Path:
    """A venv with slowfast at ``rev`` installed (made once)."""
    target = venvs / rev
    py = target / "bin" / "python"
    if py.exists():
        return py
    src = venvs / f"{rev}-src"
    if not src.exists():
        src.mkdir(parents=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
    subprocess.run([sys.executable, "-m", "venv", str(target)], check=True)
    extras = [f"-e{p}" for p in sorted(str(d) for d in (src / "examples").iterdir() if d.is_dir())]
    subprocess.run([str(py), "-m", "pip", "install", "-q", "-e", str(src), *extras], check=True)
    return py


def slowfast_argv(python: Path | str, command: str) -> list[str]:
    return [str(python), "-m", "slowfast", *shlex.split(command)]


def base_env(bytecode: bool) -> dict[str, str]:
    """The timed processes' environment; ``bytecode``: they may cache bytecode."""
    env = {**os.environ, "SLOWFAST_CACHE": "1"}
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def startup(pythons: dict[str, str], reps: int, bytecode: bool) -> dict:
    env0 = base_env(bytecode)
    rows = {}
    for command in COMMANDS:
        rows[command] = {label: {"first": [], "second": []} for label in pythons}
        for _ in range(reps):
            for label, py in pythons.items():  # alternate old and new
                with tempfile.TemporaryDirectory(prefix="sf-bench-cache-") as cache:
                    env = {**env0, "SLOWFAST_CACHE_DIR": cache}
                    for which in ("first", "second"):
                        wall, cpu, _ = timed(slowfast_argv(py, command), env)
                        rows[command][label][which].append({"wall_s": wall, "cpu_s": cpu})
                        print(f"{label:8s} {which:6s} {wall:7.2f} s wall {cpu:7.2f} s cpu  "
                              f"slowfast {command}", file=sys.stderr, flush=True)
    return rows


def e2e(python: str, members: int, bytecode: bool) -> dict:
    """Whole-command bar collisions per CPU-second beside the kernel's own (warm)."""
    command = (f"direct rob --m 1e-7 --ensemble 0.9 --members {members} --runs 1 "
               "--t-max 50 --json")
    env = base_env(bytecode)
    timed(slowfast_argv(python, command.replace(f"--members {members}", "--members 2")
                        .replace("--t-max 50", "--t-max 0.1")), env)  # warm the cache
    wall, cpu, out = timed(slowfast_argv(python, command), env)
    data = json.loads(out)
    bar = _find(data, "count_bar_collisions")
    kernel = subprocess.run([python, __file__, "--kernel-rate", str(members)], env=env,
                            capture_output=True, text=True, check=True)
    k = json.loads(kernel.stdout)
    return {"command": f"slowfast {command}", "wall_s": wall, "cpu_s": cpu,
            "bar_collisions": bar, "command_rate": bar / cpu, "kernel_rate": k["rate"],
            "kernel_cpu_s": k["cpu_s"], "ratio": bar / cpu / k["rate"]}


def _find(obj, key):
    """The value of ``key`` anywhere in a JSON object (summed over lists of runs)."""
    if isinstance(obj, dict):
        if key in obj:
            return obj[key]
        for v in obj.values():
            r = _find(v, key)
            if r is not None:
                return r
    if isinstance(obj, list):
        vals = [r for r in (_find(v, key) for v in obj) if r is not None]
        return sum(vals) if vals else None
    return None


def kernel_rate(members: int) -> None:
    """Bar collisions per CPU-second of the warm kernel alone, on the command's states."""
    from slowfast.analysis.ensembles import run_generators
    from slowfast.direct.engine import initial_states, simulate
    from slowfast.plugins import load
    from slowfast.report.runs import sample_times

    rob = load().get("rob")
    p = rob.resolve({})
    try:
        from slowfast.direct.engine import system_table
    except ImportError:  # (a revision from before the walls came from the description)
        table = rob.table(p)
    else:
        table = system_table(rob, p)
    E = rob.total_energy(p)
    state = initial_states(table, 1e-7, E, 0.9, members, run_generators(1, 1)[0])
    t = sample_times("rob", {}, 50.0, None)  # the command's grid
    simulate(table, 1e-7, E, *(a[:2] for a in state), t[:2])  # compile / load
    c0 = time.process_time()
    bar = 0
    for j in range(0, members, 2000):  # the command's batches
        s = simulate(table, 1e-7, E, *(a[j:j + 2000] for a in state), t)
        bar += s.counters["bar_collisions"]
    cpu = time.process_time() - c0
    print(json.dumps({"rate": bar / cpu, "cpu_s": cpu}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", metavar="REV", help="also time git revision REV")
    ap.add_argument("--venvs", type=Path, default=Path("/tmp/slowfast-bench-venvs"))
    ap.add_argument("--reps", type=int, default=1,
                    help="repetitions per command, and command/kernel pairs of --e2e (default 1)")
    ap.add_argument("--e2e", action="store_true", help="add the end-to-end throughput check")
    ap.add_argument("--e2e-members", type=int, default=6000)
    ap.add_argument("--no-startup", action="store_true", help="skip the command table")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--bytecode", action="store_true",
                    help="let the timed processes cache bytecode (PYTHONDONTWRITEBYTECODE off)")
    ap.add_argument("--kernel-rate", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.kernel_rate:
        kernel_rate(args.kernel_rate)
        return
    pythons = {"new": sys.executable}
    if args.baseline:
        pythons = {"old": str(baseline_python(args.baseline, args.venvs)), **pythons}
    result: dict = {"python": sys.version.split()[0], "cpus": os.cpu_count(),
                    "bytecode_written": "PYTHONDONTWRITEBYTECODE" not in base_env(args.bytecode)}
    if not args.no_startup:
        result["startup"] = startup(pythons, args.reps, args.bytecode)
    if args.e2e:
        # command and kernel alternate, --reps pairs: on a shared machine one pair's ratio
        # scatters by several per cent, the median of the pairs' ratios much less
        pairs = [e2e(sys.executable, args.e2e_members, args.bytecode)
                 for _ in range(max(1, args.reps))]
        result["e2e"] = {**sorted(pairs, key=lambda e: e["ratio"])[len(pairs) // 2],
                         "ratios": [e["ratio"] for e in pairs]}
    if args.json:
        print(json.dumps(result, indent=2))
        return
    for command, row in result.get("startup", {}).items():
        cells = "  ".join(
            f"{label}: first {min(r['wall_s'] for r in v['first']):6.2f} s, "
            f"second {min(r['wall_s'] for r in v['second']):6.2f} s" for label, v in row.items())
        print(f"slowfast {command:48s} {cells}")
    if "e2e" in result:
        e = result["e2e"]
        print(f"{e['command']}: {e['bar_collisions']:.3g} bar collisions in {e['cpu_s']:.1f} s "
              f"CPU = {e['command_rate']:.3g}/s; kernel alone {e['kernel_rate']:.3g}/s; "
              f"ratio {e['ratio']:.1%}" + (f" (median of {len(e['ratios'])} pairs: "
                                            + ", ".join(f"{r:.1%}" for r in e["ratios"]) + ")"
                                            if len(e["ratios"]) > 1 else ""))


if __name__ == "__main__":
    main()
