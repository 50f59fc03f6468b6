import importlib.util
import os
import textwrap

import pytest

import e2h_netlist as e2h

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CIRCUITS = os.path.join(ROOT, "circuits")


def circuit(name):
    return os.path.join(CIRCUITS, name)


def handwritten():
    """bench/eye2heart_handwritten.py, the independent implementation of docs/eye2heart-model.md."""
    path = os.path.join(ROOT, "bench", "eye2heart_handwritten.py")
    spec = importlib.util.spec_from_file_location("eye2heart_handwritten", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def netlist(text):
    """A netlist from indented YAML text in a test."""
    return e2h.load(textwrap.dedent(text))


@pytest.fixture
def compile_text():
    def build(text, backend="numpy"):
        return e2h.compile(netlist(text), backend=backend)
    return build
