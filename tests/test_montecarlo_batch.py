"""A local batch kept in the core (McBatch) is the byte form's batch: the
same bytes when written, the same statistics when merged; it merges once."""

from __future__ import annotations

import numpy as np
import pytest

from insloop import _core
from insloop.errors import InputError

CFG = {"duration_s": 1800.0, "output_interval_s": 120.0}


def _finish(batch) -> dict:
    acc = _core.McAccumulator(6)
    assert acc.add(batch) == (0, 6)
    return acc.finish([50.0, 95.0])


def test_mcbatch_is_the_byte_batch():
    kept, _ = _core.mc_run_batch(
        "stationary_bias", CFG, 5, 0, 6, 2, 64, False, None, as_bytes=False
    )
    raw, _ = _core.mc_run_batch("stationary_bias", CFG, 5, 0, 6, 1, 64, False, None)
    assert isinstance(raw, bytes)
    assert kept.runs == (0, 6)
    assert kept.to_bytes() == raw
    a, b = _finish(kept), _finish(raw)
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], np.ndarray):
            assert np.array_equal(a[k].view(np.uint8), b[k].view(np.uint8)), k
        else:
            assert a[k] == b[k], k
    # Merged means taken: a second merge (or its bytes) is refused, by name.
    with pytest.raises(InputError, match="McBatch: already merged"):
        _core.McAccumulator(6).add(kept)
    with pytest.raises(InputError, match="McBatch: already merged"):
        kept.to_bytes()
    with pytest.raises(InputError, match="expected bytes or an McBatch"):
        _core.McAccumulator(6).add("not a batch")
