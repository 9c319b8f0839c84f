"""The entry point's environment defaults: one BLAS thread and no pydantic plugin search, each
only where the environment does not say otherwise."""

from __future__ import annotations

import os

import pytest

from jacolab.__main__ import NO_PYDANTIC_PLUGINS, ONE_BLAS_THREAD, default_environment

NAMES = [*ONE_BLAS_THREAD, *NO_PYDANTIC_PLUGINS]


def test_unset_names_get_the_defaults(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in NAMES:
        monkeypatch.delenv(name, raising=False)
    default_environment()
    assert {n: os.environ[n] for n in NAMES} == {**ONE_BLAS_THREAD, **NO_PYDANTIC_PLUGINS}
    assert os.environ["PYDANTIC_DISABLE_PLUGINS"] == "__all__"  # a value pydantic honours


@pytest.mark.parametrize("user_value", ["", "logfire", "4"])
def test_a_value_the_user_set_is_kept(monkeypatch: pytest.MonkeyPatch, user_value: str) -> None:
    for name in NAMES:
        monkeypatch.setenv(name, user_value)
    default_environment()
    assert {n: os.environ[n] for n in NAMES} == dict.fromkeys(NAMES, user_value)
