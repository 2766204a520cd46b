"""``slowfast cache info|clear|warm``: the persistent compile cache (see :mod:`slowfast.cache`;
warm: :func:`slowfast.api.cache.warm_cache`)."""

from __future__ import annotations

import argparse

from .common import print_json, registry


def register(sub) -> None:
    p = sub.add_parser("cache", help="show or clear the compile cache", description=(
        "Compiled kernels, generated modules and derivations are kept per machine so later "
        "commands start at once. Location: $SLOWFAST_CACHE_DIR, else the platform's user cache "
        "folder; SLOWFAST_CACHE=0 switches it off."))
    p.add_argument("action", choices=("info", "clear", "warm"),
                   help="info: location, fingerprint and size; clear: remove every entry; "
                        "warm: compile the model and direct kernels of SYSTEMS now")
    p.add_argument("systems", nargs="*", metavar="SYSTEMS",
                   help="with warm: system names (default: every installed system)")
    p.add_argument("--jobs", "-j", type=int, default=1,
                   help="with warm: worker processes compiling at a time (a system's model and its "
                        "direct kernels are separate parts)")
    p.add_argument("--no-model", action="store_true", help="with warm: skip the models")
    p.add_argument("--no-direct", action="store_true", help="with warm: skip the direct kernels")
    p.add_argument("--lanes", action="store_true",
                   help="with warm: also the lanes versions of the direct kernels "
                        "(--lanes 8 of direct, compare and reproduce)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.set_defaults(func=run)


def _mb(n: int) -> str:
    return f"{n / 1e6:.1f} MB"


def run(args: argparse.Namespace) -> int:
    from .. import cache
    from ..errors import ParameterError

    if args.systems and args.action != "warm":
        raise ParameterError(f"cache {args.action} takes no system names")
    if args.action == "warm":
        return _warm(args)
    out = cache.clear() if args.action == "clear" else cache.info()
    if args.json:
        print_json(out)
        return 0
    if args.action == "clear":
        print(f"removed {out['removed_files']} files ({_mb(out['removed_bytes'])}) "
              f"from {out['root']}")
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


def _warm(args: argparse.Namespace) -> int:
    from ..api.cache import warm_cache

    registry()  # a plugin that failed to load is a warning, before any compile
    out = warm_cache(args.systems, jobs=args.jobs, model=not args.no_model,
                     direct=not args.no_direct, lanes=args.lanes)
    if args.json:
        print_json(out)
    else:
        for name, parts in out.items():
            what = ", ".join(f"{k} {v:.1f} s" if isinstance(v, float) else f"{k}: {v}"
                             for k, v in parts.items())
            print(f"{name}: {what or 'nothing to compile'}")
    return 1 if any("error" in parts for parts in out.values()) else 0
