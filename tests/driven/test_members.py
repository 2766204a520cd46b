"""Per-member data of drive runs (``keep="members"``): dims, units, what each engine knows,
the netCDF round trip and a histogram of data read back lazily.

The driven ROB model and its direct kernel for ``0.1*sin(9*t)`` are the builds the other
fast driven tests load (no new kernel build); the runs are 2 x 20 members.
"""

from __future__ import annotations

import numpy as np
import pytest

import slowfast
from slowfast.errors import ParameterError

ARGS = dict(motion="0.1*sin(9*t)", members=20, runs=2, t_max=6.0, seed=3, progress=False)


@pytest.fixture(scope="module")
def model():
    return slowfast.drive_runs("rob", keep="members", **ARGS)


def test_model_members_dims_units_and_curves(model):
    m = model.members
    n_t = len(model.t)
    for name in ("E_p", "J", "component"):
        assert m[name].dims == ("run", "member", "t") and m[name].shape == (2, 20, n_t)
    assert "E_b" not in m and "W" not in m  # a prescribed bar has no energy of its own
    assert m["E_p"].attrs["units"] == "energy unit"
    assert m["n_splits"].dims == ("run", "member") and (m["n_splits"].values > 0).any()
    assert m.attrs["component_names"] == "free,up,down"
    assert model.member_count == 20
    # the curves are the moments of the same members' ln(E_p/E_p(0))
    E_p = m["E_p"].values
    np.testing.assert_allclose(E_p[:, :, 0], 1.0, rtol=1e-12)  # E_p(0) = E of the ROB
    np.testing.assert_allclose(np.log(E_p).mean(axis=1), model.curves["mean_log_energy"],
                               rtol=0, atol=1e-12)


def test_model_members_invariant_between_splits(model):
    comp = model.members["component"].values
    J = model.members["J"].values
    assert set(np.unique(comp)) <= {0, 1, 2} and np.isfinite(J).all()
    same = comp[:, :, 1:] == comp[:, :, :-1]
    rel = np.abs(J[:, :, 1:] - J[:, :, :-1]) / J[:, :, :-1]
    assert same.any() and np.median(rel[same]) < 1e-9


def test_round_trip_and_lazy_histogram(model, tmp_path):
    path = model.to_netcdf(tmp_path / "drive-members.nc")
    back = slowfast.open_results(path)
    assert type(back).__name__ == "DriveSet"
    assert back.members["E_p"].chunks is not None  # read back lazily, in chunks
    assert back.members.equals(model.members)
    np.testing.assert_array_equal(back.curves["mean_log_energy"],
                                  model.curves["mean_log_energy"])
    counts, edges, t_used = back.histogram("E_p", 3.0, bins=6)
    assert counts.sum() == 2 * 20 and abs(t_used - 3.0) <= model.t[1] - model.t[0]
    assert (counts == model.histogram("E_p", 3.0, bins=6)[0]).all()
    with pytest.raises(ValueError, match="E_p"):
        back.histogram("E_b", 3.0)


def test_default_keeps_no_members_and_bad_keep():
    plain = slowfast.drive_runs("rob", **ARGS)
    assert plain.members is None
    with pytest.raises(ValueError, match="keep"):
        plain.histogram("E_p", 1.0)
    with pytest.raises(ParameterError, match="keep"):
        slowfast.drive_runs("rob", keep="all", **ARGS)


def test_direct_members_work_and_stops():
    rs = slowfast.drive_runs("rob", method="direct", epsilon=0.01, stop_ratio=1.5,
                             keep="members", **{**ARGS, "t_max": 3.0})
    m = rs.members
    assert {"E_p", "W", "J", "component", "stop_time"} <= set(m) and "n_splits" not in m
    E_p, W = m["E_p"].values, m["W"].values
    # the particle's energy changes only by the moving wall's work on it
    live = np.isfinite(E_p)
    np.testing.assert_allclose((E_p - E_p[:, :, :1])[live], W[live], rtol=0, atol=1e-9)
    # the direct simulation does not say which of the ROB's three components a member is in
    assert (m["component"].values == -1).all() and np.isnan(m["J"].values).all()
    stopped = np.isfinite(m["stop_time"].values)
    assert stopped.sum() == rs.attrs["count_stopped_members"] > 0
