"""Implicit Q-learning (Kostrikov et al. 2022, "Offline Reinforcement Learning with Implicit Q-Learning"),
online, with PRPD's transfer in the actor loss.

IQL is an offline method; here it runs as in its paper's online fine-tuning (section 5.3): the same three
losses on a replay that the current stochastic policy keeps filling, from an empty replay instead of an offline
data set. One step on a replay batch:
- V: expectile regression (expectile ``iql_expectile``) of V(s) towards min_i Q'_i(s, a), Q' the target critics;
- Q: both critics towards r + gamma * not_terminal * V(s') (no action of pi at s', hence "implicit");
- actor: advantage-weighted regression, -E[exp(beta (Q'(s, a) - V(s))) log pi(a|s)] over the replay's actions
  (weights clipped at 100 as in the paper's code) + c3 KL(pi || (1 - alpha) pi_k + alpha pi_prev);
- target critics: Polyak averaging with ``tau``.
Eq. 7's alpha reads min_i Q_i, the critics' own estimate.
"""

from __future__ import annotations

import copy
from typing import Any

import torch

from prpd_core.rl.config import OffPolicySection, TransferSection
from prpd_core.rl.networks import mlp
from prpd_core.rl.offpolicy.actor import SquashedGaussianActor, atanh, tanh_log_prob
from prpd_core.rl.offpolicy.critics import QEnsemble
from prpd_core.rl.offpolicy.learner import Batch, OffPolicyLearner, soft_update

MAX_WEIGHT = 100.0


def expectile_loss(diff: torch.Tensor, expectile: float) -> torch.Tensor:
    """E[|expectile - 1{diff < 0}| diff^2], diff = target - prediction (IQL's L_2^tau)."""
    weight = torch.where(diff < 0, 1.0 - expectile, expectile)
    return (weight * diff.pow(2)).mean()


class IQLLearner(OffPolicyLearner):
    """Twin critics and their target, a state value V, a squashed-Gaussian actor trained by AWR."""

    def __init__(self, actor: SquashedGaussianActor, critic: QEnsemble, off: OffPolicySection,
                 transfer: TransferSection, gamma: float, num_steps: int, seed: int = 0,
                 update_threads: int = 1) -> None:
        super().__init__(actor, off, transfer, gamma, num_steps, seed, update_threads)
        self.critic = critic
        self.critic_target = copy.deepcopy(critic).requires_grad_(False)
        self.value = mlp([actor.num_obs, *off.critic_hidden, 1], actor.activation)
        self.critic_optimizer = torch.optim.Adam(critic.parameters(), lr=off.critic_lr)
        self.value_optimizer = torch.optim.Adam(self.value.parameters(), lr=off.critic_lr)

    def critic_q(self, obs_norm: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return self.critic(obs_norm, actions).min(0).values

    def losses(self, b: Batch) -> dict[str, torch.Tensor]:
        """The value, critic and advantage-weighted actor losses (without the transfer term)."""
        with torch.no_grad():
            q_target = self.critic_target(b["obs_norm"], b["actions"]).min(0).values
            next_v = self.value(b["next_obs_norm"]).squeeze(-1)
            td_target = b["rewards"] + self.gamma * b["not_terminal"] * next_v
        v = self.value(b["obs_norm"]).squeeze(-1)
        value_loss = expectile_loss(q_target - v, self.off.iql_expectile)
        critic_loss = (self.critic(b["obs_norm"], b["actions"]) - td_target).pow(2).mean(-1).sum()
        weight = torch.exp(self.off.iql_beta * (q_target - v.detach())).clamp(max=MAX_WEIGHT)
        pi = self.ac.distribution(b["obs_norm"])
        actor_loss = -(weight * tanh_log_prob(pi, atanh(b["actions"]))).mean()
        return {"value": value_loss, "q": critic_loss, "actor": actor_loss, "pi": pi}

    def _step(self, b: Batch) -> dict[str, float]:
        terms = self.losses(b)
        alpha, kl = self.transfer_terms(b["obs"], b["obs_norm"], terms["pi"])
        total_actor = terms["actor"] + self.transfer.c3 * kl
        for opt in (self.value_optimizer, self.critic_optimizer, self.actor_optimizer):
            opt.zero_grad(set_to_none=True)
        (terms["value"] + terms["q"] + total_actor).backward()  # the three losses share no parameters
        for opt in (self.value_optimizer, self.critic_optimizer, self.actor_optimizer):
            opt.step()
        soft_update(self.critic_target, self.critic, self.off.tau)
        out = {"value": terms["value"], "q": terms["q"], "actor": total_actor, "kl_mixture": kl}
        return {**{k: float(v.detach()) for k, v in out.items()}, "alpha": alpha}

    def networks(self) -> dict[str, Any]:
        return {"critic": self.critic, "critic_target": self.critic_target, "value": self.value,
                "critic_optimizer": self.critic_optimizer, "value_optimizer": self.value_optimizer}
