"""``slowfast cache info|clear``: the persistent compile cache (see :mod:`slowfast.cache`)."""

from __future__ import annotations

import argparse
import json
import sys


def register(sub) -> None:
    p = sub.add_parser("cache", help="show or clear the compile cache",
                       description="Compiled kernels, generated modules and derivations are "
                                   "kept per machine so later commands start at once. "
                                   "Location: $SLOWFAST_CACHE_DIR, else the platform's user "
                                   "cache folder; SLOWFAST_CACHE=0 switches it off.")
    p.add_argument("action", choices=("info", "clear"),
                   help="info: location, fingerprint and size; clear: remove every entry")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def _mb(n: int) -> str:
    return f"{n / 1e6:.1f} MB"


def run(args: argparse.Namespace) -> int:
    from .. import cache

    if args.action == "clear":
        out = cache.clear()
        if args.json:
            json.dump(out, sys.stdout, indent=2)
            sys.stdout.write("\n")
        else:
            print(f"removed {out['removed_files']} files ({_mb(out['removed_bytes'])}) "
                  f"from {out['root']}")
        return 0
    out = cache.info()
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    state = "on" if out["enabled"] else "off (SLOWFAST_CACHE=0)"
    print(f"compile cache: {out['root']} ({state})")
    print(f"fingerprint:   {out['fingerprint'][:16]} (slowfast and plugin sources, "
          "numba, llvmlite, numpy, Python)")
    print(f"total:         {out['files']} files, {_mb(out['bytes'])}")
    for g in out["generations"]:
        mark = "current" if g["current"] else "older"
        kinds = ", ".join(f"{k} {g[k]['files']} files {_mb(g[k]['bytes'])}"
                          for k in ("numba", "modules", "data"))
        print(f"  {g['path']} ({mark}): {kinds}")
    if not out["generations"]:
        print("  (empty)")
    return 0
