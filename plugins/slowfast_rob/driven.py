"""The ROB's driven direct kernel: the bar moved as prescribed, infinitely heavy.

Two hooks modules, both templates bound with the motion's ``wall`` numerics
(:func:`slowfast.direct.toolkit.driven.wall_module`) and named in the plugin's
:class:`~slowfast.direct.kernels.Kernel`: :mod:`slowfast_rob.driven_hooks` for any motion
and :mod:`slowfast_rob.driven_harmonic` for a harmonic one (``y'' = -k (y - a)``, the
springy kernel's numerics anchored to ``y(t)``). Their record, shape check and frame are
the springy ``rob`` kernel's (:func:`slowfast_rob.kernel.rob_record`). Short runs make the
same events as the generic driven kernel (tests).
"""

#: the hooks module for any motion (a template: bound with the motion's wall module)
HOOKS = "slowfast_rob.driven_hooks"
#: the hooks for a harmonic motion (``y'' = -k (y - a)``): the springy kernel's
HOOKS_HARMONIC = "slowfast_rob.driven_harmonic"
#: events between two evaluations of the motion itself: a rotation's rounding is
#: unbiased and below an ulp, so the wall stays within ~sqrt(64) ulps of ``y(t)``, and an
#: evaluation (``sin``, ``cos``) every 64 events costs about 1 % of an event
ANCHOR_EVENTS = 64

__all__ = ["ANCHOR_EVENTS", "HOOKS", "HOOKS_HARMONIC"]
