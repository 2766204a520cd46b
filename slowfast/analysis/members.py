"""Per-member histories on the sample grid: what ``keep="members"`` adds to a result.

Every member's ``E_p``, invariant ``J = E_p**(d/2) G_c(y)`` and component index, on the
times ``t`` of the curves, as variables with dims ``(run, member, t)`` of the result's
``members`` Dataset; which wall and engine adds what, and the memory and disk cost, are in
docs/howto/results-in-xarray.md ("Per-member histories"), the variables in
docs/reference/result-files.md. The runs write the variables to a netCDF file as they make
them (:class:`MemberSpool`, in ``$TMPDIR``, removed when the process ends) and the result
reads them back lazily in chunks of :data:`CHUNKS`.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from .samples import Samples

if TYPE_CHECKING:
    import xarray as xr

    from ..symbolic.numeric import NumericLaws

ENERGY, TIME = "energy unit", "time unit"
_RMT, _RM = ("run", "member", "t"), ("run", "member")

#: ``name: (dims, long_name, units, dtype)`` of every per-member variable.
MEMBER_VARIABLES: dict[str, tuple[tuple[str, ...], str, str, str]] = {
    "E_b": (_RMT, "bar energy v**2/2 + U(y) of each member", ENERGY, "float64"),
    "E_p": (_RMT, "particle (fast) energy of each member", ENERGY, "float64"),
    "W": (_RMT, "work of the moving wall on the particle since t = 0", ENERGY, "float64"),
    "J": (_RMT, "adiabatic invariant E_p**(d/2) G_c(y) of the member's component (NaN where "
          "the component is not known)", "energy unit**(d/2) * phase volume at E_p = 1",
          "float64"),
    "component": (_RMT, "index of the member's component in the attribute component_names "
                  "(-1: not known)", "1", "int8"),
    "n_captures": (_RM, "captures of the member over the run", "1", "int64"),
    "n_releases": (_RM, "releases of the member over the run", "1", "int64"),
    "n_splits": (_RM, "splits of the member over the run", "1", "int64"),
    "first_capture_t": (_RM, "time of the member's first capture (NaN: none)", TIME, "float64"),
    "stop_time": (_RM, "time the member stopped (E_p/E_p(0) reached stop_ratio; NaN: never)",
                  TIME, "float64"),
}
#: Bytes per (run, member, sample) of a springy wall's variables over ``(run, member, t)``.
BYTES_PER_SAMPLE = sum(np.dtype(MEMBER_VARIABLES[k][3]).itemsize
                       for k in ("E_b", "E_p", "J", "component"))

#: netCDF chunk shape of the ``(run, member, t)`` variables (clipped to the sizes).
CHUNKS = (1, 1024, 256)

KEEPS = ("curves", "members")
#: the per-member variables each (wall, method) keeps
KEPT = {("springy", "model"): ("E_b", "E_p", "J", "component", "n_captures", "n_releases",
                               "n_splits", "first_capture_t"),
        ("springy", "direct"): ("E_b", "E_p", "J", "component"),
        ("prescribed", "model"): ("E_p", "J", "component", "n_captures", "n_releases",
                                  "n_splits", "first_capture_t"),
        ("prescribed", "direct"): ("E_p", "W", "J", "component", "stop_time")}


def member_arrays(s: Samples, laws: NumericLaws, components: np.ndarray | None
                  ) -> dict[str, np.ndarray]:
    """``E_b``, ``E_p``, ``J`` and ``component`` of every member at every sample of ``s``.

    ``components`` (members, n_t) from the model; ``None`` for an engine that does not
    know them: then the single component of a one-component system, else ``-1``.
    """
    E_b = 0.5 * s.v**2 + _per_point(lambda y: laws.U(y), s.y)
    return {"E_b": E_b, **invariants(np.array(s.E_p, dtype=float), s.y, laws, components)}


def invariants(E_p: np.ndarray, y: np.ndarray, laws: NumericLaws,
               components: np.ndarray | None) -> dict[str, np.ndarray]:
    """``E_p``, ``J`` and ``component`` of members (members x times) at bar positions
    ``y`` (the same shape, or one row for a prescribed path); ``components`` as in
    :func:`member_arrays`."""
    shape = E_p.shape
    path = np.ndim(y) < 2  # a prescribed path: one y per time, every member's
    y = np.broadcast_to(np.asarray(y, dtype=float), shape[1:] if path else shape)
    if components is None:
        known = len(laws.names) == 1 and laws.period <= 0
        components = np.full(shape, 0 if known else -1, dtype=np.int8)
    comp = np.asarray(components, dtype=np.int8)
    J = np.full(shape, np.nan)
    for c in np.unique(comp):
        if c < 0:
            continue
        sel = comp == c
        logG = _per_point(lambda v, c=int(c): laws.logG(c, v), y if path else y[sel])
        if path:
            logG = np.broadcast_to(logG, shape)[sel]
        with np.errstate(divide="ignore", invalid="ignore"):
            J[sel] = np.exp(0.5 * laws.d * np.log(E_p[sel]) + logG)
    return {"E_p": E_p, "J": J, "component": comp}


def _per_point(fn: Callable[[float], float], y: np.ndarray) -> np.ndarray:
    # the compiled laws take scalars; one call per point (about a microsecond each)
    # rather than compiling an array version of every law
    flat = np.asarray(y, dtype=float).ravel()
    return np.fromiter((fn(float(v)) for v in flat), dtype=float, count=flat.size
                       ).reshape(np.shape(y))


def concat_chunks(chunks: Sequence[Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Per-chunk member arrays joined along time."""
    return {k: np.concatenate([c[k] for c in chunks], axis=1) for k in chunks[0]}


_SPOOL_DIR: list[str] = []


def _spool_dir() -> str:
    """One temporary directory per process for the spools, removed at exit."""
    if not _SPOOL_DIR:
        _SPOOL_DIR.append(tempfile.mkdtemp(prefix="slowfast-members-"))
        atexit.register(shutil.rmtree, _SPOOL_DIR[0], True)
    return _SPOOL_DIR[0]


class MemberSpool:
    """Per-member variables ``names`` of ``runs`` runs of ``members``, written to a netCDF
    file as they come (:meth:`write`) and read back lazily (:meth:`dataset`).

    The file is made at the first write, which gives the sample grid ``t`` and the laws
    (component names, and ``d`` for the units of ``J``). Unwritten samples (a run that
    stopped early) read as NaN (``component``: -1; event counts: 0).
    """

    def __init__(self, runs: int, members: int, names: Sequence[str]):
        self.runs, self.members, self.names = runs, members, tuple(names)
        self._file = None
        self.path = ""

    def _create(self, t: np.ndarray, component_names: Sequence[str], d: int) -> None:
        import h5netcdf

        fd, self.path = tempfile.mkstemp(suffix=".nc", dir=_spool_dir())
        os.close(fd)
        f = self._file = h5netcdf.File(self.path, "w")
        t = np.asarray(t, dtype=float)
        f.dimensions = {"run": self.runs, "member": self.members, "t": len(t)}
        for name, data, attrs in (("run", np.arange(self.runs), {}),
                                  ("member", np.arange(self.members),
                                   {"long_name": "ensemble member", "units": "1"}),
                                  ("t", t, {})):
            f.create_variable(name, (name,), data=data).attrs.update(attrs)
        for name in self.names:
            dims, long, units, dtype = MEMBER_VARIABLES[name]
            fill = -1 if name == "component" else (0 if dtype == "int64" else np.nan)
            sizes = tuple(min(c, f.dimensions[k].size) for c, k in zip(CHUNKS, dims,
                                                                       strict=False))
            v = f.create_variable(name, dims, dtype, fillvalue=fill, chunks=sizes)
            if dtype != "float64":  # the fill is a value here, not a mark of missing data
                del v.attrs["_FillValue"]
            v.attrs.update(long_name=long, units=units.replace("(d/2)", f"{d / 2:g}"))
        f.attrs["component_names"] = ",".join(component_names)

    def write(self, run: int, arrays: Mapping[str, np.ndarray], *, t: np.ndarray | None = None,
              laws: NumericLaws | None = None, members: slice = slice(None),
              start: int = 0) -> None:
        """``arrays`` (members x times from sample ``start`` on, or one value per member)
        of ``run``; the first write also gives ``t`` and ``laws``."""
        if self._file is None:
            self._create(t, laws.names, laws.d)
        for name, arr in arrays.items():
            var = self._file.variables[name]
            if var.ndim == 3:
                var[run, members, start:start + arr.shape[1]] = arr
            else:
                var[run, members] = arr

    def dataset(self) -> xr.Dataset:
        """Close the file and open it lazily (dask arrays over its chunks)."""
        import xarray as xr

        self._file.close()
        return xr.open_dataset(self.path, engine="h5netcdf", chunks={})


def chunk_encoding(ds: xr.Dataset) -> None:
    """Set netCDF chunk sizes on the ``(run, member, t)`` variables of ``ds`` (in place)."""
    for name, (dims, *_rest) in MEMBER_VARIABLES.items():
        if name in ds and len(dims) == 3 and ds[name].dims == dims:
            sizes = tuple(min(c, ds.sizes[d]) for c, d in zip(CHUNKS, dims, strict=True))
            ds[name].encoding["chunksizes"] = sizes


def histogram(ds: xr.Dataset, t_grid: np.ndarray, var: str, t: float,
              bins: int | np.ndarray = 40, range: tuple[float, float] | None = None
              ) -> tuple[np.ndarray, np.ndarray, float]:
    """Counts of ``var`` over all runs and members at the sample nearest ``t``.

    Returns ``(counts, edges, t_used)``; NaN values (runs that stopped early) are left
    out, so the counts sum to runs x members when every run reached ``t``. Reads only
    that sample's chunks of a lazily opened ``ds``.
    """
    if var not in ds or ds[var].dims != _RMT:
        names = [k for k, v in MEMBER_VARIABLES.items() if v[0] == _RMT and k in ds]
        raise ValueError(f"var = {var!r} must be one of {', '.join(names)}")
    i = int(np.argmin(np.abs(np.asarray(t_grid) - float(t))))
    vals = np.asarray(ds[var].isel(t=i).values, dtype=float).ravel()
    vals = vals[np.isfinite(vals)]
    if range is None and vals.size and np.ndim(bins) == 0:
        lo, hi = float(vals.min()), float(vals.max())
        # members started on one level (E_b(0) = ensemble E) differ by round-off only, too
        # little for numpy to cut into bins: a unit range from half below the level, so the
        # level is one bin's left edge and every member falls in that bin
        if hi - lo <= 1e-9 * max(abs(lo), abs(hi), 1.0):
            range = (lo - 0.5, lo + 0.5)
    counts, edges = np.histogram(vals, bins=bins, range=range)
    return counts, edges, float(t_grid[i])
