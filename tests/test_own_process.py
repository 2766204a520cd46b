"""A process of slowfast's own: numba's BLAS probe without ``scipy.linalg``, and a
later ``import scipy.linalg`` that is whole. Each check runs in a fresh interpreter:
the probe only acts before numba or scipy.linalg are imported."""

import subprocess
import sys

import pytest

_PROBE = """
import sys
from slowfast import own_process
done = own_process.cheap_blas_probe()
import numba, numpy as np
from numba.core.registry import cpu_target
cpu_target.target_context.refresh()  # what a kernel's first load does: numba's probe
print("probe", done, "scipy.linalg" in sys.modules)

@numba.njit
def product(a, b):
    return np.dot(a, b)  # numba's BLAS, through the module loaded on its own

a, b = np.arange(9.0).reshape(3, 3), np.eye(3) + 1.0
print("blas", bool(np.array_equal(product(a, b), a @ b)))
import scipy.linalg
print("attribute", scipy.linalg.cython_blas is sys.modules["scipy.linalg.cython_blas"])
print("linalg", float(scipy.linalg.solve(np.diag([2.0, 4.0]), np.ones(2)).sum()))
from scipy.linalg import cython_blas, cython_lapack, blas
print("dgemm", blas.dgemm(1.0, a, b).shape, cython_lapack.__name__)
print("finders", sum(type(f).__name__ == "_Attach" for f in sys.meta_path))
print("again", own_process.cheap_blas_probe())
"""


def _lines(code: str) -> dict[str, str]:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return {line.split(" ", 1)[0]: line.split(" ", 1)[1] for line in out.stdout.splitlines()}


def test_numba_probes_blas_without_scipy_linalg_and_scipy_linalg_is_whole_later():
    got = _lines(_PROBE)
    assert got["probe"] == "True False"  # loaded on its own; numba's probe found it
    assert got["blas"] == "True"
    assert got["attribute"] == "True"  # the package has its submodule as an attribute
    assert got["linalg"] == "0.75"
    assert got["dgemm"].startswith("(3, 3)")
    assert got["finders"] == "0"  # the finder stepped aside once scipy.linalg ran
    assert got["again"] == "False"


@pytest.mark.parametrize("first", ["scipy.linalg", "numba.np.arraymath"])
def test_the_probe_does_nothing_once_scipy_linalg_or_numbas_probe_ran(first):
    got = _lines(f"import {first}\nfrom slowfast import own_process\n"
                 "print('done', own_process.cheap_blas_probe())")
    assert got["done"] == "False"


@pytest.mark.slow  # a dask cluster started, restarted and closed: ~5 s
def test_a_local_clusters_workers_are_processes_of_slowfasts_own():
    """Every worker of :func:`~slowfast.sweeps.runner.local_cluster`, a restarted one too,
    preloads the settings (dask's ``preload``)."""
    from dask.distributed import Client

    from slowfast.own_process import THRESHOLD
    from slowfast.sweeps.runner import local_cluster

    def probe():  # defined here: sent to the workers by value
        import gc
        import sys

        from numba.core.registry import cpu_target

        cpu_target.target_context.refresh()
        return gc.get_threshold()[0], "scipy.linalg" in sys.modules

    with local_cluster(1) as cluster, Client(cluster, set_as_default=False) as client:
        assert list(client.run(probe).values()) == [(THRESHOLD, False)]
        client.restart()
        assert list(client.run(probe).values()) == [(THRESHOLD, False)]
