"""The controller's kernels run without numba's runtime (no reference counting)."""

from __future__ import annotations

import importlib
import pkgutil

import numba as nb
import pytest

import frabs.abs

MODULES = sorted(
    {f"frabs.abs.{m.name}" for m in pkgutil.iter_modules(frabs.abs.__path__)}
    | {"frabs.estimation.kernels", "frabs.estimation.nets"}
)


def _kernels(name: str):
    module = importlib.import_module(name)
    for value in vars(module).values():
        if isinstance(value, nb.core.registry.CPUDispatcher) and value.__module__ == name:
            yield value


@pytest.mark.parametrize("name", MODULES)
def test_every_step_kernel_is_compiled_without_the_runtime(name):
    for kernel in _kernels(name):
        assert kernel.targetoptions.get("_nrt") is False, f"{name}.{kernel.__name__}"


def test_the_kernels_were_found():
    assert sum(1 for name in MODULES for _ in _kernels(name)) > 50
