"""The gap function of a table without a sliding gap (imported by its table module)."""

from slowfast.cache import jit


@jit
def _gap(y):
    """Never called: a table without a gap has no opening."""
    return 0.0
