"""Critic ensembles and their backups: SAC's clipped double Q, REDQ's random subset, E-SAC's bootstrapped
ensemble, TQC's truncated quantiles.

Every critic set is one ``QEnsemble`` (n MLPs evaluated as batched matrix products) with a ``Backup`` that
says how its outputs become the TD target's value of s', its loss, and the Q the actor maximises (which is
also the Q of PRPD's alpha, eq. 7).
- SAC (Haarnoja et al. 2018, "Soft Actor-Critic Algorithms and Applications"): 2 critics, min for the target
  and the actor.
- REDQ (Chen et al. 2021, "Randomized Ensembled Double Q-Learning: Learning Fast Without a Model"): N = 10
  critics, the target's min over a random subset of M = 2, the actor on the mean of all N.
- E-SAC: the paper cites an ensemble SAC ("RL_ensemble_auxiliary") whose reference is not in its
  bibliography. Implemented here: N = 5 critics, each trained on its own Bernoulli bootstrap mask of the
  batch (as SUNRISE, Lee et al. 2021, and bootstrapped DQN, Osband et al. 2016, do), a lower-confidence-bound
  target mean - std over the ensemble (SAC's min of two is that bound for a pair), the actor on the mean.
- TQC (Kuznetsov et al. 2020, "Controlling Overestimation Bias with Truncated Mixture of Continuous
  Distributional Quantile Critics"): N = 5 critics of 25 quantiles each; the target pools the N x 25 target
  quantiles, drops the d = 2 largest per critic, and every critic fits the rest by the quantile Huber loss;
  the actor on the mean of all quantiles.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import torch
from torch import nn

from prpd_core.rl.networks import ACTIVATIONS


class QEnsemble(nn.Module):
    """n critics Q_i(s_norm, a) -> ``outputs`` values each; ``forward`` gives (n, ..., outputs) or, for one
    output, (n, ...)."""

    def __init__(self, num_obs: int, num_actions: int, hidden: tuple[int, ...], activation: str, n: int,
                 outputs: int = 1) -> None:
        super().__init__()
        self.n, self.outputs = n, outputs
        sizes = [num_obs + num_actions, *hidden, outputs]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for i in range(len(sizes) - 1):
            w = torch.empty(n, sizes[i], sizes[i + 1])
            for k in range(n):  # as networks.mlp: orthogonal, gain sqrt(2) inside, 1 at the output
                nn.init.orthogonal_(w[k].T, 1.0 if i == len(sizes) - 2 else math.sqrt(2.0))
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(torch.zeros(n, 1, sizes[i + 1])))
        self.act = ACTIVATIONS[activation]()

    def forward(self, obs_norm: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        x = torch.cat([obs_norm, actions], dim=-1)
        lead = x.shape[:-1]
        x = x.reshape(1, -1, x.shape[-1]).expand(self.n, -1, -1)
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.baddbmm(b, x, w)
            if i < len(self.weights) - 1:
                x = self.act(x)
        x = x.reshape(self.n, *lead, self.outputs)
        return x.squeeze(-1) if self.outputs == 1 else x


class Backup(ABC):
    """How a critic set is trained and read; ``next_value`` returns (B,) values or (B, K) target atoms."""

    outputs = 1

    @abstractmethod
    def next_value(self, q_next: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """The target critics' outputs at (s', a'), (n, B[, M]), as the backup's value of s'."""

    def loss(self, q: torch.Tensor, target: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """Mean squared TD error of every critic (summed over critics, as SAC's two losses are)."""
        return (q - target).pow(2).mean(-1).sum()

    def actor_value(self, q: torch.Tensor) -> torch.Tensor:
        return q.mean(0)


class TwinMin(Backup):
    """SAC: min over the critics for the target and the actor."""

    def next_value(self, q_next: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        return q_next.min(0).values

    def actor_value(self, q: torch.Tensor) -> torch.Tensor:
        return q.min(0).values


class RandomSubsetMin(Backup):
    """REDQ: the target's min over ``subset`` critics drawn anew for every update; actor on the mean."""

    def __init__(self, subset: int) -> None:
        self.subset = subset

    def next_value(self, q_next: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        pick = torch.randperm(q_next.shape[0], generator=generator)[: self.subset]
        return q_next[pick].min(0).values


class BootstrapLCB(Backup):
    """E-SAC: per-critic Bernoulli(``mask``) bootstrap of the batch, target mean - std, actor on the mean."""

    def __init__(self, mask: float) -> None:
        self.mask = mask

    def next_value(self, q_next: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        return q_next.mean(0) - q_next.std(0)

    def loss(self, q: torch.Tensor, target: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        keep = (torch.rand(q.shape, generator=generator) < self.mask).float()
        return ((q - target).pow(2) * keep).sum(-1).div(keep.sum(-1).clamp(min=1.0)).sum()


class TruncatedQuantiles(Backup):
    """TQC: pooled target quantiles minus the ``drop`` x n largest; quantile Huber loss (kappa = 1)."""

    def __init__(self, quantiles: int, drop: int) -> None:
        self.outputs, self.drop = quantiles, drop

    def next_value(self, q_next: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        n, batch, m = q_next.shape
        pooled = q_next.permute(1, 0, 2).reshape(batch, n * m).sort(-1).values
        return pooled[:, : n * (m - self.drop)]

    def loss(self, q: torch.Tensor, target: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        return quantile_huber_loss(q, target)

    def actor_value(self, q: torch.Tensor) -> torch.Tensor:
        return q.mean((0, -1))


def quantile_huber_loss(q: torch.Tensor, atoms: torch.Tensor) -> torch.Tensor:
    """Quantile Huber loss (kappa = 1) of critics' quantiles q (n, B, M) at midpoints tau_j = (j + 0.5) / M
    against target atoms (B, K) sorted ascending along K (as ``TruncatedQuantiles.next_value`` gives them):
    mean over B, M and K of |tau_j - 1{u < 0}| huber(u), u = atom - q_j; summed over critics.

    Exact, without the (n, B, M, K) pairwise tensor: for each quantile q_j the sorted atoms fall into four
    runs (u < -1, -1 <= u < 0, 0 <= u <= 1, u > 1), found by binary search, on each of which the summed
    loss is a polynomial in q_j of the run's count, sum and sum of squares (prefix sums, in float64 so that
    the squares do not cancel). Values and gradients match the pairwise form (tests/rl/test_offpolicy_losses.py)
    at a fraction of its cost (docs/decisions.md, "TQC's quantile Huber loss").
    """
    n, batch, m = q.shape
    k = atoms.shape[-1]
    a = atoms.detach().to(torch.float64).contiguous()
    if bool((a[:, 1:] < a[:, :-1]).any()):
        raise ValueError("quantile_huber_loss: the target atoms must be sorted along their last dimension")
    zero = a.new_zeros(batch, 1)
    s1 = torch.cat([zero, a.cumsum(-1)], -1)  # s1[:, i]: the sum of the i smallest atoms
    s2 = torch.cat([zero, (a * a).cumsum(-1)], -1)
    x = q.to(torch.float64).permute(1, 0, 2).reshape(batch, n * m)  # (B, n M), critic-major
    tau = ((torch.arange(m, dtype=torch.float64) + 0.5) / m).repeat(n)

    def below(cut: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The count, sum and sum of squares of the atoms before each cut (an index into the sorted atoms)."""
        return cut.to(torch.float64), s1.gather(1, cut), s2.gather(1, cut)

    (c1, p1, r1), (c2, p2, r2), (c3, p3, r3) = (below(torch.searchsorted(a, x - 1.0)),
                                                below(torch.searchsorted(a, x)),
                                                below(torch.searchsorted(a, x + 1.0, right=True)))
    # atoms under q (weight 1 - tau): linear part u < -1 (the first c1), quadratic part -1 <= u < 0 (c1..c2)
    under = c1 * (x - 0.5) - p1 + 0.5 * ((r2 - r1) - 2.0 * x * (p2 - p1) + x * x * (c2 - c1))
    # atoms at or over q (weight tau): quadratic part 0 <= u <= 1 (c2..c3), linear part u > 1 (c3..k)
    over = 0.5 * ((r3 - r2) - 2.0 * x * (p3 - p2) + x * x * (c3 - c2)) + (s1[:, -1:] - p3) - (k - c3) * (x + 0.5)
    total = ((1.0 - tau) * under + tau * over).sum()
    return (total / (batch * m * k)).to(q.dtype)


def make_backup(algo: str, redq_subset: int, esac_mask: float, tqc_quantiles: int, tqc_drop: int) -> Backup:
    """The backup of an off-policy learner (IQL reads its twin critics as SAC does)."""
    if algo in ("sac", "iql"):
        return TwinMin()
    if algo == "redq":
        return RandomSubsetMin(redq_subset)
    if algo == "esac":
        return BootstrapLCB(esac_mask)
    if algo == "tqc":
        return TruncatedQuantiles(tqc_quantiles, tqc_drop)
    raise ValueError(f"no off-policy critic for algo {algo!r}")
