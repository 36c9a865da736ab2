"""Agents stored without pickle: a JSON description plus safetensors weights.

An SB3 ``.zip`` (and a ``*.vecnormalize.pkl``) is unpickled on load, so a model file can run arbitrary code. The
shipped ``zoo:`` agents are stored instead as

* ``<algo>.json``: algo, policy class and keyword arguments (net_arch, activation, feature extractor and its
  numbers), observation and action spaces, observation-normalisation statistics as plain numbers, and the SHA-256
  of the weights file;
* ``<algo>.safetensors``: the policy's ``state_dict`` (safetensors: a JSON header and raw tensor bytes, no code).

:func:`load_policy` reads both with ``json`` and ``safetensors`` only; every class it builds comes from a fixed
allow-list (:data:`POLICY_CLASSES`, :data:`EXTRACTORS`, :data:`ACTIVATIONS`), so a description naming anything
else is refused before anything is imported or built. Predictions equal the zip's to float precision.
"""

from __future__ import annotations

# Lazy (inside the functions that need them; python3 -X importtime on top of `import agents.cli`): torch (~1.7 s) and
# safetensors.torch (torch). Every vs-gym command imports this module at start-up.
import hashlib
import importlib
import json
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from agents.atomic import atomic_write

FORMAT = "vs-gym-agent/1"
#: policy-class names allowed per algorithm -> (module, attribute)
POLICY_CLASSES = {
    "sac": {"MultiInputPolicy": ("stable_baselines3.sac.policies", "MultiInputPolicy"),
            "MlpPolicy": ("stable_baselines3.sac.policies", "MlpPolicy"),
            "SACErrorPolicy": ("agents.learn.policies", "SACErrorPolicy")},
    "td3": {"MultiInputPolicy": ("stable_baselines3.td3.policies", "MultiInputPolicy"),
            "MlpPolicy": ("stable_baselines3.td3.policies", "MlpPolicy"),
            "TD3ErrorPolicy": ("agents.learn.policies", "TD3ErrorPolicy")},
    "ppo": {"MultiInputPolicy": ("stable_baselines3.common.policies", "MultiInputActorCriticPolicy"),
            "MultiInputActorCriticPolicy": ("stable_baselines3.common.policies", "MultiInputActorCriticPolicy"),
            "MlpPolicy": ("stable_baselines3.common.policies", "ActorCriticPolicy"),
            "ActorCriticPolicy": ("stable_baselines3.common.policies", "ActorCriticPolicy"),
            "PPOErrorPolicy": ("agents.learn.policies", "PPOErrorPolicy"),
            "PPOPixelPolicy": ("agents.learn.policies", "PPOPixelPolicy"),
            "PixelKeypointPolicy": ("agents.learn.policies", "PixelKeypointPolicy")},
}
EXTRACTORS = {"ErrorFeatures": ("agents.learn.policies", "ErrorFeatures"),
              "PixelGoalFeatures": ("agents.learn.policies", "PixelGoalFeatures"),
              "KeypointGoalFeatures": ("agents.learn.policies", "KeypointGoalFeatures"),
              "CombinedExtractor": ("stable_baselines3.common.torch_layers", "CombinedExtractor"),
              "FlattenExtractor": ("stable_baselines3.common.torch_layers", "FlattenExtractor"),
              "NatureCNN": ("stable_baselines3.common.torch_layers", "NatureCNN")}
ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid")
#: constructor arguments not stored (training-only) or stored elsewhere
_DROPPED = ("lr_schedule", "optimizer_class", "optimizer_kwargs", "observation_space", "action_space")


# ---------------------------------------------------------------------------------------------- spaces
def space_to_dict(space: Any) -> dict[str, Any]:
    if isinstance(space, spaces.Dict):
        return {"type": "Dict", "spaces": {k: space_to_dict(s) for k, s in space.spaces.items()}}
    if isinstance(space, spaces.Box):
        def bound(a: np.ndarray) -> Any:
            a = np.asarray(a)
            return a.flat[0].item() if a.size and np.all(a == a.flat[0]) else a.tolist()

        return {"type": "Box", "low": bound(space.low), "high": bound(space.high), "shape": list(space.shape),
                "dtype": str(space.dtype)}
    raise ValueError(f"cannot describe observation/action space {space!r} (Dict and Box only)")


def space_from_dict(d: Any, where: str = "space") -> Any:
    if not isinstance(d, dict) or d.get("type") not in ("Dict", "Box"):
        raise ValueError(f"{where}: expected {{'type': 'Dict'|'Box', ...}}, got {d!r:.80}")
    if d["type"] == "Dict":
        return spaces.Dict({str(k): space_from_dict(v, f"{where}.{k}") for k, v in d["spaces"].items()})
    dtype = np.dtype(d["dtype"])
    if dtype.kind not in "fiu":
        raise ValueError(f"{where}: dtype {d['dtype']!r} is not numeric")
    try:
        shape = tuple(int(x) for x in d["shape"])
    except (TypeError, ValueError):
        raise ValueError(f"{where}: shape {d['shape']!r:.60} is not a list of integers") from None
    if any(n < 1 for n in shape) or len(shape) > 4 or int(np.prod(shape)) > MAX_SPACE_ELEMENTS:
        raise ValueError(f"{where}: shape {list(shape)} must have 1-4 positive sizes and at most "
                         f"{MAX_SPACE_ELEMENTS} elements")
    low = np.broadcast_to(np.asarray(d["low"], dtype=dtype), shape)
    high = np.broadcast_to(np.asarray(d["high"], dtype=dtype), shape)
    return spaces.Box(low=low, high=high, shape=shape, dtype=dtype)


# ---------------------------------------------------------------------------------------------- plain values
def _plain(x: Any, where: str) -> Any:
    """JSON-safe copy of ``x`` (numbers, strings, bools, lists, dicts); anything else is an error."""
    if x is None or isinstance(x, (bool, int, float, str)):
        return x
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (list, tuple)):
        return [_plain(v, where) for v in x]
    if isinstance(x, dict):
        return {str(k): _plain(v, f"{where}.{k}") for k, v in x.items()}
    raise ValueError(f"{where}: {type(x).__name__} value {x!r:.60} cannot be stored as plain data")


def _import(module: str, attr: str) -> Any:
    return getattr(importlib.import_module(module), attr)


def _name_of(cls: Any, table: dict[str, tuple[str, str]], what: str) -> str:
    for name, (module, attr) in table.items():
        if _import(module, attr) is cls:
            return name
    raise ValueError(f"{what} {cls!r} is not in the allow-list {sorted(table)}")


# ---------------------------------------------------------------------------------------------- export
def describe(model: Any, algo: str, obs_rms: Any = None) -> dict[str, Any]:
    """The JSON description of a loaded SB3 model (``obs_rms``: ``(dict of RunningMeanStd, clip, epsilon)``)."""
    import torch.nn as nn

    policy = model.policy
    params = dict(policy._get_constructor_parameters())
    kwargs: dict[str, Any] = {}
    for k, v in params.items():
        if k in _DROPPED:
            continue
        if k == "features_extractor_class":
            kwargs[k] = _name_of(v, EXTRACTORS, "feature extractor")
        elif k == "activation_fn":
            if not (isinstance(v, type) and issubclass(v, nn.Module) and v.__name__ in ACTIVATIONS):
                raise ValueError(f"activation {v!r} is not in the allow-list {ACTIVATIONS}")
            kwargs[k] = v.__name__
        elif k == "features_extractor_kwargs":
            kwargs[k] = _plain(v or {}, k)
        else:
            kwargs[k] = _plain(v, k)
    table = {name: spec for name, spec in POLICY_CLASSES[algo].items()}
    desc: dict[str, Any] = {
        "format": FORMAT,
        "algo": algo,
        "policy_class": _name_of(type(policy), table, "policy class"),
        "policy_kwargs": kwargs,
        "observation_space": space_to_dict(policy.observation_space),
        "action_space": space_to_dict(policy.action_space),
        "normalization": None,
    }
    if obs_rms is not None:
        rms, clip, eps = obs_rms
        desc["normalization"] = {"clip_obs": float(clip), "epsilon": float(eps),
                                 "keys": {k: {"mean": np.asarray(r.mean, dtype=float).tolist(),
                                              "var": np.asarray(r.var, dtype=float).tolist()}
                                          for k, r in rms.items()}}
    return desc


def export(model: Any, algo: str, dest: str | Path, obs_rms: Any = None, extra: dict[str, Any] | None = None) -> Path:
    """Write ``dest`` (``<name>.json``) and its ``<name>.safetensors``; return the JSON path. Both are written
    through temporary files and renamed, the JSON last: where the JSON is, the agent is complete (a JSON whose
    weights were replaced later fails :func:`load_policy`'s checksum)."""
    from safetensors.torch import save_model


    dest = Path(dest)
    desc = describe(model, algo, obs_rms)
    weights = dest.with_suffix(".safetensors")
    atomic_write(weights, lambda tmp: save_model(model.policy, tmp, metadata={"format": FORMAT, "algo": algo}),
                 binary_file=False)
    desc["weights"] = weights.name
    desc["weights_sha256"] = hashlib.sha256(weights.read_bytes()).hexdigest()
    desc.update(extra or {})
    atomic_write(dest, json.dumps(desc, indent=1))
    return dest


# ---------------------------------------------------------------------------------------------- load
class _RMS:
    """Running mean/variance as plain arrays (what :class:`agents.learn.zoo.AgentPolicy` reads)."""

    def __init__(self, mean: Any, var: Any) -> None:
        self.mean, self.var = np.asarray(mean, dtype=np.float64), np.asarray(var, dtype=np.float64)


#: size limits of an agent description: a crafted file must not make the loader ask for unbounded memory
MAX_DESCRIPTION_BYTES = 16 * 2**20
MAX_SPACE_ELEMENTS = 2**22  # elements of one Box of the observation or action space
MAX_LAYER_WIDTH = 4096
MAX_LAYERS = 16
MAX_PARAMETERS = 10**8  # the policy's fully connected layers, estimated from the spaces and net_arch


def read_description(path: str | Path) -> dict[str, Any]:
    """The JSON description (ValueError naming the file when it is not one, or is larger than
    :data:`MAX_DESCRIPTION_BYTES`)."""
    path = Path(path)
    size = path.stat().st_size
    if size > MAX_DESCRIPTION_BYTES:
        raise ValueError(f"{path} is {size} bytes: larger than an agent description may be ({MAX_DESCRIPTION_BYTES})")
    try:
        desc = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{path} is not a vs-gym agent description (JSON): {e}") from e
    except RecursionError:
        raise ValueError(f"{path} is not a vs-gym agent description: its JSON is nested too deeply") from None
    if not isinstance(desc, dict) or desc.get("format") != FORMAT:
        raise ValueError(f"{path} is not a vs-gym agent description (format {FORMAT!r} expected)")
    return desc


def check_network_size(net_arch: Any, obs_space: Any, where: str) -> None:
    """``net_arch`` (a list of widths, or a dict of such lists) within :data:`MAX_LAYERS` layers of at most
    :data:`MAX_LAYER_WIDTH`, and the fully connected layers it makes from the non-image observation within
    :data:`MAX_PARAMETERS` (an estimate: input x first width + the products of consecutive widths, per branch)."""
    if net_arch is None:
        return
    branches = list(net_arch.values()) if isinstance(net_arch, dict) else [net_arch]
    spaces_ = obs_space.spaces.values() if hasattr(obs_space, "spaces") else [obs_space]
    n_in = sum(int(np.prod(sp.shape)) for sp in spaces_ if len(sp.shape) < 3)  # images go through an extractor
    total = 0
    for widths in branches:
        if not isinstance(widths, list) or len(widths) > MAX_LAYERS or not all(
                isinstance(w, int) and not isinstance(w, bool) and 1 <= w <= MAX_LAYER_WIDTH for w in widths):
            raise ValueError(f"{where}: {widths!r:.80} must be a list of at most {MAX_LAYERS} widths, each an "
                             f"integer in [1, {MAX_LAYER_WIDTH}]")
        sizes = [n_in, *widths]
        total += sum(a * b for a, b in zip(sizes[:-1], sizes[1:]))
    if total > MAX_PARAMETERS:
        raise ValueError(f"{where}: about {total} weights, more than an agent description may ask for "
                         f"({MAX_PARAMETERS})")


def load_policy(path: str | Path) -> tuple[Any, Any, dict[str, Any]]:
    """(SB3 policy in eval mode, ``(obs_rms, clip, eps)`` or None, description) of ``<name>.json``. Reads JSON and
    safetensors only: never unpickles. ValueError (naming the file) on anything unexpected."""
    import torch.nn as nn
    from safetensors import SafetensorError
    from safetensors.torch import load_model

    path = Path(path)
    desc = read_description(path)
    algo = desc.get("algo")
    if algo not in POLICY_CLASSES:
        raise ValueError(f"{path}: unknown algo {algo!r}")
    name = desc.get("policy_class")
    if name not in POLICY_CLASSES[algo]:
        raise ValueError(f"{path}: policy class {name!r} is not in the allow-list {sorted(POLICY_CLASSES[algo])}")
    kwargs = dict(desc.get("policy_kwargs") or {})
    bad = [k for k in kwargs if k in _DROPPED]
    if bad:
        raise ValueError(f"{path}: policy_kwargs may not set {bad}")
    if "features_extractor_class" in kwargs:
        fe = kwargs["features_extractor_class"]
        if fe not in EXTRACTORS:
            raise ValueError(f"{path}: feature extractor {fe!r} is not in the allow-list {sorted(EXTRACTORS)}")
        kwargs["features_extractor_class"] = _import(*EXTRACTORS[fe])
    if "activation_fn" in kwargs:
        if kwargs["activation_fn"] not in ACTIVATIONS:
            raise ValueError(f"{path}: activation {kwargs['activation_fn']!r} is not in the allow-list {ACTIVATIONS}")
        kwargs["activation_fn"] = getattr(nn, kwargs["activation_fn"])
    for k, v in kwargs.items():
        if k not in ("features_extractor_class", "activation_fn"):
            _plain(v, f"{path}: policy_kwargs.{k}")  # only plain data reaches the constructor
    obs_space = space_from_dict(desc.get("observation_space"), f"{path}: observation_space")
    act_space = space_from_dict(desc.get("action_space"), f"{path}: action_space")
    check_network_size(kwargs.get("net_arch"), obs_space, f"{path}: policy_kwargs.net_arch")
    weights = path.with_name(str(desc.get("weights", "")))
    if weights.parent != path.parent or weights.suffix != ".safetensors" or not weights.is_file():
        raise ValueError(f"{path}: weights file {desc.get('weights')!r} (a .safetensors beside it) not found")
    digest = hashlib.sha256(weights.read_bytes()).hexdigest()
    if desc.get("weights_sha256") not in (None, digest):
        raise ValueError(f"{weights}: SHA-256 {digest} differs from the description's {desc['weights_sha256']}")
    try:
        policy = _import(*POLICY_CLASSES[algo][name])(obs_space, act_space, lambda _: 0.0, **kwargs)
    except TypeError as e:  # e.g. a keyword the policy class does not take
        raise ValueError(f"{path}: policy_kwargs do not fit {name}: {e}") from None
    try:
        load_model(policy, str(weights), strict=True, device="cpu")
    except (SafetensorError, RuntimeError, OSError, ValueError) as e:
        raise ValueError(f"{weights} is not a safetensors file of this policy: {e}") from e
    policy.set_training_mode(False)
    obs_rms = None
    norm = desc.get("normalization")
    if norm:
        obs_rms = ({k: _RMS(v["mean"], v["var"]) for k, v in norm["keys"].items()}, float(norm["clip_obs"]),
                   float(norm["epsilon"]))
    return policy, obs_rms, desc
