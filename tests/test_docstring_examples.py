"""The Examples sections of the library's entry points run as written (doctest)."""
import doctest
import importlib

import pytest

MODULES = ["armctl.base.words", "sim.studies.common.tables", "sim.animation.scene", "sim.core.model", "sim.engine.simulator", "sim.studies.common.runs", "sim.studies.paper.criteria"]


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.setenv("ARMCTL_CACHE", str(tmp_path))
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0
