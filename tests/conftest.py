import goalgan_core  # noqa: F401  (registers the gymnasium ids)
import numpy as np
import pytest
import torch

from goalgan_core.threads import pin_blas  # noqa: E402

torch.set_num_threads(1)
pin_blas()  # as inside every run (threads.one_blas_thread): tests that step tasks directly


def pytest_collection_modifyitems(items):
    """The smoke-figures tests first. Under `make test` (pytest-xdist with --dist loadgroup
    --no-loadscope-reorder: work is handed out in collection order, a group to one worker) they
    are the longest unit of work; started first, the other worker runs the rest meanwhile."""
    def smoke_figures_last(item):
        group = item.get_closest_marker("xdist_group")
        return not (group and group.args == ("smoke_figures",))
    items.sort(key=smoke_figures_last)


@pytest.fixture
def rng():
    return np.random.default_rng(0)
