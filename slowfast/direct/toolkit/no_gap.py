"""``half_width`` of a table without a sliding gap (imported by its table module)."""

from slowfast.cache import jit


@jit
def half_width(y):
    """Never called: a table without a gap has no opening."""
    return 0.0
