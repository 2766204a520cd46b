"""slowfast: slow-fast Hamiltonian systems whose fast part is not ergodic.

Layers, in the order data flows through them:

* :mod:`slowfast.spec` -- what a user writes: a frozen description of a system.
* :mod:`slowfast.symbolic` -- what sympy derives from it, and the one place where
  sympy becomes numeric (numba-callable) code.
* :mod:`slowfast.model` -- the Markov-switching model of the slow motion.
* :mod:`slowfast.direct` -- event-driven simulation of the true mechanics.
* :mod:`slowfast.analysis` -- ensembles, Delta KE, rates, equilibrium checks.
* :mod:`slowfast.cli` -- the ``slowfast`` command.
"""

__version__ = "0.1.0"

from .hookspecs import hookimpl  # noqa: E402

__all__ = ["__version__", "hookimpl"]
