"""What every result of runs shares, whatever moved the wall: the base of
:class:`~slowfast.analysis.results.RunSet` (a springy wall) and
:class:`~slowfast.analysis.growth.DriveSet` (a prescribed one).

A result holds its provenance as ``attrs``, names itself in figures
(:attr:`Provenance.label`), starts its :meth:`~Results.summary` from those attributes and
goes to and from netCDF with units everywhere. Its files carry a ``kind`` attribute, on
which :func:`slowfast.analysis.results.open_results` dispatches (files without one are
told apart by :attr:`Results.marker`, the variable each kind always holds). Per-member
data (:mod:`slowfast.analysis.members`) is :attr:`Results.members`, read and written in
chunks.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence, Set
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .members import MEMBER_VARIABLES, chunk_encoding, histogram

if TYPE_CHECKING:  # xarray is imported only when used
    import xarray as xr

#: Everything is in the system's own units: the bar's mass is 1 and lengths, energies
#: and times are those of its parameters. CF-style ``units`` strings.
TIME, ENERGY, RATE = "time unit", "energy unit", "1 / time unit"


class Provenance:
    """What made a result, read from its ``attrs`` (shared by every result type)."""

    #: the attribute that tells direct runs apart, and its name in labels
    _direct_key: tuple[str, str] = ("m", "m")
    attrs: dict[str, object]

    @property
    def method(self) -> str:
        return str(self.attrs.get("method", ""))

    @property
    def system(self) -> str:
        return str(self.attrs.get("system", ""))

    @property
    def label(self) -> str:
        """``"model"`` or ``"direct m=1e-05"``: how figures name this result."""
        key, name = self._direct_key
        if self.method == "direct" and key in self.attrs:
            return f"direct {name}={float(self.attrs[key]):.0e}"
        return self.method or "runs"


class Results(Provenance):
    """Curves of independent runs on a common time grid ``t``, with provenance ``attrs``.

    A subclass supplies its variables (:meth:`to_dataset`, :meth:`from_dataset`) and its
    rates; this class writes the attributes and coordinates every kind shares, reads them
    back and writes the file.
    """

    t: np.ndarray
    #: per-member variables over ``(run, member, t)`` (``keep="members"``), else ``None``:
    #: :mod:`slowfast.analysis.members`
    members: xr.Dataset | None
    #: the ``kind`` attribute of this type's files
    kind: ClassVar[str] = ""
    #: a variable over ``t`` that every file of this kind holds
    marker: ClassVar[str] = ""
    #: what the kind is called in messages
    what: ClassVar[str] = "slowfast results"
    #: attributes :meth:`to_dataset` writes that are derived or held in fields, not
    #: provenance: :meth:`from_dataset` leaves them out of ``attrs``
    derived_attrs: ClassVar[frozenset[str]] = frozenset()
    #: the long name of the ``run`` coordinate
    run_long_name: ClassVar[str] = "independent run"

    # ------------------------------------------------------------------ summaries
    def summary(self) -> dict[str, object]:
        """A JSON-ready dictionary: the attributes, then what the kind adds."""
        return {k: _jsonable(v) for k, v in self.attrs.items()}

    def histogram(self, var: str, t: float, bins: int | np.ndarray = 40,
                  range: tuple[float, float] | None = None
                  ) -> tuple[np.ndarray, np.ndarray, float]:
        """Counts of the per-member variable ``var`` (``"E_p"``, ``"J"``, ``"component"``;
        a springy wall's ``"E_b"``, a driven direct run's ``"W"``) over all runs and members
        at the sample nearest ``t``.

        Returns ``(counts, edges, t_used)`` as :func:`numpy.histogram` does, plus the
        sample time used. Needs a result kept with ``keep="members"``.
        """
        if self.members is None:
            raise ValueError("no per-member data: run with keep=\"members\"")
        return histogram(self.members, self.t, var, t, bins=bins, range=range)

    # ------------------------------------------------------------------ storage
    def to_dataset(self) -> xr.Dataset:
        raise NotImplementedError

    @classmethod
    def from_dataset(cls, ds: xr.Dataset) -> Results:
        raise NotImplementedError

    def _coords(self, runs: int) -> dict[str, tuple]:
        """The ``run`` and ``t`` coordinates, with units."""
        return {"run": variable("run", np.arange(runs), self.run_long_name),
                "t": variable("t", self.t, "time", TIME)}

    def _dataset(self, data: Mapping[str, tuple], coords: Mapping[str, tuple],
                 derived: Mapping[str, object]) -> xr.Dataset:
        """A dataset of ``data`` over ``coords``: provenance attributes, then ``derived``
        ones, then ``kind``."""
        import xarray as xr

        attrs = {**{k: _attr(v) for k, v in self.attrs.items()}, **derived, "kind": self.kind}
        ds = xr.Dataset(dict(data), coords=dict(coords), attrs=attrs)
        if self.members is None:
            return ds
        ds = ds.merge(self.members, combine_attrs="override")
        ds.attrs["component_names"] = self.members.attrs.get("component_names", "")
        chunk_encoding(ds)
        return ds

    @classmethod
    def _read(cls, ds: xr.Dataset) -> tuple[xr.Dataset, dict[str, object]]:
        """``ds`` with a ``run`` dimension (one stored run has none) and its provenance
        attributes; a dataset of another kind raises ``ValueError``."""
        if cls.marker not in ds or "t" not in ds.coords:
            raise ValueError(f"not a {cls.what} dataset: it needs {cls.marker} over t")
        if "run" not in ds.dims:
            ds = ds.expand_dims("run")
        skip = cls.derived_attrs | {"kind", "component_names"}
        return ds, {k: v for k, v in ds.attrs.items() if k not in skip}

    @staticmethod
    def _members_of(ds: xr.Dataset) -> xr.Dataset | None:
        """The per-member variables of a stored result (``None`` without)."""
        if "E_p" not in ds:  # every kind's per-member data has E_p
            return None
        members = ds[[k for k in MEMBER_VARIABLES if k in ds]]
        members.attrs = {"component_names": ds.attrs.get("component_names", "")}
        return members

    def to_netcdf(self, path: str | Path) -> Path:
        """Write :meth:`to_dataset` to ``path`` (netCDF 4 via h5netcdf); return the path.

        Atomic: a failed write raises :class:`slowfast.io.OutputError` and leaves any
        previous file at ``path`` unchanged. Per-member data goes chunk by chunk."""
        from ..io import write_netcdf

        return write_netcdf(path, self.to_dataset(), stream=self.members is not None)


def variable(dims: str | tuple[str, ...], values: object, long_name: str, units: str = "1"
             ) -> tuple:
    """An xarray variable ``(dims, values, attrs)`` with its ``long_name`` and ``units``."""
    return dims, values, {"long_name": long_name, "units": units}


def kind_of(ds: xr.Dataset, kinds: tuple[type[Results], ...]) -> type[Results]:
    """The result type of ``ds``: by its ``kind`` attribute, else (files written before
    it existed) the first type whose marker variable it holds, else the first type."""
    kind = ds.attrs.get("kind")
    return (next((cls for cls in kinds if kind == cls.kind), None)
            or next((cls for cls in kinds if cls.marker in ds), kinds[0]))


def open_as(path: str | Path, kinds: tuple[type[Results], ...],
            what: str = "slowfast results") -> Results:
    """The result stored at ``path``, of whichever of ``kinds`` it is; one-line
    :class:`~slowfast.errors.SlowfastError` for a missing or foreign file."""
    import xarray as xr

    from ..errors import SlowfastError

    path = Path(path)
    if not path.is_file():
        raise SlowfastError(f"no results file at {path}")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            if "E_p" not in ds:
                return kind_of(ds, kinds).from_dataset(ds.load())
        # per-member data stays on disk, read in its chunks when used
        ds = xr.open_dataset(path, engine="h5netcdf", chunks={})
        small = [k for k in ds.data_vars if k not in MEMBER_VARIABLES]
        return kind_of(ds, kinds).from_dataset(ds.assign(ds[small].load()))
    except (OSError, ValueError) as exc:
        raise SlowfastError(f"{path} is not a {what} file ({exc})") from None


def _attr(value: object) -> object:
    """netCDF attributes are numbers, strings or 1-d arrays."""
    if isinstance(value, bool):
        return int(value)
    if value is None:
        return ""
    if isinstance(value, (int, float, str, np.integer, np.floating)):
        return value
    if isinstance(value, (list, tuple, np.ndarray)):
        arr = np.asarray(value)
        return arr if arr.dtype.kind in "iuf" else json.dumps(_jsonable(value))
    if isinstance(value, Mapping):
        return json.dumps({k: _jsonable(v) for k, v in value.items()})
    return str(value)


def _jsonable(value: object) -> object:
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if np.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.ndarray):
        return [_jsonable(x) for x in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [_jsonable(x) for x in value]
    if isinstance(value, Mapping):
        return {k: _jsonable(v) for k, v in value.items()}
    return value


def pool_runs(datasets: Iterable[xr.Dataset], per_run: Set[str], totals: Sequence[str]
              ) -> tuple[list[xr.Dataset], dict[str, object]]:
    """Stored runs of one case in run order, and the attributes of the whole: the first
    run's without the ``per_run`` ones, ``runs``, the ``totals`` (times) and every
    ``count_*`` summed over the runs."""
    dss = sorted(datasets, key=lambda d: int(d.attrs["run"]))
    if not dss:
        raise ValueError("no runs to aggregate")
    attrs = {k: v for k, v in dss[0].attrs.items() if k not in per_run}
    attrs["runs"] = len(dss)
    for key in totals:
        attrs[key] = float(sum(float(d.attrs.get(key, 0.0)) for d in dss))
    for key in attrs:
        if key.startswith("count_"):
            attrs[key] = int(sum(int(d.attrs.get(key, 0)) for d in dss))
    return dss, attrs


def param_attrs(params: Mapping[str, float]) -> dict[str, float]:
    """``{"param_k": 81.0, ...}``: parameters as flat attributes."""
    return {f"param_{k}": float(v) for k, v in params.items()}
