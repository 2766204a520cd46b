import pytest

from slowfast.model import compile_model


@pytest.fixture(scope="session")
def models(registry):
    """Compiled models of the paper's systems (one numba compile each per session)."""
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = compile_model(registry.get(name))
        return cache[name]

    return get
