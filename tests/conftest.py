import os
import sys
from pathlib import Path

import pytest
import torch

sys.path.insert(0, str(Path(__file__).parent))


def pytest_configure(config):
    """Under pytest-xdist, share the cores among the workers: each worker's torch gets
    ``cores // workers`` threads (several workers each spinning on every core would slow all
    of them down). Tests that need a thread count set it themselves."""
    workers = os.environ.get("PYTEST_XDIST_WORKER_COUNT")
    if workers:
        torch.set_num_threads(max(1, (os.cpu_count() or 1) // int(workers)))


@pytest.fixture(autouse=True)
def _registries_as_they_were():
    """What a test registers (a plugin's layouts, integrands, warps, techniques) lasts for that
    test only: the registries are put back as they were, so no later test in the same worker
    sees a name it did not load (the theory table, the static catalogue, the exports)."""
    import stratbench as sb

    registries = [sb.samplers.registry, sb.integrands.registry, sb.warps.registry,
                  sb.techniques.registry]
    saved = [dict(registry._classes) for registry in registries]
    yield
    for registry, classes in zip(registries, saved):
        registry._classes.clear()
        registry._classes.update(classes)
