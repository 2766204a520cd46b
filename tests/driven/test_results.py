"""DriveSet: reductions, the stopping rule's contract, fit windows, storage (no kernels)."""

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from slowfast.driven.results import (
    DriveSet,
    drive_set,
    full_ensemble_end,
    mean_estimate_end,
    reduce_log_energy,
)


def test_reduction_matches_numpy_and_skips_stopped_members():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(300, 7)) * 2.0
    x[4:, 5:] = np.nan  # members 4.. stopped at sample 5
    red = reduce_log_energy(x)
    c = x[:4, 6]
    assert red["members_in_average"].tolist() == [300] * 5 + [4, 4]
    assert red["mean_log_energy"][6] == pytest.approx(c.mean(), rel=1e-13)
    assert red["var_log_energy"][2] == pytest.approx(x[:, 2].var(ddof=1), rel=1e-12)
    assert red["skew_log_energy"][2] == pytest.approx(stats.skew(x[:, 2]), rel=1e-10)
    assert red["kurt_log_energy"][2] == pytest.approx(stats.kurtosis(x[:, 2]), rel=1e-10)
    assert red["log_mean_energy"][2] == pytest.approx(np.log(np.exp(x[:, 2]).mean()),
                                                      rel=1e-12)


def synthetic_run(run, stop_at=None, members=400, rate=0.05, n_t=201):
    """A geometric Brownian ensemble; members above E_p/E_p(0) = e^3 stop (NaN) from
    sample ``stop_at`` on, as a direct run's stopping rule would."""
    rng = np.random.default_rng(run)
    t = np.linspace(0.0, 100.0, n_t)
    x = np.cumsum(rng.normal(rate * 0.5, 0.3, size=(members, n_t)), axis=1)
    x[:, 0] = 0.0
    if stop_at is not None:
        x[:, stop_at:][x[:, stop_at:] > 3.0] = np.nan
    red = reduce_log_energy(x)
    data = {k: ("t", v) for k, v in red.items()}
    data["snapshot_log_energy"] = (("snapshot", "member"), x[:, [100, 200]].T)
    ds = xr.Dataset(data, coords={"t": t, "snapshot": t[[100, 200]]})
    ds.attrs.update(system="toy", method="direct", run=run, members=members, epsilon=1e-3,
                    stop_ratio=float(np.exp(3.0)), wall_time_s=1.0)
    return ds


def test_fit_window_ends_before_the_first_member_stops():
    runs = [synthetic_run(r, stop_at=120) for r in range(3)]
    rs = drive_set(runs)
    for r, ds in enumerate(runs):
        n = ds["members_in_average"].values
        end = rs.windows[r, 1]
        assert np.all(n[ds["t"].values <= end] == 400)
        assert end == full_ensemble_end(ds["t"].values, n, 400) < 100.0
    assert rs.label == "direct eps=1e-03" and rs.summary()["epsilon"] == 1e-3
    assert rs.log_energy_rate == pytest.approx(0.1 * 0.5 * 1.0, rel=0.25)  # 0.05 per unit t


def test_mean_fit_window_and_refit():
    t = np.arange(5.0)
    assert mean_estimate_end(t, np.array([0, 1, 2, 8, 9.0]), np.full(5, 100)) == 2.0
    rs = drive_set([synthetic_run(r) for r in range(2)])
    assert np.all(rs.windows[:, 2] <= rs.windows[:, 1])
    short = rs.refit(fit_end=50.0)
    assert np.all(short.windows[:, 1] == 50.0)
    assert short.log_energy_rate != rs.log_energy_rate


def test_netcdf_round_trip(tmp_path):
    rs = drive_set([synthetic_run(r, stop_at=150) for r in range(2)], fit_start=5.0)
    back = DriveSet.from_dataset(xr.open_dataset(rs.to_netcdf(tmp_path / "d.nc"),
                                                 engine="h5netcdf").load())
    assert back.summary() == rs.summary()
    np.testing.assert_array_equal(back.snapshots, rs.snapshots)


def test_particle_speed_is_the_largest_wall_speed_over_epsilon():
    from slowfast.driven import motion
    from slowfast.driven.direct import particle_speed

    assert particle_speed(motion("0.1*sin(9*t)"), 1e-3) == pytest.approx(900.0, rel=1e-12)
