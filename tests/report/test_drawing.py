"""Drawing: what is drawn (artists, limits, the bar, the map's points), the frozen tracer's
geometry, the mushroom's islands, the animation's frames and ``slowfast draw``."""

from __future__ import annotations

import logging
import math

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

import slowfast
from slowfast.cli import main
from slowfast.direct.billiard import FrozenBilliard
from slowfast.errors import ParameterError
from slowfast.report import drawing

TABLES = ("rob", "stadium", "mushroom", "sinai")
#: the mushroom's throat is narrowest (w = w_min = 0.7) at y_f
Y_F = -0.2436


def axes():
    return Figure(figsize=(4, 4)).subplots()


def gids(ax, gid):
    return [a for a in [*ax.lines, *ax.patches, *ax.collections] if a.get_gid() == gid]


def test_drawing_never_switches_the_backend():
    before = matplotlib.get_backend()
    drawing.plot_table("rob", ax=axes())
    assert matplotlib.get_backend() == before


@pytest.mark.parametrize("name", TABLES)
def test_plot_table_draws_every_part_and_encloses_it(name):
    system = slowfast.system(name)
    table = system.table()
    y_b = Y_F if name == "mushroom" else 0.3 * system.reachable_range()[1]
    ax = drawing.plot_table(system, y_b=y_b, ax=axes())
    assert len(gids(ax, "wall")) == len(table.segments)
    assert len(gids(ax, "arc")) == len(table.arcs)
    assert len(gids(ax, "disk")) == len(table.disks)
    bar, = gids(ax, "bar")
    assert np.allclose(bar.get_ydata(), table.bar.rest_height + y_b)
    x = bar.get_xdata()
    assert table.bar.x_min <= np.nanmin(x) < np.nanmax(x) <= table.bar.x_max
    band, = gids(ax, "bar-range")
    lo, hi = system.reachable_range()
    assert band.get_y() == pytest.approx(table.bar.rest_height + max(lo, table.y_range[0]))
    assert band.get_height() == pytest.approx(min(hi, table.y_range[1])
                                              - max(lo, table.y_range[0]))
    x0, x1, y0, y1 = table.bounding_box()
    (ax0, ax1), (ay0, ay1) = ax.get_xlim(), ax.get_ylim()
    assert ax0 < x0 and ax1 > x1 and ay0 < min(y0, band.get_y()) and ay1 > y1
    if name == "mushroom":
        # narrow throat: both pieces of the diameter wall, the opening dotted between
        assert len(gids(ax, "gap")) == 2
        throat, = gids(ax, "throat")
        w = table.gaps[0].width(Y_F)
        assert np.allclose(throat.get_xdata(), [-w, w]) and w == pytest.approx(0.7, abs=1e-3)
    else:
        assert not gids(ax, "gap")


@pytest.mark.parametrize("name", TABLES)
def test_reachable_boundary_has_the_tables_perimeter(name):
    system = slowfast.system(name)
    table = system.table()
    for y_b in (Y_F, 0.0, 0.5 * system.reachable_range()[1]):
        bb = FrozenBilliard(table, y_b)
        assert bb.length == pytest.approx(table.perimeter_fn(y_b), rel=1e-12)
        # the one-sided pieces close up: each starts where the one before ended
        closed = [p for p in bb.pieces if p.part in ("wall", "arc")
                  or (p.part == "bar" and not table.bar.two_sided)]
        for a, b in zip(closed, closed[1:] + closed[:1], strict=True):
            assert math.dist(a.end(), b.start()) < 1e-9


def test_boundary_map_points_and_s_range():
    system = slowfast.system("stadium")
    ax = drawing.plot_boundary_map(system, y_b=0.2, orbits=7, bounces=30, ax=axes())
    sc, = gids(ax, "map")
    pts = sc.get_offsets()
    assert len(pts) == 7 * 30
    length = system.table().perimeter_fn(0.2)
    assert ax.get_xlim() == pytest.approx((0.0, length))
    assert pts[:, 0].min() >= 0 and pts[:, 0].max() <= length
    assert np.abs(pts[:, 1]).max() <= 1.0
    # the hits span the boundary: every tenth of it is hit
    assert len(np.unique((pts[:, 0] / length * 10).astype(int))) == 10


def test_frozen_orbits_hit_the_boundary_and_keep_their_speed():
    table = slowfast.system("sinai").table()
    bb, o = drawing.boundary_map(table, y_b=0.1, orbits=20, bounces=50)
    assert o.lost == 0
    speed = np.hypot(o.vx, o.vy)
    assert np.allclose(speed, speed[:, :1], rtol=1e-12)
    # each hit lies on the piece it names
    for j in range(1, 51):
        for i in range(20):
            pc = bb.pieces[o.piece[i, j]]
            q = np.array([o.x[i, j], o.y[i, j]])
            if pc.kind == "segment":
                a, b = np.array(pc.start()), np.array(pc.end())
                u, v = b - a, q - a
                d = abs(u[0] * v[1] - u[1] * v[0]) / np.linalg.norm(u)
            else:
                d = abs(np.hypot(*(q - (pc.x0, pc.y0))) - pc.r)
            assert d < 1e-10


def test_mushroom_islands_are_left_empty_by_its_chaotic_orbits():
    """Orbits started in the stem enter the cap through the throat |x| < w, so on the cap's
    arc their tangential component is |p| < w/h: the rest of the arc's strip is the
    regular islands, which cap orbits with |p| > w/h fill instead."""
    system = slowfast.system("mushroom")
    table = system.table()
    bb = FrozenBilliard(table, Y_F)
    w = table.gaps[0].width(Y_F)
    rng = np.random.default_rng(3)
    n = 200
    x, y = table.sample_positions(rng, np.full(n, Y_F))
    stem = y < 0
    ang = rng.uniform(0, 2 * np.pi, n)
    o = bb.trace(x[stem], y[stem], np.cos(ang[stem]), np.sin(ang[stem]), bounces=300)
    arc = next(i for i, p in enumerate(bb.pieces) if p.part == "arc")
    on_arc = o.piece == arc
    assert on_arc.sum() > 1000
    assert np.abs(o.p[on_arc]).max() < w + 1e-9
    # the map's cells: the chaotic orbits visit most of them, never the islands
    h, _, _ = np.histogram2d(o.s[:, 1:].ravel(), o.p[:, 1:].ravel(), bins=(40, 20),
                             range=((0, bb.length), (-1, 1)))
    visited = (h > 0).mean()
    assert 0.6 < visited < 0.97
    # a cap orbit whose chord passes outside the throat (angular momentum 0.85 > w)
    # keeps |p| = 0.85 on the arc: a regular orbit
    o = bb.trace([0.0], [0.85], [1.0], [0.0], bounces=200)
    p = o.p[o.piece == arc]
    assert p.size > 50 and np.allclose(np.abs(p), 0.85, atol=1e-9)


def test_trajectory_is_coloured_by_time():
    system = slowfast.system("stadium")
    path = drawing.member_path(system, 12.0, t_start=2.0, y_b=0.1, seed=4)
    assert path.frozen and path.t[0] == 2.0 and path.t[-1] == 12.0
    assert np.all(np.diff(path.t) > 0)
    ax = drawing.plot_trajectory(system, path=path, ax=axes())
    lc, = gids(ax, "path")
    assert len(lc.get_segments()) == path.t.size - 1
    assert np.all(np.diff(lc.get_array()) > 0)
    assert lc.norm.vmin == 2.0 and lc.norm.vmax == 12.0
    # the flights join up: each segment starts where the last ended, inside the table
    segs = np.array(lc.get_segments())
    assert np.allclose(segs[1:, 0], segs[:-1, 1])
    mid = 0.5 * (segs[:, 0] + segs[:, 1])
    assert system.table().inside(mid[:, 0], mid[:, 1], 0.1).all()
    bar, = gids(ax, "bar-position")  # the frozen bar: one line, at y_b
    assert np.allclose(bar.get_ydata(), system.table().bar.rest_height + 0.1)


def test_path_window_and_bounce_budget_are_checked():
    with pytest.raises(ParameterError, match="t_start"):
        drawing.member_path("rob", 1.0, t_start=2.0)
    with pytest.raises(ParameterError, match="max_events"):
        drawing.member_path("rob", 1e8)
    with pytest.raises(ParameterError, match="y_b"):
        drawing.member_path("rob", 1.0, y_b=1.5)
    with pytest.raises(ParameterError, match="m = 2"):
        drawing.member_path("rob", 1.0, m=2)


def test_animation_gif_has_frames(tmp_path):
    from PIL import Image

    out = drawing.animate("sinai", tmp_path / "a.gif", 2.0, frames=4, fps=4, dpi=30)
    assert out == tmp_path / "a.gif"
    with Image.open(out) as im:
        assert im.n_frames == 4
    assert not list(tmp_path.glob("*.part*"))


def test_mp4_without_ffmpeg_writes_a_gif_and_says_so(tmp_path, monkeypatch, caplog, capfd):
    from matplotlib import animation

    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    # a command run before in this process (-q) may have left slowfast's logger at ERROR
    with caplog.at_level(logging.WARNING, logger="slowfast"):
        out = drawing.animate("rob", tmp_path / "a.mp4", 1.0, frames=2, dpi=20)
    assert out.suffix == ".gif" and out.exists() and not (tmp_path / "a.mp4").exists()
    # the warning reaches the log records, or stderr once a command has set up
    # slowfast's logger (which then no longer propagates to pytest's handler)
    assert "ffmpeg not found" in caplog.text + capfd.readouterr().err


@pytest.mark.parametrize("extra, name", [([], "rob.png"), (["--boundary-map", "--orbits", "5",
                                                             "--bounces", "20"], "rob-map.png"),
                                          (["--trajectory", "--t-max", "3"],
                                           "rob-trajectory.png")])
def test_slowfast_draw_writes_a_png(tmp_path, monkeypatch, capsys, extra, name):
    monkeypatch.chdir(tmp_path)
    assert main(["draw", "rob", "--y-b", "0.05", *extra]) == 0
    assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {name}" in capsys.readouterr().out


def test_slowfast_draw_refuses_a_wrong_suffix(tmp_path, capsys):
    assert main(["draw", "rob", "--animate", "--out", str(tmp_path / "a.png")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and ".gif" in err and not list(tmp_path.iterdir())


@pytest.mark.slow  # compiles the generic kernel's checking build (about 30 s)
def test_direct_path_follows_the_recorded_events():
    path = drawing.member_path("stadium", 3.0, t_start=1.0, m=0.01, seed=1)
    assert not path.frozen and "direct simulation" in path.source
    dt = np.diff(path.t)
    assert np.allclose(path.x[:-1] + dt * path.vx[:-1], path.x[1:], atol=1e-12)
    assert np.allclose(path.y[:-1] + dt * path.vy[:-1], path.y[1:], atol=1e-12)
    # between events the bar is free on its spring (k = 1 for the stadium)
    yb = path.y_b[:-1] * np.cos(dt) + path.v_b[:-1] * np.sin(dt)
    assert np.allclose(yb, path.y_b[1:], atol=1e-12)
    assert np.ptp(path.y_b) > 0.1


# ----------------------------------------------------------- a wall of any potential
def _quartic_rob():
    """The installed ROB with ``U = k**2 y**4 / 4`` (the harmonic ROB's reach at E = 1)."""
    import dataclasses

    import sympy as sp

    from slowfast.spec import y

    rob = slowfast.system("rob").spec
    k = sp.Symbol("k", real=True)
    return slowfast.system(dataclasses.replace(rob, potential=k**2 * y**4 / 4))


def _free_bar(system, y0, v0, times):
    """``y(t)`` of ``y'' = -U'(y)`` from the description's own ``U``, by scipy (DOP853)."""
    import sympy as sp
    from scipy.integrate import solve_ivp

    from slowfast.spec import y

    spec = system.spec
    p = spec.resolve(system.params)
    dU = sp.lambdify(y, sp.diff(spec.potential, y).subs(
        {q.symbol: p[q.name] for q in spec.parameters}), "math")
    sol = solve_ivp(lambda _t, s: [s[1], -dU(s[0])], (0.0, times[-1]), [y0, v0],
                    method="DOP853", rtol=1e-13, atol=1e-14, t_eval=times)
    return sol.y[0]


def test_the_bar_follows_the_tables_own_wall_between_two_events():
    system = _quartic_rob()
    table = system.table()
    assert table.wall.kind == "smooth"
    # two events 1.3 apart (about one bar period at this energy); between them the bar
    # is alone in U = k**2 y**4/4, which no harmonic rotation follows
    t = np.array([0.0, 1.3])
    path = drawing.MemberPath(t=t, x=np.zeros(2), y=np.zeros(2), vx=np.zeros(2),
                              vy=np.zeros(2), y_b=np.array([0.05, 0.0]),
                              v_b=np.array([0.9, 0.0]), frozen=False, source="test",
                              wall=table.wall)
    times = np.linspace(0.0, 1.29, 40)
    yb = path.at(times)[2]
    want = _free_bar(system, 0.05, 0.9, times)
    assert np.max(np.abs(yb - want)) < 1e-10
    assert np.ptp(want) > 0.2  # it crossed its well, there and back
    # a harmonic spring of the same curvature at the energy's reach would be far off
    harm = drawing.bar_motion(slowfast.direct.walls.Harmonic(49.0), 0.05, 0.9, times)[0]
    assert np.max(np.abs(harm - want)) > 0.05


def test_a_frozen_path_on_a_table_with_a_general_wall():
    path = drawing.member_path(_quartic_rob(), 3.0, y_b=0.1, seed=2)
    assert path.frozen and path.wall.kind == "smooth" and np.all(path.y_b == 0.1)
    ax = drawing.plot_trajectory(_quartic_rob(), 3.0, y_b=0.1, seed=2, ax=axes())
    assert len(gids(ax, "path")) == 1


@pytest.mark.slow  # compiles the generic kernel's checking build bound to the general wall
def test_direct_path_on_a_quartic_spring_follows_its_wall():
    system = _quartic_rob()
    path = drawing.member_path(system, 2.0, m=0.01, seed=3)
    assert not path.frozen and path.wall.kind == "smooth"
    # between each pair of consecutive events the drawn bar is the free bar of the
    # description's own potential: checked on the longest flight against scipy
    j = int(np.argmax(np.diff(path.t)))
    times = np.linspace(0.0, path.t[j + 1] - path.t[j], 12)
    drawn = path.at(path.t[j] + times[:-1])[2]
    want = _free_bar(system, path.y_b[j], path.v_b[j], times)
    assert np.max(np.abs(drawn - want[:-1])) < 1e-9
    assert abs(want[-1] - path.y_b[j + 1]) < 1e-9  # and it meets the next event's bar
