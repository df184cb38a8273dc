"""The docstring examples of the modules that run headless and quickly are run as
tests (issue 11: examples that are never run go stale). The expected values in
them come from the functions' sources (papers, closed forms) as each docstring says."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import numpy as np
import pytest

import pbrviz

# NumPy's default print options: something imported earlier in the suite (not pbrviz)
# leaves legacy 1.13 printing on, which changes the examples' array reprs
PRINT_DEFAULTS = dict(precision=8, threshold=1000, edgeitems=3, linewidth=75, suppress=False,
                      nanstr="nan", infstr="inf", sign="-", floatmode="maxprec", legacy=False)

PACKAGES = ["pbrviz.brdf", "pbrviz.scene", "pbrviz.ibl"]
MODULES = ["pbrviz", "pbrviz.models", "pbrviz.evaluate", "pbrviz.constants",
           "pbrviz.atomic", "pbrviz.tiles", "pbrviz.envmap", "pbrviz.envmap_np", "pbrviz.render.api"]


def _modules():
    names = list(MODULES)
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        names.append(pkg)
        names += [f"{pkg}.{m.name}" for m in pkgutil.iter_modules(mod.__path__)]
    return names


@pytest.mark.parametrize("name", _modules())
def test_docstring_examples_run(name):
    mod = importlib.import_module(name)
    with np.printoptions(**PRINT_DEFAULTS):
        result = doctest.testmod(mod, verbose=False, report=True)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {name} failed"


def test_some_examples_exist():
    # the examples above are real: the library's own docstrings hold dozens of them
    total = sum(doctest.testmod(importlib.import_module(n), report=False).attempted
                for n in _modules())
    assert total >= 50, total
