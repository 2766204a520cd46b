"""The ROB as a direct-simulation table.

Rectangle ``[0, L] x [-h/2, h/2]``; a two-sided bar of length ``lam`` attached to
the end wall ``x = 0`` at rest height 0. Only vertical motion exchanges energy
(``d = 1``); the horizontal speed ``u_p`` never changes. The table asks for the
ROB-specialised direct kernel ``"rob"`` (:mod:`slowfast_rob.kernel`, registered by
this plugin's ``slowfast_direct_kernels`` hook); ``simulate(..., kernel="generic")``
runs the generic one.
"""

from __future__ import annotations

from collections.abc import Mapping

from slowfast.direct.geometry import Bar, Segment, Table
from slowfast.errors import ParameterError

DEFAULTS = {"L": 2.0, "h": 2.0, "lam": 1.0, "k": 81.0, "u_p": 18.0 / 5.0**0.5, "E": 1.0}


def build_table(params: Mapping[str, float]) -> Table:
    """ROB table; missing keys take the paper's values."""
    if unknown := set(params) - set(DEFAULTS):
        raise ParameterError(f"unknown ROB parameters {sorted(unknown)}; known {sorted(DEFAULTS)}")
    p = {**DEFAULTS, **{k: float(v) for k, v in params.items()}}
    L, h, lam, k, u_p, E = (p[n] for n in ("L", "h", "lam", "k", "u_p", "E"))
    for name in ("L", "h", "lam", "k", "u_p", "E"):
        if not p[name] > 0:
            raise ParameterError(f"ROB parameter {name} = {p[name]} must be > 0")
    if lam >= L:
        raise ParameterError(f"bar length lam = {lam} must be shorter than L = {L}")
    ymax = (2.0 * E / k) ** 0.5
    if ymax >= h / 2:
        raise ParameterError(f"bar amplitude sqrt(2E/k) = {ymax} reaches the walls at +-h/2")
    b, t = -h / 2, h / 2
    segs = (Segment(0.0, b, L, b), Segment(L, b, L, t), Segment(L, t, 0.0, t),
            Segment(0.0, t, 0.0, b))
    return Table(
        segments=segs, arcs=(), bar=Bar(0.0, lam, 0.0, two_sided=True), gaps=(), d=1,
        area_fn=lambda y_b: L * h,
        perimeter_fn=lambda y_b: 2.0 * (L + h) + 2.0 * lam,
        horizontal_speed=u_p, y_range=(-h / 2, h / 2), name="rob", kernel="rob", params=p,
    )
