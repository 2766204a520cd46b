import os

import pytest
from hypothesis import settings

from slowfast.plugins import load
from slowfast.symbolic.derive import Derivation

# CI must not fail on a counterexample first found on that run: the default profile
# replays the same examples every time; HYPOTHESIS_PROFILE=explore searches afresh.
settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=2000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(scope="session")
def registry():
    return load()


@pytest.fixture(scope="session")
def derivations(registry):
    """One symbolic derivation per built-in system (they do not depend on parameter values)."""
    return {name: Derivation(registry.get(name)) for name in ("rob", "stadium", "mushroom")}
