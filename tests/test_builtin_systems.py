"""The built-in plugins pass the same end-to-end check any plugin author gets."""

import pytest

from slowfast.testing import check_system


@pytest.mark.parametrize("name", ["rob", "stadium", "mushroom"])
def test_builtin_system_end_to_end(registry, name):
    check_system(registry.get(name))
