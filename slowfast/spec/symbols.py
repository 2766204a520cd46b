"""The physics symbols, defined once.

=========  ==================================================================
symbol     meaning
=========  ==================================================================
``y``      slow variable: the bar's position (its rest position is 0)
``v``      slow velocity ``dy/dt``; the bar's mass is 1
``E_p``    fast (particle) energy, ``E_p = E - v**2/2 - U(y)``
``J``      adiabatic invariant of the current component
``w``      control parameter of a leaky component (the mushroom's throat
           half-width); trapped orbits are labelled by the value of ``w`` at
           which they are released
``t``      time
=========  ==================================================================

``d`` (an integer, not a symbol) is the number of fast degrees of freedom that
exchange energy with the slow one; ``V_c(y)`` is the phase volume of component
``c`` of the frozen fast system on the level ``E_p = 1``.
"""

import sympy as sp

y = sp.Symbol("y", real=True)
v = sp.Symbol("v", real=True)
E_p = sp.Symbol("E_p", nonnegative=True)
J = sp.Symbol("J", nonnegative=True)
w = sp.Symbol("w", positive=True)
t = sp.Symbol("t", real=True)

#: Names a description may not use for its parameters.
RESERVED = frozenset({"y", "v", "E_p", "J", "w", "t"})
