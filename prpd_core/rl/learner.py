"""The PRPD learner: acts, and updates policy, value and Q from a rollout (paper eq. 10).

``update`` is the one place where the loss terms are summed:
    L = L_PPO (eq. 3) + c3 * KL(pi || (1 - alpha) pi_k + alpha pi_prev) (eq. 8) + c4 * L_Q (eq. 9),
with alpha from eq. 7 (or a constant). Without a previous policy (the first resolution, or
fixed-resolution PPO) the KL term is absent; Q is trained at every resolution so that it is ready
when the first shift comes.
"""

from __future__ import annotations

import copy

import torch
from torch.distributions import Normal, kl_divergence

from prpd_core.rl.config import PPOSection, TransferSection
from prpd_core.rl.networks import ActorCritic, Hidden, QNetwork
from prpd_core.rl.ppo_loss import entropy_bonus, surrogate_loss, value_loss
from prpd_core.rl.storage import Batch, RolloutStorage
from prpd_core.rl.transfer import estimate_alpha, kl_to_mixture, q_td_loss


class Learner:
    """PPO + conservative policy transfer over one actor-critic, one Q network and a frozen pi_prev."""

    def __init__(self, actor_critic: ActorCritic, q_net: QNetwork, ppo: PPOSection,
                 transfer: TransferSection, seed: int = 0) -> None:
        self.ac, self.q_net, self.ppo, self.transfer = actor_critic, q_net, ppo, transfer
        self.prev: ActorCritic | None = None
        self.learning_rate = ppo.learning_rate
        params = list(actor_critic.parameters()) + list(q_net.parameters())
        self.optimizer = torch.optim.Adam(params, lr=self.learning_rate)
        self.generator = torch.Generator().manual_seed(seed)

    # -- checkpoints -------------------------------------------------------------------------------
    def state_tensors(self) -> dict:
        """The checkpoint's learner part: Q and the optimiser."""
        return {"q_net": self.q_net.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_tensors(self, payload: dict) -> None:
        self.q_net.load_state_dict(payload["q_net"])
        self.optimizer.load_state_dict(payload["optimizer"])

    def replay_state(self) -> dict | None:
        """PPO keeps no replay."""
        return None

    def load_replay_state(self, state: dict) -> None:
        raise RuntimeError("PPO has no replay to load")

    # -- transfer ---------------------------------------------------------------------------------
    def freeze_previous_policy(self) -> None:
        """At a resolution shift: keep training the same networks, and freeze a copy as pi_prev."""
        self.prev = copy.deepcopy(self.ac).requires_grad_(False).eval()

    @torch.no_grad()
    def previous_policy_on(self, storage: RolloutStorage, hidden: Hidden) -> Hidden:
        """Fill ``storage.prev_mu/prev_sigma`` with pi_prev on the rollout; returns pi_prev's final state."""
        if self.prev is None:
            return None
        feat, hidden = self.prev.features_seq(storage.obs, hidden, storage.dones)
        dist = self.prev.distribution(feat)
        storage.prev_mu, storage.prev_sigma = dist.loc, dist.scale
        return hidden

    # -- acting -----------------------------------------------------------------------------------
    @torch.no_grad()
    def act(self, obs: torch.Tensor, hidden: Hidden) -> tuple[torch.Tensor, ...]:
        """Sample raw actions; returns (actions, log_prob, value, mu, sigma, next_hidden)."""
        feat, hidden = self.ac.features(obs, hidden)
        dist = self.ac.distribution(feat)
        actions = dist.sample()
        return actions, dist.log_prob(actions).sum(-1), self.ac.value(feat), dist.loc, dist.scale, hidden

    @torch.no_grad()
    def evaluate(self, obs: torch.Tensor, hidden: Hidden) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(V, mu, sigma) at ``obs`` from state ``hidden``, without advancing any state."""
        feat, _ = self.ac.features(obs, hidden)
        dist = self.ac.distribution(feat)
        return self.ac.value(feat), dist.loc, dist.scale

    @torch.no_grad()
    def evaluate_last(self, storage: RolloutStorage, obs: torch.Tensor, hidden: Hidden) -> torch.Tensor:
        """Record pi at the observation after the rollout (for the Q target); returns V of it."""
        feat, _ = self.ac.features(obs, hidden)
        dist = self.ac.distribution(feat)
        storage.last_obs, storage.last_mu, storage.last_sigma = obs, dist.loc, dist.scale
        return self.ac.value(feat)

    # -- updating ---------------------------------------------------------------------------------
    def _alpha(self, obs_norm: torch.Tensor, pi_k: Normal, pi_prev: Normal) -> float:
        if self.transfer.alpha == "opt":
            return float(estimate_alpha(self.q_net, obs_norm, pi_k, pi_prev, self.transfer.alpha0,
                                        self.transfer.q_samples))
        return float(self.transfer.alpha)

    def _losses(self, b: Batch) -> dict[str, torch.Tensor | float]:
        """Every loss term of one minibatch (flat (B, .) or sequences (T, B, .))."""
        ppo, tr = self.ppo, self.transfer
        if self.ac.is_recurrent:
            feat, _ = self.ac.features_seq(b.obs, b.hidden, b.dones)
        else:
            feat, _ = self.ac.features(b.obs, None)
        pi = self.ac.distribution(feat)
        values = self.ac.value(feat)
        log_prob = pi.log_prob(b.actions).sum(-1)
        adv = b.advantages
        if ppo.normalize_advantages:
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        out: dict[str, torch.Tensor | float] = {
            "surrogate": surrogate_loss(log_prob, b.old_log_prob, adv, ppo.clip),
            "value": value_loss(values, b.values, b.returns, ppo.clip if ppo.value_clip else None),
            "entropy": entropy_bonus(pi.entropy().sum(-1)),
        }
        obs_norm = self.ac.normalizer(b.obs)
        next_pi = Normal(b.next_mu, b.next_sigma)
        out["q"] = q_td_loss(self.q_net, obs_norm, b.actions, b.rewards, b.not_terminal,
                             self.ac.normalizer(b.next_obs), next_pi, ppo.gamma, tr.q_samples)
        if self.prev is not None and b.prev_mu is not None:
            pi_k = Normal(pi.loc.detach(), pi.scale.detach())
            pi_prev = Normal(b.prev_mu, b.prev_sigma)
            alpha = self._alpha(obs_norm, pi_k, pi_prev)
            out["alpha"] = alpha
            out["kl_mixture"] = kl_to_mixture(pi, pi_k, pi_prev, alpha, tr.kl_samples)
        else:
            out["alpha"], out["kl_mixture"] = 0.0, torch.zeros(())
        with torch.no_grad():
            out["approx_kl"] = kl_divergence(Normal(b.old_mu, b.old_sigma), pi).sum(-1).mean()
        # eq. 10: L = L_PPO + c3 * L_KL + c4 * L_Q, with L_PPO = surrogate + c1 * value - c2 * entropy
        out["total"] = (out["surrogate"] + ppo.value_coef * out["value"] - ppo.entropy_coef * out["entropy"]
                        + tr.c3 * out["kl_mixture"] + tr.c4 * out["q"])
        return out

    def _adapt_learning_rate(self, approx_kl: float) -> None:
        """rsl_rl's KL-adaptive step size: shrink when the policy moved too far, grow when too little."""
        if self.ppo.lr_schedule != "adaptive":
            return
        if approx_kl > 2.0 * self.ppo.desired_kl:
            self.learning_rate = max(1e-5, self.learning_rate / 1.5)
        elif approx_kl < 0.5 * self.ppo.desired_kl:
            self.learning_rate = min(1e-2, self.learning_rate * 1.5)
        for group in self.optimizer.param_groups:
            group["lr"] = self.learning_rate

    def update(self, storage: RolloutStorage) -> dict[str, float]:
        """num_epochs x num_mini_batches gradient steps; returns the mean of each term."""
        sums: dict[str, float] = {}
        count = 0
        params = [p for g in self.optimizer.param_groups for p in g["params"]]
        for _ in range(self.ppo.num_epochs):
            for batch in storage.minibatches(self.ppo.num_mini_batches, self.ac.is_recurrent, self.generator):
                terms = self._losses(batch)
                self._adapt_learning_rate(float(terms["approx_kl"]))
                self.optimizer.zero_grad(set_to_none=True)
                terms["total"].backward()
                norm = float(torch.nn.utils.clip_grad_norm_(params, self.ppo.max_grad_norm))
                self.optimizer.step()
                # the summed gradient's norm before the clip, and whether the clip cut it (c4 acts through it)
                terms["grad_norm"], terms["grad_clipped"] = norm, float(norm > self.ppo.max_grad_norm)
                for k, v in terms.items():
                    sums[k] = sums.get(k, 0.0) + float(v.detach() if isinstance(v, torch.Tensor) else v)
                count += 1
        out = {k: v / count for k, v in sums.items()}
        out["learning_rate"] = self.learning_rate
        out["action_std"] = float(self.ac.log_std.detach().exp().mean())
        return out
