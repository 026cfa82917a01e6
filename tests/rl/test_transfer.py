"""The PRPD transfer maths: alpha (eq. 7), the KL to the mixture (eq. 8), the Q TD loss (eq. 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torch.distributions import Normal

from prpd_core.rl.transfer import estimate_alpha, kl_to_mixture, mixture_log_prob, q_td_loss


def _q_state_times_action(obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """Hand-checkable Q(s, a) = s_0 * a_0."""
    return obs[..., 0] * actions[..., 0]


def _point(mean: list[float]) -> Normal:
    """A (numerically) deterministic policy: samples equal the mean."""
    m = torch.tensor(mean).reshape(-1, 1)
    return Normal(m, torch.full_like(m, 1e-9))


def test_alpha_on_hand_computed_batch() -> None:
    obs = torch.tensor([[1.0], [2.0]])
    pi_k, pi_prev = _point([0.1, 0.3]), _point([0.5, 0.4])
    # per state: E_prev Q - E_k Q = 1 * (0.5 - 0.1) = 0.4 and 2 * (0.4 - 0.3) = 0.2; mean 0.3
    alpha = estimate_alpha(_q_state_times_action, obs, pi_k, pi_prev, alpha0=2.0, num_samples=3)
    assert float(alpha) == pytest.approx(0.6, abs=1e-6)
    # clipped to [0, 1] on both sides
    assert float(estimate_alpha(_q_state_times_action, obs, pi_k, pi_prev, alpha0=5.0)) == 1.0
    assert float(estimate_alpha(_q_state_times_action, obs, pi_prev, pi_k, alpha0=2.0)) == 0.0


def test_alpha_direction_follows_the_equation() -> None:
    """alpha grows when the previous policy's actions have the higher Q (eq. 7 as written)."""
    obs = torch.tensor([[1.0]])
    better_prev = estimate_alpha(_q_state_times_action, obs, _point([0.0]), _point([0.2]), alpha0=2.0)
    worse_prev = estimate_alpha(_q_state_times_action, obs, _point([0.2]), _point([0.0]), alpha0=2.0)
    assert float(better_prev) == pytest.approx(0.4, abs=1e-6)
    assert float(worse_prev) == 0.0


Gauss = tuple[float, float]


def _numerical_kl(p: Gauss, q: Gauss, r: Gauss, alpha: float) -> float:
    """KL(p || (1 - alpha) q + alpha r) by the trapezoidal rule on a fine grid."""
    x = np.linspace(-15.0, 15.0, 300_001)

    def pdf(m: float, s: float) -> np.ndarray:
        return np.exp(-0.5 * ((x - m) / s) ** 2) / (s * math.sqrt(2 * math.pi))

    pp = pdf(*p)
    mix = (1 - alpha) * pdf(*q) + alpha * pdf(*r)
    tiny = 1e-300
    integrand = np.where(pp > tiny, pp * (np.log(np.maximum(pp, tiny)) - np.log(np.maximum(mix, tiny))), 0)
    return float(np.trapezoid(integrand, x))


@pytest.mark.parametrize(
    ("p", "q", "r", "alpha"),
    [
        ((0.0, 1.0), (0.0, 1.0), (1.5, 0.7), 0.5),  # pi_k = pi, as in training
        ((0.3, 0.8), (0.3, 0.8), (-1.0, 1.2), 0.9),
        ((0.2, 0.5), (-0.4, 0.9), (1.0, 0.3), 0.3),  # general mixture
        ((0.0, 1.0), (0.0, 1.0), (2.0, 0.5), 1.0),  # alpha = 1: plain KL(pi || pi_prev)
    ],
)
def test_kl_to_mixture_matches_numerical_integration(p, q, r, alpha) -> None:
    torch.manual_seed(0)
    n = 400_000

    def dist(ms: tuple[float, float]) -> Normal:
        return Normal(torch.full((n, 1), ms[0]), torch.full((n, 1), ms[1]))

    estimate = float(kl_to_mixture(dist(p), dist(q), dist(r), alpha, num_samples=2))
    exact = _numerical_kl(p, q, r, alpha)
    assert exact > 0.01
    assert estimate == pytest.approx(exact, rel=0.02)


def test_kl_alpha_one_equals_closed_form() -> None:
    p = Normal(torch.tensor([[0.0]]), torch.tensor([[1.0]]))
    r = Normal(torch.tensor([[2.0]]), torch.tensor([[0.5]]))
    closed = float(torch.distributions.kl_divergence(p, r).sum())
    assert _numerical_kl((0.0, 1.0), (0.0, 1.0), (2.0, 0.5), 1.0) == pytest.approx(closed, rel=1e-4)


def test_kl_zero_alpha_and_stable_log_sum_exp() -> None:
    pi = Normal(torch.zeros(4, 2, requires_grad=True), torch.ones(4, 2))
    assert float(kl_to_mixture(pi, pi, pi, 0.0).detach()) == 0.0
    # components 60 std apart: a naive log(sum(exp)) underflows to -inf, log-sum-exp does not
    a = torch.tensor([[0.0]])
    far = Normal(torch.tensor([[60.0]]), torch.tensor([[1.0]]))
    near = Normal(torch.tensor([[0.0]]), torch.tensor([[1.0]]))
    lp = mixture_log_prob(torch.tensor([[[100.0]]]), near, far, 0.5)
    assert torch.isfinite(lp).all()
    assert float(mixture_log_prob(a[None], near, far, 0.5)) == pytest.approx(
        math.log(0.5) + float(near.log_prob(a).sum()), abs=1e-6)


def test_kl_gradient_pulls_towards_previous_policy() -> None:
    """A gradient step on the KL moves pi's mean towards pi_prev (targets held fixed)."""
    torch.manual_seed(0)
    mean = torch.zeros(256, 1, requires_grad=True)
    pi = Normal(mean, torch.ones(256, 1))
    pi_k = Normal(mean.detach(), torch.ones(256, 1))
    pi_prev = Normal(torch.full((256, 1), 1.0), torch.ones(256, 1))
    kl_to_mixture(pi, pi_k, pi_prev, 0.5, num_samples=8).backward()
    assert float(mean.grad.mean()) < 0  # descending the loss increases the mean towards 1


def test_q_td_loss_target() -> None:
    """Q = 0 everywhere: the loss is E[r^2]; with a terminal step the bootstrap is masked."""

    def zero_q(obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return obs[..., 0] * 0.0 + act[..., 0] * 0.0

    obs = torch.ones(3, 1)
    loss = q_td_loss(zero_q, obs, torch.zeros(3, 1), torch.tensor([1.0, 2.0, 0.0]), torch.ones(3), obs,
                     Normal(torch.zeros(3, 1), torch.ones(3, 1)), 0.99)
    assert float(loss) == pytest.approx((1 + 4 + 0) / 3)

    def const_q(obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return obs[..., 0] * 0.0 + 1.0

    # target = r + gamma * not_terminal * 1; Q = 1: residuals 1 - (0 + 0.5) and 1 - 0
    loss = q_td_loss(const_q, obs[:2], torch.zeros(2, 1), torch.zeros(2), torch.tensor([1.0, 0.0]), obs[:2],
                     Normal(torch.zeros(2, 1), torch.ones(2, 1)), 0.5)
    assert float(loss) == pytest.approx((0.25 + 1.0) / 2)
