"""Names of the driven model's member state: the prescribed slow law's columns of the
model kernel's layout (:mod:`slowfast.model._kernels`)."""

from ..model._kernels import (  # noqa: F401 - re-exported names
    COMP,
    CYCLE,
    D_CAPTURE_MISMATCH,
    D_FIRST_CAPTURE,
    D_FIRST_RELEASE,
    D_RELEASE_MISMATCH,
    HAZ,
    LABEL,
    LOGJ,
    N_CAPTURE,
    N_EVENT_FAIL,
    N_INT,
    N_RELEASE,
    N_SPLIT,
    OFFSET,
    STAGE,
    THETA,
)
from ..model._kernels import ENERGY as LNEP  # noqa: F401
from ..model._kernels import N_ADVANCE as N_PIECE  # noqa: F401
from ..model._kernels import N_COUNT_PRESCRIBED as N_COUNT  # noqa: F401
from ..model._kernels import N_DIAG_PRESCRIBED as N_DIAG  # noqa: F401
from ..model._kernels import N_FLOAT_PRESCRIBED as N_FLOAT  # noqa: F401

#: the counters' names, by column
COUNTERS = {"splits": N_SPLIT, "captures": N_CAPTURE, "releases": N_RELEASE,
            "pieces": N_PIECE, "unbracketed_events": N_EVENT_FAIL}
