"""The two pydantic base models every record section and spec derives from.

Bottom layer: imports nothing of jacolab.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class StrictModel(BaseModel):
    """A record section: unknown keys are errors, NaN and Infinity are refused (strict JSON)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=False)


class FrozenModel(BaseModel):
    """A spec: like :class:`StrictModel`, and immutable once validated."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)
