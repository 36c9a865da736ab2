"""A crafted agent description is refused in one line before anything large is allocated."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

pytest.importorskip("torch")

from agents.learn.safemodel import MAX_DESCRIPTION_BYTES, load_policy  # noqa: E402

SHIPPED = Path(__file__).resolve().parents[1] / "agents" / "zoo" / "pointsface" / "free" / "sac.json"


def _crafted(tmp_path: Path, change) -> Path:
    desc = json.loads(SHIPPED.read_text())
    change(desc)
    path = tmp_path / "sac.json"
    path.write_text(json.dumps(desc))
    shutil.copy(SHIPPED.with_name(desc["weights"]), tmp_path / desc["weights"])
    return path


def test_the_shipped_description_loads(tmp_path: Path) -> None:
    policy, _, _ = load_policy(_crafted(tmp_path, lambda d: None))
    assert sum(p.numel() for p in policy.parameters()) > 0


@pytest.mark.parametrize("change, match", [
    (lambda d: d["policy_kwargs"].__setitem__("net_arch", [10**6, 10**6]), "widths"),
    (lambda d: d["policy_kwargs"].__setitem__("net_arch", [-64, 64]), "widths"),
    (lambda d: d["policy_kwargs"].__setitem__("net_arch", [4096] * 40), "widths"),
    (lambda d: d["policy_kwargs"].__setitem__("net_arch", {"pi": [4096] * 16, "qf": [4096] * 16}), "weights"),
    (lambda d: d["observation_space"]["spaces"]["observation"].__setitem__("shape", [10**9]), "elements"),
    (lambda d: d["observation_space"]["spaces"]["observation"].__setitem__("shape", [-3]), "positive"),
    (lambda d: d["policy_kwargs"].__setitem__("no_such_option", 3), "do not fit"),
])
def test_crafted_descriptions_are_refused_in_one_line(tmp_path: Path, change, match: str) -> None:
    with pytest.raises(ValueError, match=match) as e:
        load_policy(_crafted(tmp_path, change))
    assert "\n" not in str(e.value)


def test_a_deeply_nested_or_huge_file_is_refused(tmp_path: Path) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ValueError, match="nested too deeply"):
        load_policy(deep)
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (MAX_DESCRIPTION_BYTES + 1))
    with pytest.raises(ValueError, match="larger than"):
        load_policy(big)
