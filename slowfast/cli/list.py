"""``slowfast list``: the installed systems and the plugins that failed to load."""

from __future__ import annotations

import argparse

from .common import print_json, registry


def register(sub) -> None:
    p = sub.add_parser("list", help="list installed systems",
                       description="Installed systems (name, plugin, d, components) and the "
                                   "plugins that failed to load, with the reason.")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    reg = registry()
    rows = [{"name": s.name, "plugin": reg.origin[s.name], "summary": s.summary, "d": s.d,
             "components": [f"{c.name}:{type(c).__name__.lower()}" for c in s.components]}
            for s in sorted(reg.systems.values(), key=lambda s: s.name)]
    if args.json:
        print_json({"systems": rows, "failures": reg.failures})
        return 0
    width = max([len(r["name"]) for r in rows] + [4])
    pw = max([len(r["plugin"]) for r in rows] + [6])
    print(f"{'name':{width}}  {'plugin':{pw}}  d  components / summary")
    for r in rows:
        print(f"{r['name']:{width}}  {r['plugin']:{pw}}  {r['d']}  {', '.join(r['components'])}")
        print(f"{'':{width}}  {'':{pw}}     {r['summary']}")
    for name, why in reg.failures.items():
        print(f"(plugin {name!r} failed to load: {why})")
    return 0
