"""Column layout of the driven model's member state (shared by the kernel and the engine).

Kept out of the kernel template so that the Python side can name columns without
importing a template (templates are only ever imported once bound).
"""

# columns of the float state
LNEP, LOGJ, HAZ, THETA, LABEL, OFFSET = range(6)
N_FLOAT = 6
# columns of the int state
COMP, STAGE, CYCLE = range(3)
N_INT = 3
# per-member counters
N_SPLIT, N_CAPTURE, N_RELEASE, N_PIECE, N_EVENT_FAIL = range(5)
N_COUNT = 5
COUNTERS = ("splits", "captures", "releases", "pieces", "unbracketed_events")
# per-member diagnostics: running maxima of the event functions at the located events,
# and the times of the first capture and the first release (-1: none yet)
D_CAPTURE_MISMATCH, D_RELEASE_MISMATCH, D_FIRST_CAPTURE, D_FIRST_RELEASE = range(4)
N_DIAG = 4
