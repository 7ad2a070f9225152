import os
import random

import numpy as np
import pytest

import subdiv


def _seed() -> int:
    s = os.environ.get("SUBDIV_SEED")
    return int(s) if s else random.SystemRandom().randrange(2**32)


@pytest.fixture
def rng(request):
    """A fresh seed per test, printed so a failure can be replayed (SUBDIV_SEED=…)."""
    seed = _seed()
    print(f"{request.node.name}: seed {seed} (replay with SUBDIV_SEED={seed})")
    return np.random.default_rng(seed)


@pytest.fixture(scope="session")
def gpu():
    """The GPU adapter's description, or a skip (a failure with CI=true)."""
    info = subdiv.gpu_info()
    if info is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but no GPU adapter opened")
        pytest.skip("no GPU adapter")
    return info
