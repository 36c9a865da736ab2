"""The typed config builder (vs_gym.schema.build): a frozen dataclass is the schema of a config mapping."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pytest

from vs_gym.schema import (
    at,
    axis,
    build,
    items,
    keys_of,
    mapping,
    non_negative_int,
    number,
    one_of,
    optional,
    positive_int,
    refused,
    section,
    spec,
    text,
)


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


@dataclass(frozen=True, kw_only=True)
class Part:
    size: float = spec(number(positive=True))
    tag: str = spec(text, default="")


@dataclass(frozen=True, kw_only=True)
class Whole:
    name: str = spec(text)
    parts: tuple[Part, ...] = spec(items(section(Part)), default=())
    origin: Part | None = spec(optional(section(Part)), default=None)


@pytest.mark.parametrize("data, plain, quoted", [
    ({"name": "w", "parts": [{"size": 1}, {"size": -1}]},
     "w.yaml: parts[1].size must be > 0, got -1", "w.yaml: key 'parts[1].size': must be > 0, got -1"),
    ({"name": "w", "parts": [{"size": 1, "colour": "red"}]},
     "w.yaml: unknown key(s) ['parts[0].colour']; allowed: ['size', 'tag']",
     "w.yaml: key 'parts[0].colour': unknown key (allowed: ['size', 'tag'])"),
    ({"name": "w", "origin": {"tag": "o"}},
     "w.yaml: missing key 'origin.size'", "w.yaml: key 'origin.size': is missing"),
    ({"name": "w", "parts": {"size": 1}},
     "w.yaml: parts must be a list, got {'size': 1}", "w.yaml: key 'parts': must be a list, got {'size': 1}"),
    ({"name": "w", "origin": 3},
     "w.yaml: origin must be a mapping, got 3", "w.yaml: key 'origin': must be a mapping, got 3"),
])
def test_nested_sections_and_lists_name_the_full_key(data, plain, quoted) -> None:
    with pytest.raises(ValueError) as e:
        build(Whole, data, "w.yaml")
    assert str(e.value) == plain
    with pytest.raises(KeyError) as e:  # any error class; the scenario files' quoted form
        build(Whole, data, "w.yaml", error=KeyError, quote=True)
    assert e.value.args[0] == quoted


def test_a_later_check_refuses_its_key_with_at() -> None:
    w = build(Whole, {"name": "w", "parts": [{"size": 2.0}]}, "w.yaml")
    assert w.parts == (Part(size=2.0),)

    def too_big(p: Part) -> None:
        if p.size > 1:
            raise ValueError(f"is larger than the whole ({p.size})")

    with pytest.raises(ValueError) as e, refused("w.yaml"):
        at("parts[0]", too_big, w.parts[0])
    assert str(e.value) == "w.yaml: parts[0] is larger than the whole (2.0)"
