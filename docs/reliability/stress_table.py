"""The fuzzing campaign's table in docs/reliability.md, from its checkpoint.

Run: ``python docs/reliability/stress_table.py [docs/reliability/stress.json]``.

Per (system, kernel): the tables and masses drawn, the members by kind of start, the bar
collisions and boundary events, the violations by kind, the worst relative energy error
any member reached (and that member's events), the per-event energy noise ``sigma``
(root mean square of ``drift_end / sqrt(events)`` over members of >= 1e4 events, in ulps
of the energy) and the drift it implies over 1e9 bar collisions of one member
(``sigma sqrt(1e9 events/collision) ulp``: a random walk; ``worst_drift_per_1e9`` is the
worst member's own ``worst sqrt(1e9/events)``), the worst ratio of a member's energy error
to its bound, and the checked collisions per CPU second (members' CPU, compiles apart).
"""

from __future__ import annotations

import json
import math
import sys

EPS = 2.0**-52


def rows(summary: dict):
    for key, p in summary["pairs"].items():
        system, kernel = key.split("/")
        ratio = p["events"] / max(p["bar_collisions"], 1)
        sigma = p["drift_sigma_per_event_ulps"]
        rw = sigma * EPS * math.sqrt(1e9 * ratio) if sigma is not None else float("nan")
        yield system, kernel, p, ratio, sigma, rw


def table(summary: dict) -> str:
    out = ["| table | kernel | tables | m | members by start | bar collisions | events | "
           "violations | worst \\|ΔE\\|/E (member's events) | σ/event | per 1e9 coll. "
           "(random walk) | worst/bound | checked coll./CPU-s |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    tot_c = tot_e = tot_v = 0
    for system, kernel, p, _ratio, sigma, rw in rows(summary):
        states = ", ".join(f"{k} {v}" for k, v in p["states"].items())
        nz = {k: v for k, v in p["violations"].items() if v}
        viol = ", ".join(f"{k} {v}" for k, v in nz.items()) if nz else "0"
        lo, hi = p["masses"]
        tot_c += p["bar_collisions"]
        tot_e += p["events"]
        tot_v += sum(nz.values())
        out.append(
            f"| {system} | {kernel} | {p['tables']} | {lo:.1e} – {hi:.1e} | {p['members']} "
            f"({states}) | {p['bar_collisions']:.3e} | {p['events']:.3e} | {viol} | "
            f"{p['worst_drift']:.1e} ({p['worst_drift_events']:.1e}) | "
            f"{sigma:.2f} ulp | {rw:.1e} | {p['worst_energy_ratio']:.2f} | "
            f"{p['collisions_per_s']:.2e} |")
    out.append(f"| **all** | | | | | **{tot_c:.3e}** | **{tot_e:.3e}** | **{tot_v}** | | | | "
               "| |")
    return "\n".join(out) + "\n"


def long_members(summary: dict) -> str:
    out = ["| table/kernel | events | final ΔE/E | final in ulp/sqrt(events) |",
           "|---|---|---|---|"]
    for key, p in summary["pairs"].items():
        for n, end, _worst in p["long_members"][:3]:
            out.append(f"| {key} | {n:.2e} | {end:+.1e} | {end / EPS / math.sqrt(n):+.2f} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = argv[0] if argv else "docs/reliability/stress.json"
    with open(path) as f:
        s = json.load(f)
    print(f"{s['cases_done']} cases, {s['bar_collisions']:.4e} bar collisions, "
          f"{s['events']:.4e} events, {s['violations']} violations, wall {s['wall_s']:.0f} s, "
          f"finished: {s['finished']}\n")
    print(table(s))
    print(long_members(s))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
