"""A record larger than the reader accepts is never written (issue 21): refused before the run
when even its smallest possible size is over :data:`~jacolab.record.io.MAX_RECORD_BYTES`, and
checked exactly before the atomic write. The estimate is a lower bound: never above the real
size, so it never refuses a run whose record would fit."""

from __future__ import annotations

from pathlib import Path

import pytest

from jacolab.errors import OutputError
from jacolab.record import io


@pytest.mark.parametrize(("lab", "jacobian"), [("lab-planar", None), ("lab-ur5", "both"),
                                               ("lab-ur5", "position")])
def test_the_estimate_is_below_the_real_size(lab: str, jacobian: str | None) -> None:
    from jacolab.api import run_lab

    kw = {} if jacobian is None else {"jacobian": jacobian}
    record = run_lab(lab, out=None, plots=False, duration_s=0.2, **kw)
    kinds = list(record.traces.kinds)
    bound = io.min_record_bytes(len(record.traces.t_s), len(record.robot.joint_names), kinds)
    real = len(io.to_json(record).encode())
    assert 0 < bound < real, (bound, real)


def test_the_serialized_size_is_checked_before_the_write(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    from jacolab.api import run_lab

    record = run_lab("lab-planar", out=None, plots=False, duration_s=0.05)
    size = len(io.to_json(record).encode())
    monkeypatch.setattr(io, "MAX_RECORD_BYTES", size - 1)
    with pytest.raises(OutputError) as err:
        io.write_record(record, tmp_path)
    text = str(err.value)
    assert f"{size / 2**20:,.0f} MiB of JSON (serialized" in text and "nothing was written" in text
    assert not list(tmp_path.rglob("*.json")) and not list(tmp_path.rglob("*.partial"))
    monkeypatch.setattr(io, "MAX_RECORD_BYTES", size)
    _saved, path = io.write_record(record, tmp_path)
    assert io.load_one(path).record.record_id == record.record_id
