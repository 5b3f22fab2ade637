"""One torch thread for the learning tests: two threads on two shared cores spin against each
other (a test went 50x slower, measured). Use with `from torch_threads import one_thread`."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import torch


@pytest.fixture(autouse=True)
def one_thread() -> Iterator[None]:
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
