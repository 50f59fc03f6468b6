"""The shipped netlists: found through the package, the same files as the checkout's
circuits/, and a clear error for a name that is not shipped."""
import os

import pytest

from e2h_netlist import NetlistError, packaged
from conftest import CIRCUITS


@pytest.mark.parametrize("name", sorted(n for n in os.listdir(CIRCUITS) if n.endswith(".yaml")))
def test_every_shipped_netlist_is_found(name):
    path = packaged.circuit(name)
    assert path.is_file() and path.name == name
    with open(os.path.join(CIRCUITS, name), "rb") as source:
        assert path.read_bytes() == source.read()


def test_a_netlist_that_is_not_shipped_is_a_clear_error():
    with pytest.raises(NetlistError, match="no shipped netlist 'heart3000.yaml'"):
        packaged.circuit("heart3000.yaml")
