"""Per-member data (``keep="members"``): dims, units, energy, netCDF round trip, histogram.

The ROB model kernel is the one every model test loads (no new kernel build); the runs
are 2 x 20 members over a few dozen samples.
"""

from __future__ import annotations

import numpy as np
import pytest

import slowfast
from slowfast.analysis.members import BYTES_PER_SAMPLE, MEMBER_VARIABLES
from slowfast.analysis.results import VARIABLES, open_results
from slowfast.errors import ParameterError

ARGS = dict(members=20, runs=2, t_max=1.5, seed=3)


@pytest.fixture(scope="module")
def kept():
    return slowfast.model_runs("rob", keep="members", **ARGS)


@pytest.fixture(scope="module")
def plain():
    return slowfast.model_runs("rob", **ARGS)


def test_dims_and_units(kept):
    m = kept.members
    n_t = len(kept.t)
    for name in ("E_b", "E_p", "J", "component"):
        assert m[name].dims == ("run", "member", "t")
        assert m[name].shape == (2, 20, n_t)
        assert m[name].attrs["units"] == MEMBER_VARIABLES[name][2].replace("(d/2)", "0.5")
    assert m["E_b"].attrs["units"] == "energy unit"
    assert m["J"].attrs["units"] == "energy unit**0.5 * phase volume at E_p = 1"  # d = 1
    assert m["n_splits"].dims == ("run", "member")
    assert m.attrs["component_names"] == "free,up,down"
    assert BYTES_PER_SAMPLE == 25


def test_energy_per_member(kept):
    # E_b is v**2/2 + U(y) from the bar state, E_p the kernel's particle energy: the model
    # conserves E = E_b + E_p exactly on its energy surface (E = 1 for the ROB)
    m = kept.members
    total = m["E_b"].values + m["E_p"].values
    np.testing.assert_allclose(total, 1.0, rtol=0, atol=1e-12)
    assert m["E_b"].values[:, :, 0] == pytest.approx(0.9)  # ensemble = E_b(0)/E


def test_components_and_invariant(kept):
    m = kept.members
    comp = m["component"].values
    assert set(np.unique(comp)) <= {0, 1, 2}
    J = m["J"].values
    assert np.isfinite(J).all() and (J > 0).all()
    # between events J is constant: a member that keeps its component over two samples
    # keeps its J to the integrator's accuracy
    same = comp[:, :, 1:] == comp[:, :, :-1]
    rel = np.abs(J[:, :, 1:] - J[:, :, :-1]) / J[:, :, :-1]
    assert same.any()
    assert np.median(rel[same]) < 1e-6


def test_netcdf_round_trip(kept, tmp_path):
    path = kept.to_netcdf(tmp_path / "members.nc")
    back = open_results(path)
    assert back.members is not None
    assert back.members.equals(kept.members)
    assert back.members.attrs["component_names"] == "free,up,down"
    np.testing.assert_array_equal(back.delta_ke, kept.delta_ke)
    # read back lazily (dask over the file's chunks); the histogram reads one time slice
    assert back.members["E_b"].chunks is not None
    assert (back.histogram("E_b", 0.7, bins=7)[0] == kept.histogram("E_b", 0.7, bins=7)[0]).all()
    import h5py

    with h5py.File(path) as f:
        assert f["E_b"].chunks == (1, 20, len(kept.t))


def test_histogram_counts(kept):
    counts, edges, t_used = kept.histogram("E_b", 0.7, bins=7)
    assert counts.sum() == 2 * 20
    assert len(edges) == 8
    assert abs(t_used - 0.7) <= 0.5 * (kept.t[1] - kept.t[0]) + 1e-12
    with pytest.raises(ValueError, match="var"):
        kept.histogram("n_splits", 0.7)


def test_histogram_at_the_start_holds_every_member_on_its_level(kept):
    # E_b(0) = 0.9 E for every member, equal to round-off: one bin holds them all
    counts, edges, t_used = kept.histogram("E_b", 0.0, bins=10)
    assert t_used == 0.0 and counts.sum() == 2 * 20 and counts.max() == 2 * 20
    e0 = float(kept.members["E_b"].isel(t=0).mean())
    k = int(np.argmax(counts))
    assert edges[k] <= e0 <= edges[k + 1]


def test_histogram_needs_members(plain):
    with pytest.raises(ValueError, match="keep"):
        plain.histogram("E_b", 0.5)


def test_default_keep_unchanged(kept, plain):
    assert plain.members is None
    ds0, ds1 = plain.to_dataset(), kept.to_dataset()
    assert set(ds0.data_vars) == set(VARIABLES)
    assert "component_names" not in ds0.attrs
    for name in ds0.variables:
        assert ds0[name].values.tobytes() == ds1[name].values.tobytes(), name


def test_bad_keep():
    with pytest.raises(ParameterError, match="keep"):
        slowfast.model_runs("rob", keep="everything", **ARGS)


@pytest.mark.slow  # builds (or loads) the ROB direct kernel, which no fast test needs
def test_direct_members_without_components():
    rs = slowfast.direct_runs("rob", m=1e-2, members=6, runs=2, t_max=1.0, batch=4,
                              keep="members")
    m = rs.members
    assert m["E_b"].shape == (2, 6, len(rs.t))
    # the direct simulation does not say which of the ROB's three components a member is in
    assert (m["component"].values == -1).all()
    assert np.isnan(m["J"].values).all()
    np.testing.assert_allclose(m["E_b"].values + m["E_p"].values, 1.0, rtol=0, atol=1e-12)
    assert "n_captures" not in m


def test_a_run_that_stopped_early_is_padded():
    from types import SimpleNamespace

    from slowfast.analysis.members import MemberSpool

    short = {"E_b": np.ones((3, 2)), "E_p": np.zeros((3, 2)), "J": np.ones((3, 2)),
             "component": np.zeros((3, 2), dtype=np.int8)}
    full = {k: np.concatenate([v, v], axis=1) for k, v in short.items()}
    spool = MemberSpool(2, 3, list(full))
    spool.write(0, full, t=np.arange(4.0), laws=SimpleNamespace(names=("free",), d=2))
    spool.write(1, short)
    ds = spool.dataset()
    assert np.isnan(ds["E_b"].values[1, :, 2:]).all()
    assert (ds["component"].values[1, :, 2:] == -1).all()
    assert (ds["E_b"].values[0] == 1).all()
    assert ds["J"].attrs["units"] == "energy unit**1 * phase volume at E_p = 1"
