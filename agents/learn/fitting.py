"""Supervised fitting of a policy by minibatches: the loop shared by the distilled pixel agent
(:mod:`agents.learn.distill`) and behaviour cloning (:mod:`agents.learn.imitate`)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any


def fit_minibatches(policy: Any, params: Iterable[Any], n: int, epochs: int, batch_size: int, lr: float,
                    loss_of: Callable[[Any], Any], permute: Callable[[int], Any]) -> list[float]:
    """``epochs`` passes of Adam (learning rate ``lr``) over ``n`` samples in minibatches of ``batch_size``, in the
    order ``permute(n)`` gives each pass (an index tensor); ``loss_of(idx)`` is a minibatch's loss tensor. The
    policy is in training mode meanwhile. Returns the sample-weighted mean loss of each pass."""
    import torch

    opt = torch.optim.Adam(list(params), lr=lr)
    losses = []
    policy.set_training_mode(True)
    for _ in range(int(epochs)):
        order = permute(n)
        total = 0.0
        for i in range(0, n, batch_size):
            idx = order[i:i + batch_size]
            loss = loss_of(idx)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / n)
    policy.set_training_mode(False)
    return losses
