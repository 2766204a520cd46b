"""Numba's inliner without its redundant IR copies (slowfast.cache.inlining) makes the same
code: nested ``inline="always"`` functions give the same LLVM IR and values either way."""

import json
import os
import re
import subprocess
import sys

import pytest

from slowfast.cache import inlining

MODULE = '''
from numba import njit


@njit(inline="always")
def leaf(x, k):
    s = 0.0
    for i in range(k):
        if x > i:
            s += x * i
        else:
            s -= i * i
    return s


@njit(inline="always")
def mid(x, k):
    a = leaf(x, k)
    if a > 1.0:
        return a + leaf(x + 1.0, k)
    return a - leaf(x - 1.0, k + 1)


@njit
def top(x, k):
    return mid(x, k) * mid(-x, k) + leaf(x, 2)
'''

PROBE = '''
import json, re, sys
sys.path.insert(0, sys.argv[1])
from numba.core import inline_closurecall as icc
from slowfast.cache import compiled, inlining  # compiled installs it
import inlined_probe as m
v = [m.top(x, k) for x, k in ((0.3, 5), (2.5, 3), (-1.0, 7))]
ll = re.sub(r"0x[0-9a-f]+", "ADDR", m.top.inspect_llvm(m.top.signatures[0]))
print(json.dumps({"patched": icc.InlineWorker.inline_function is inlining._inline_function,
                  "values": v, "llvm": ll}))
'''


def _probe(tmp_path, copies: str) -> dict:
    env = {**os.environ, "SLOWFAST_NUMBA_INLINE_COPIES": copies, "SLOWFAST_CACHE": "0"}
    out = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path)], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.skipif(not inlining.applicable(), reason="not a numba version it was checked on")
def test_uncopied_inlining_makes_the_same_llvm_ir(tmp_path):
    (tmp_path / "inlined_probe.py").write_text(MODULE)
    fast, plain = _probe(tmp_path, "0"), _probe(tmp_path, "1")
    assert fast["patched"] and not plain["patched"]
    assert fast["values"] == plain["values"]
    assert re.search(r"define .*top", fast["llvm"])
    assert fast["llvm"] == plain["llvm"]


def test_it_is_in_effect_where_applicable():
    from numba.core import inline_closurecall as icc

    import slowfast.cache.compiled  # noqa: F401  (installs it)

    assert (icc.InlineWorker.inline_function is inlining._inline_function) == \
        inlining.applicable()
