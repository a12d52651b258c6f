"""The public face of ``stratbench.samplers``, in scipy.stats.qmc's style: every registered
layout's class under its own name, the registry's functions and the base types, nothing else."""

from __future__ import annotations

import inspect

import stratbench as sb
from stratbench import samplers

REGISTRY = {"registry", "register", "names", "buildable", "get", "lookup", "parameters",
            "resolve"}
BASE_TYPES = {"Sampler", "RandomizedSets", "Stratification"}


def test_every_registered_layout_is_exported_under_its_class_name():
    for name in samplers.registry.registered():
        cls = samplers.lookup(name)
        assert cls.__name__ in samplers.__all__, f"{name}: {cls.__name__} is not in __all__"
        assert getattr(samplers, cls.__name__) is cls


def test_all_holds_only_layouts_registry_functions_and_base_types():
    layouts = {samplers.lookup(name).__name__ for name in samplers.registry.registered()}
    assert len(samplers.__all__) == len(set(samplers.__all__)), "__all__ repeats a name"
    others = set(samplers.__all__) - layouts
    assert others == REGISTRY | BASE_TYPES, sorted(others ^ (REGISTRY | BASE_TYPES))
    for name in samplers.__all__:
        value = getattr(samplers, name)
        if name in layouts:
            assert inspect.isclass(value) and issubclass(value, samplers.Sampler)
        elif name in REGISTRY - {"registry"}:
            assert callable(value) and not inspect.isclass(value), name


def test_star_import_gives_the_public_face():
    namespace: dict = {}
    exec("from stratbench.samplers import *", namespace)
    assert {"Sobol", "Halton", "Jittered", "Sampler", "get"} <= set(namespace)
    assert "open_unit_interval" not in namespace  # a core helper, not a layout's


def test_every_layout_states_its_theory_apart_from_its_docstrings():
    """Each layout's ``rate_source`` (the theory table's source column) is its own short
    statement, not the base class's default, and no longer than a table cell should be."""
    default = samplers.Sampler.rate_source
    for name in samplers.registry.registered():
        cls = samplers.lookup(name)
        source = cls.rate_source
        if isinstance(source, property):  # a foreign engine states its twin's theory per instance
            source = samplers.get(name).rate_source
        assert source != default, f"{name} states no theory of its own"
        assert len(source) <= 320, f"{name}: rate_source is {len(source)} chars"
    assert sb.samplers.Sobol.rate_source in sb.analysis.theory.theory_table(["sobol"])
