import pytest

from slowfast.plugins import load
from slowfast.symbolic.derive import Derivation


@pytest.fixture(scope="session")
def registry():
    return load()


@pytest.fixture(scope="session")
def derivations(registry):
    """One symbolic derivation per built-in system (they do not depend on parameter values)."""
    return {name: Derivation(registry.get(name)) for name in ("rob", "stadium", "mushroom")}
