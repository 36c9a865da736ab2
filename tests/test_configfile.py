"""The typed config builder (agents.configfile.build): a frozen dataclass is the schema of a config mapping."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pytest

from agents.configfile import axis, build, keys_of, mapping, non_negative_int, one_of, optional, positive_int, spec


@dataclass(frozen=True)
class Example:
    kind: str = spec(one_of(("a", "b")))
    seeds: tuple[int, ...] = spec(axis(non_negative_int), default=(0,))
    budget: int | None = spec(optional(positive_int), default=None)
    extra: dict = spec(mapping, default_factory=dict)


def test_values_are_checked_converted_and_defaulted() -> None:
    cfg = build(Example, {"kind": "b", "seeds": [3, 1], "extra": None}, "example x.yaml")
    assert cfg == Example(kind="b", seeds=(3, 1), budget=None, extra={})
    assert build(Example, {"kind": "a", "seeds": 2, "budget": 5}, "w").seeds == (2,)
    assert keys_of(Example) == ["kind", "seeds", "budget", "extra"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.kind = "a"  # type: ignore[misc]


@pytest.mark.parametrize("data, message", [
    ({}, "example x.yaml: missing key 'kind'"),
    ({"kind": "c"}, "example x.yaml: kind 'c' is not one of ['a', 'b']"),
    ({"kind": "a", "seed": 1},
     "example x.yaml: unknown key(s) ['seed']; allowed: ['kind', 'seeds', 'budget', 'extra']"),
    ({"kind": "a", "seeds": []}, "example x.yaml: seeds is an empty list"),
    ({"kind": "a", "seeds": [1, 1]}, "example x.yaml: seeds lists a value twice: [1, 1]"),
    ({"kind": "a", "seeds": [1, -1]}, "example x.yaml: seeds must be a non-negative integer, got -1"),
    ({"kind": "a", "budget": True}, "example x.yaml: budget must be a positive integer, got True"),
    ({"kind": "a", "budget": 0}, "example x.yaml: budget must be a positive integer, got 0"),
    ({"kind": "a", "extra": [1]}, "example x.yaml: extra must be a mapping, got [1]"),
])
def test_a_bad_config_names_where_and_key(data, message) -> None:
    with pytest.raises(ValueError) as e:
        build(Example, data, "example x.yaml")
    assert str(e.value) == message
