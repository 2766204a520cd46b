import pytest


@pytest.fixture(scope="session")
def tables():
    from slowfast.direct.engine import system_table
    from slowfast.plugins import registry

    reg = registry()
    return {n: system_table(reg.get(n), reg.get(n).resolve({}))
            for n in ("rob", "stadium", "mushroom")}
