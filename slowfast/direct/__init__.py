"""Direct event-driven simulation of springy billiards (SPEC section 5).

``geometry`` describes tables as data, ``_kernels`` is the compiled event loop,
``engine`` validates, draws ensembles and returns :class:`~slowfast.analysis.samples.Samples`.
"""

from .engine import initial_states, register_kernel, run_ensemble, simulate
from .geometry import Arc, Bar, Segment, SlidingGap, Table

__all__ = ["Arc", "Bar", "Segment", "SlidingGap", "Table", "initial_states",
           "register_kernel", "run_ensemble", "simulate"]
