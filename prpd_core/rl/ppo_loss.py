"""PPO loss terms (paper eq. 3), one function each; ``learner.py`` sums them."""

from __future__ import annotations

import torch


def surrogate_loss(log_prob: torch.Tensor, old_log_prob: torch.Tensor, advantages: torch.Tensor,
                   clip: float) -> torch.Tensor:
    """-E[min(rho A, clip(rho, 1 - eps, 1 + eps) A)], rho = pi(a|s) / pi_old(a|s)."""
    ratio = torch.exp(log_prob - old_log_prob)
    return -torch.min(ratio * advantages, ratio.clamp(1.0 - clip, 1.0 + clip) * advantages).mean()


def value_loss(values: torch.Tensor, old_values: torch.Tensor, returns: torch.Tensor,
               clip: float | None) -> torch.Tensor:
    """E[(V(s) - R)^2], optionally the pessimistic clipped form around the rollout's values."""
    loss = (values - returns).pow(2)
    if clip is not None:
        clipped = old_values + (values - old_values).clamp(-clip, clip)
        loss = torch.max(loss, (clipped - returns).pow(2))
    return loss.mean()


def entropy_bonus(entropy: torch.Tensor) -> torch.Tensor:
    """E[H(pi(.|s))] (subtracted from the loss with weight c2)."""
    return entropy.mean()
