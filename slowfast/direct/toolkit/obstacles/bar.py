"""The bar, an obstacle whose contract is the slow wall's (``import wall  # slowfast: bind``;
``docs/toolkit.md``, "The slow wall"): its hitting time is the wall's conservative root
search, after the fixed obstacles and only where the path comes within the bar's reach;
its reflection the wall's collision law (with the sticking test); its distance
``side (y - rest - y_b)``; a particle a hair behind it is put back by the kernel.
"""

from ..records import EV_BAR

EVENT = EV_BAR
COUNTER = "bar"

__all__ = ["COUNTER", "EVENT"]
