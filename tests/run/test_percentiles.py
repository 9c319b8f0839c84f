"""The run's own percentiles (latency p50/p95/p99) are numpy's, bit for bit, and the heap
freeze around a run is undone after it."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from jacolab.run.assemble import percentiles
from jacolab.run.monitor import heap_frozen


@pytest.mark.parametrize("n", [1, 2, 3, 10, 101, 3001])
def test_percentiles_match_numpy_bit_for_bit(n: int) -> None:
    rng = np.random.default_rng(n)
    qs = (0, 1, 50, 95, 99, 100, 33.3)
    for x in (rng.integers(10**4, 10**7, n) * 1e-9, rng.standard_normal(n),
              rng.integers(0, 4, n).astype(np.float64), rng.exponential(1e-4, n)):
        assert percentiles(x, qs) == [float(np.percentile(x, q)) for q in qs]


def test_percentiles_nan_as_numpy() -> None:
    assert np.isnan(percentiles(np.array([1.0, np.nan, 2.0]), (50,))[0])


def test_heap_frozen_is_undone_and_leaves_an_outer_freeze() -> None:
    assert gc.get_freeze_count() == 0
    with heap_frozen():
        assert gc.get_freeze_count() > 0
    assert gc.get_freeze_count() == 0
    gc.freeze()
    try:
        outer = gc.get_freeze_count()
        with heap_frozen():
            pass
        assert gc.get_freeze_count() == outer  # the outer owner unfreezes
    finally:
        gc.unfreeze()
