import pytest


@pytest.fixture(scope="session")
def tables():
    from slowfast_mushroom.table import build_table as mushroom
    from slowfast_rob.table import build_table as rob
    from slowfast_stadium.table import build_table as stadium

    return {"rob": rob({}), "stadium": stadium({}), "mushroom": mushroom({})}
