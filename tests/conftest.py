import goalgan_core  # noqa: F401  (registers the gymnasium ids)
import numpy as np
import pytest
import torch

from goalgan_core.threads import pin_blas  # noqa: E402

torch.set_num_threads(1)
pin_blas()  # as inside every run (threads.one_blas_thread): tests that step tasks directly


@pytest.fixture
def rng():
    return np.random.default_rng(0)
