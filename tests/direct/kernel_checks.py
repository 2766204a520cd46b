"""Checks shared by the tests of every specialised direct kernel against the generic one.

They are public (:mod:`slowfast.direct.toolkit.checks`), so plugin authors use the same.
"""

from slowfast.direct.toolkit.checks import (  # noqa: F401
    EVENTS,
    assert_ensembles_agree,
    assert_same_run,
    both,
    slow_states,
)
