"""What every off-policy learner shares: acting, the replay, the update loop, and PRPD's transfer terms.

The runner drives it as it drives the PPO learner (``act``, ``evaluate``, ``update``, ``freeze_previous_policy``).
``update`` moves the iteration's rollout into the replay and takes ``updates_per_step`` x ``num_steps``
gradient steps; a subclass's ``_step`` is one of them. At a shift the same actor and critics (and their
targets) keep training, a frozen copy of the actor becomes pi_prev, and from then on the actor loss gets
c3 KL(pi || (1 - alpha) pi_k + alpha pi_prev) (eq. 8), with alpha from eq. 7 on the learner's own critic.
"""

from __future__ import annotations

import copy
import math
from abc import ABC, abstractmethod
from typing import Any

import torch
from torch.distributions import Normal

from prpd_core.rl.config import OffPolicySection, TransferSection
from prpd_core.rl.networks import Hidden
from prpd_core.rl.offpolicy.actor import SquashedGaussianActor, tanh_log_prob
from prpd_core.rl.offpolicy.replay import ReplayBuffer
from prpd_core.rl.storage import RolloutStorage
from prpd_core.rl.transfer import estimate_alpha, kl_to_mixture

Batch = dict[str, torch.Tensor]


class OffPolicyLearner(ABC):
    """Actor, replay, pi_prev; subclasses add critics and their losses (``_step``, ``critic_q``)."""

    def __init__(self, actor: SquashedGaussianActor, off: OffPolicySection, transfer: TransferSection,
                 gamma: float, num_steps: int, seed: int = 0, update_threads: int = 1) -> None:
        self.ac, self.off, self.transfer, self.gamma = actor, off, transfer, gamma
        self.update_threads = update_threads
        self.updates = max(1, round(off.updates_per_step * num_steps))
        self.prev: SquashedGaussianActor | None = None
        self.replay = ReplayBuffer(off.buffer_size, actor.num_obs, actor.num_actions, off.replay_old_weight)
        self.generator = torch.Generator().manual_seed(seed)
        self.learning_rate = off.actor_lr
        self.actor_optimizer = torch.optim.Adam(actor.parameters(), lr=off.actor_lr)

    # -- acting (the PPO learner's signatures; values are not used off-policy) --------------------
    @torch.no_grad()
    def act(self, obs: torch.Tensor, hidden: Hidden) -> tuple[torch.Tensor, ...]:
        """Sample environment actions tanh(u); returns (actions, log_prob, 0, mu, sigma, None)."""
        dist = self.ac.distribution(self.ac.features(obs, hidden)[0])
        raw = dist.sample()
        zeros = torch.zeros(obs.shape[0])
        return torch.tanh(raw), tanh_log_prob(dist, raw), zeros, dist.loc, dist.scale, None

    @torch.no_grad()
    def evaluate(self, obs: torch.Tensor, hidden: Hidden) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        dist = self.ac.distribution(self.ac.features(obs, hidden)[0])
        return torch.zeros(obs.shape[0]), dist.loc, dist.scale

    # -- transfer ----------------------------------------------------------------------------------
    def freeze_previous_policy(self) -> None:
        """At a resolution shift: keep training actor and critics, freeze a copy of the actor as pi_prev,
        and start the replay's new rung."""
        self.prev = copy.deepcopy(self.ac).requires_grad_(False).eval()
        self.replay.new_stage()

    @abstractmethod
    def critic_q(self, obs_norm: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """The learner's own Q(s, a) estimate (the actor's objective), over any leading dimensions."""

    def transfer_terms(self, obs: torch.Tensor, obs_norm: torch.Tensor, pi: Normal) -> tuple[float, torch.Tensor]:
        """(alpha, KL to the mixture) on a batch of raw observations; (0, 0) before the first shift."""
        if self.prev is None:
            return 0.0, pi.loc.sum() * 0.0
        with torch.no_grad():
            pi_prev = self.prev.distribution(self.prev.features(obs, None)[0])
        pi_k = Normal(pi.loc.detach(), pi.scale.detach())
        tr = self.transfer
        if tr.alpha == "opt":
            alpha = float(estimate_alpha(self.critic_q, obs_norm, pi_k, pi_prev, tr.alpha0, tr.q_samples, torch.tanh))
        else:
            alpha = float(tr.alpha)
        return alpha, kl_to_mixture(pi, pi_k, pi_prev, alpha, tr.kl_samples)

    # -- updating ----------------------------------------------------------------------------------
    def _normalised(self, batch: Batch) -> Batch:
        return {**batch, "obs_norm": self.ac.normalizer(batch["obs"]),
                "next_obs_norm": self.ac.normalizer(batch["next_obs"])}

    @abstractmethod
    def _step(self, batch: Batch) -> dict[str, float]:
        """One gradient step of every network on a replay batch; returns its loss terms."""

    def update(self, storage: RolloutStorage) -> dict[str, float]:
        """Store the rollout, then ``updates`` gradient steps on ``update_threads`` torch threads (the
        simulator waits meanwhile); returns the mean of each term."""
        added = self.replay.add_rollout(storage)
        sums: dict[str, float] = {}
        acting_threads = torch.get_num_threads()
        torch.set_num_threads(self.update_threads)
        try:
            for _ in range(self.updates):
                batch = self._normalised(self.replay.sample(self.off.batch_size, self.generator))
                for k, v in self._step(batch).items():
                    sums[k] = sums.get(k, 0.0) + v
        finally:
            torch.set_num_threads(acting_threads)
        out = {k: v / self.updates for k, v in sums.items()}
        out.update(learning_rate=self.learning_rate, action_std=float(self.ac.log_std.detach().exp().mean()),
                   gradient_steps=self.updates, updates_per_sample=self.updates / added,
                   replay_size=self.replay.size)
        return out

    # -- checkpoints ---------------------------------------------------------------------------------
    @abstractmethod
    def networks(self) -> dict[str, Any]:
        """Every module and optimiser the checkpoint holds besides the actor, by name."""

    def state_tensors(self) -> dict[str, Any]:
        """The checkpoint's learner part (the replay goes to its own file: ``replay_state``)."""
        return {"learner": {k: v.state_dict() for k, v in self.networks().items()},
                "optimizer": self.actor_optimizer.state_dict()}

    def load_state_tensors(self, payload: dict[str, Any]) -> None:
        for k, v in self.networks().items():
            v.load_state_dict(payload["learner"][k])
        self.actor_optimizer.load_state_dict(payload["optimizer"])

    def replay_state(self) -> dict[str, Any]:
        """The replay's transitions and counters, saved beside the checkpoint (``replay.pt``)."""
        return self.replay.state()

    def load_replay_state(self, state: dict[str, Any]) -> None:
        self.replay.load_state(state)


def soft_update(target: torch.nn.Module, source: torch.nn.Module, tau: float) -> None:
    """Polyak averaging: target <- (1 - tau) target + tau source."""
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters(), strict=True):
            t.lerp_(s, tau)


class Temperature(torch.nn.Module):
    """SAC's entropy temperature, learnt as its log, starting at ``init``."""

    def __init__(self, init: float) -> None:
        super().__init__()
        self.log_value = torch.nn.Parameter(torch.tensor(math.log(init)))
