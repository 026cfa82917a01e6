"""SAC and its critic variants (E-SAC, REDQ, TQC; ``critics.py``) with PRPD's transfer in the actor loss.

One step on a replay batch (Haarnoja et al. 2018):
- critics: the backup's loss against r + gamma * not_terminal * (V'(s', a') - temperature log pi(a'|s')),
  a' ~ pi(s'), V' the backup's value (or atoms) of the target critics;
- actor: E[temperature log pi(a|s) - Q(s, a)] + c3 KL(pi || (1 - alpha) pi_k + alpha pi_prev), a ~ pi(s)
  reparameterised, Q the backup's actor value;
- temperature: towards the target entropy, ``target_entropy_per_action`` x num_actions (SAC's: -1 x);
- target critics: Polyak averaging with ``tau``.
"""

from __future__ import annotations

import copy
from typing import Any

import torch

from prpd_core.rl.config import OffPolicySection, TransferSection
from prpd_core.rl.offpolicy.actor import SquashedGaussianActor, tanh_log_prob
from prpd_core.rl.offpolicy.critics import Backup, QEnsemble
from prpd_core.rl.offpolicy.learner import Batch, OffPolicyLearner, Temperature, soft_update


class SACLearner(OffPolicyLearner):
    """A squashed-Gaussian actor, a ``QEnsemble`` read through ``backup``, its target, a tuned temperature."""

    def __init__(self, actor: SquashedGaussianActor, critic: QEnsemble, backup: Backup, off: OffPolicySection,
                 transfer: TransferSection, gamma: float, num_steps: int, seed: int = 0,
                 update_threads: int = 1) -> None:
        super().__init__(actor, off, transfer, gamma, num_steps, seed, update_threads)
        self.critic, self.backup = critic, backup
        self.critic_target = copy.deepcopy(critic).requires_grad_(False)
        self.critic_optimizer = torch.optim.Adam(critic.parameters(), lr=off.critic_lr)
        self.temperature = Temperature(off.init_temperature)
        self.temperature_optimizer = torch.optim.Adam(self.temperature.parameters(), lr=off.temperature_lr)
        self.target_entropy = off.target_entropy_per_action * actor.num_actions

    def critic_q(self, obs_norm: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return self.backup.actor_value(self.critic(obs_norm, actions))

    def critic_loss(self, b: Batch, temperature: float) -> torch.Tensor:
        """The backup's TD loss of the critics on a normalised batch."""
        with torch.no_grad():
            next_pi = self.ac.distribution(b["next_obs_norm"])
            raw = next_pi.sample()
            value = self.backup.next_value(self.critic_target(b["next_obs_norm"], torch.tanh(raw)), self.generator)
            soft, reward, cont = temperature * tanh_log_prob(next_pi, raw), b["rewards"], b["not_terminal"]
            if value.dim() == 2:  # TQC's atoms (B, K)
                soft, reward, cont = soft[:, None], reward[:, None], cont[:, None]
            target = reward + self.gamma * cont * (value - soft)
        return self.backup.loss(self.critic(b["obs_norm"], b["actions"]), target, self.generator)

    def _step(self, b: Batch) -> dict[str, float]:
        temperature = float(self.temperature.log_value.detach().exp())
        critic_loss = self.critic_loss(b, temperature)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_optimizer.step()

        pi = self.ac.distribution(b["obs_norm"])
        raw = pi.rsample()
        log_prob = tanh_log_prob(pi, raw)
        self.critic.requires_grad_(False)  # the actor's gradient passes through the critics, not into them
        q = self.critic_q(b["obs_norm"], torch.tanh(raw))
        self.critic.requires_grad_(True)
        alpha, kl = self.transfer_terms(b["obs"], b["obs_norm"], pi)
        actor_loss = (temperature * log_prob - q).mean() + self.transfer.c3 * kl
        self.actor_optimizer.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_optimizer.step()

        temperature_loss = -(self.temperature.log_value * (log_prob.detach() + self.target_entropy)).mean()
        self.temperature_optimizer.zero_grad(set_to_none=True)
        temperature_loss.backward()
        self.temperature_optimizer.step()
        soft_update(self.critic_target, self.critic, self.off.tau)
        out = {"q": critic_loss, "actor": actor_loss, "kl_mixture": kl, "entropy": -log_prob.mean()}
        return {**{k: float(v.detach()) for k, v in out.items()}, "alpha": alpha, "temperature": temperature}

    def networks(self) -> dict[str, Any]:
        return {"critic": self.critic, "critic_target": self.critic_target,
                "critic_optimizer": self.critic_optimizer, "temperature_optimizer": self.temperature_optimizer,
                "temperature": self.temperature}

