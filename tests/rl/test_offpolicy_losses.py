"""The off-policy learners' pieces on tiny batches: squashed log-density, critic ensembles and backups,
quantile Huber and expectile losses, SAC / IQL losses against hand computation, the replay buffer."""

from __future__ import annotations

import math

import pytest
import torch
from torch.distributions import Normal

from prpd_core.rl.offpolicy import build_actor, build_learner
from prpd_core.rl.offpolicy.actor import atanh, tanh_log_prob
from prpd_core.rl.offpolicy.critics import (
    BootstrapLCB,
    QEnsemble,
    RandomSubsetMin,
    TruncatedQuantiles,
    TwinMin,
    quantile_huber_loss,
)
from prpd_core.rl.offpolicy.iql import expectile_loss
from prpd_core.rl.offpolicy.replay import ReplayBuffer
from prpd_core.rl.storage import RolloutStorage
from tests.rl.conftest import toy_config


def _learner(algo: str, **off):
    cfg = toy_config(policy={"algo": algo, "hidden": [8]}, ppo={"gamma": 0.0},
                     offpolicy={"critic_hidden": [8], "tqc_quantiles": 3, "tqc_drop": 1, **off})
    actor = build_actor(cfg, 3, 2)
    return build_learner(cfg, actor)


def _batch(n: int = 5) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(1)
    return {"obs": torch.randn(n, 3, generator=g), "actions": torch.rand(n, 2, generator=g) * 1.8 - 0.9,
            "rewards": torch.randn(n, generator=g), "next_obs": torch.randn(n, 3, generator=g),
            "not_terminal": torch.ones(n)}


def test_tanh_log_prob_is_the_change_of_variables() -> None:
    dist = Normal(torch.tensor([[0.3, -1.0]]), torch.tensor([[0.5, 2.0]]))
    raw = torch.tensor([[0.7, -2.5]])
    by_hand = (dist.log_prob(raw) - torch.log(1 - torch.tanh(raw) ** 2)).sum(-1)
    assert torch.allclose(tanh_log_prob(dist, raw), by_hand, atol=1e-5)
    # a density: it integrates to 1 over (-1, 1) in 1-D
    a = torch.linspace(-1 + 1e-6, 1 - 1e-6, 200_001)[:, None]
    one = Normal(torch.tensor([[0.4]]), torch.tensor([[0.8]]))
    density = tanh_log_prob(one, atanh(a)).exp()
    assert float(torch.trapezoid(density, a[:, 0])) == pytest.approx(1.0, abs=2e-3)


def test_ensemble_members_are_separate_mlps() -> None:
    torch.manual_seed(0)
    q = QEnsemble(3, 2, (4,), "relu", n=3)
    obs, act = torch.randn(5, 3), torch.randn(5, 2)
    out = q(obs, act)
    assert out.shape == (3, 5)
    x = torch.cat([obs, act], -1)
    for k in range(3):
        h = torch.relu(x @ q.weights[0][k] + q.biases[0][k])
        assert torch.allclose(out[k], (h @ q.weights[1][k] + q.biases[1][k]).squeeze(-1), atol=1e-6)
    assert not torch.allclose(out[0], out[1])
    assert q(obs[None].expand(4, -1, -1), act[None].expand(4, -1, -1)).shape == (3, 4, 5)  # leading dims


def test_backups_on_hand_values() -> None:
    g = torch.Generator().manual_seed(0)
    q_next = torch.tensor([[1.0, 5.0], [3.0, 2.0], [2.0, 4.0]])  # 3 critics, 2 states
    assert TwinMin().next_value(q_next, g).tolist() == [1.0, 2.0]
    assert RandomSubsetMin(3).next_value(q_next, g).tolist() == [1.0, 2.0]
    single = RandomSubsetMin(1).next_value(q_next, g)
    assert any(single.tolist() == row.tolist() for row in q_next)  # one whole critic, not a per-state pick
    lcb = BootstrapLCB(0.5).next_value(q_next, g)
    assert lcb.tolist() == pytest.approx([2.0 - 1.0, 11 / 3 - math.sqrt(7 / 3)])
    target = torch.tensor([0.0, 1.0])
    assert float(BootstrapLCB(1.0).loss(q_next, target, g)) == pytest.approx(float(TwinMin().loss(q_next, target, g)))
    assert float(TwinMin().loss(q_next, target, g)) == pytest.approx((1 + 16) / 2 + (9 + 1) / 2 + (4 + 9) / 2)


def test_truncated_quantiles_drop_the_largest_per_critic() -> None:
    q_next = torch.tensor([[[1.0, 7.0, 3.0]], [[9.0, 2.0, 5.0]]])  # 2 critics, 1 state, 3 quantiles
    atoms = TruncatedQuantiles(3, drop=1).next_value(q_next, torch.Generator())
    assert atoms.tolist() == [[1.0, 2.0, 3.0, 5.0]]  # pooled, sorted, the 2 x 1 largest dropped


def test_quantile_huber_loss_by_hand() -> None:
    q = torch.zeros(1, 1, 2)  # quantiles at tau = 0.25, 0.75
    assert float(quantile_huber_loss(q, torch.tensor([[1.0]]))) == pytest.approx((0.25 + 0.75) * 0.5 / 2)
    assert float(quantile_huber_loss(q, torch.tensor([[-3.0]]))) == pytest.approx((0.75 + 0.25) * 2.5 / 2)
    # the minimiser of the loss over one quantile is that quantile of the atoms
    atoms = torch.arange(100.0)[None]
    grid = torch.linspace(0, 99, 991)
    losses = [float(quantile_huber_loss(torch.full((1, 1, 1), float(v)), atoms)) for v in grid]
    assert float(grid[int(torch.tensor(losses).argmin())]) == pytest.approx(49.5, abs=1.0)


def _pairwise_quantile_huber(q: torch.Tensor, atoms: torch.Tensor) -> torch.Tensor:
    """The loss as its definition reads, over the (n, B, M, K) pairs."""
    m = q.shape[-1]
    tau = ((torch.arange(m, dtype=q.dtype) + 0.5) / m)[None, None, :, None]
    u = atoms[None, :, None, :] - q[..., None]
    huber = torch.where(u.abs() <= 1.0, 0.5 * u * u, u.abs() - 0.5)
    return ((tau - (u < 0).to(q.dtype)).abs() * huber).mean((1, 2, 3)).sum()


@pytest.mark.parametrize("scale", [0.2, 3.0, 40.0])
def test_quantile_huber_loss_matches_the_pairwise_form(scale: float) -> None:
    g = torch.Generator().manual_seed(int(scale * 10))
    q = (scale * torch.randn(3, 16, 5, generator=g)).requires_grad_()
    atoms = scale * torch.randn(16, 12, generator=g) + 0.5
    atoms[0, :4] = q.detach()[0, 0, 0]  # ties with a quantile
    atoms[1, :3] = q.detach()[1, 1, 2] + torch.tensor([-1.0, 1.0, 0.0])  # atoms on the quadratic part's edges
    atoms = atoms.sort(-1).values
    fast_loss, slow_loss = quantile_huber_loss(q, atoms), _pairwise_quantile_huber(q, atoms)
    fast, = torch.autograd.grad(fast_loss, q)
    slow, = torch.autograd.grad(slow_loss, q)
    assert float(fast_loss.detach()) == pytest.approx(float(slow_loss.detach()), rel=1e-5)
    assert torch.allclose(fast, slow, atol=1e-6)


def test_quantile_huber_loss_refuses_unsorted_atoms() -> None:
    with pytest.raises(ValueError, match="sorted"):
        quantile_huber_loss(torch.zeros(1, 1, 2), torch.tensor([[1.0, 0.0]]))


def test_expectile_loss_by_hand() -> None:
    assert float(expectile_loss(torch.tensor([1.0, -1.0]), 0.7)) == pytest.approx((0.7 + 0.3) / 2)
    assert float(expectile_loss(torch.tensor([2.0]), 0.9)) == pytest.approx(0.9 * 4)


@pytest.mark.parametrize("algo", ["sac", "esac", "redq", "tqc"])
def test_sac_family_critic_loss_at_gamma_zero_is_the_reward_regression(algo: str) -> None:
    learner = _learner(algo, esac_mask=1.0)
    b = learner._normalised(_batch())
    loss = float(learner.critic_loss(b, temperature=0.3).detach())
    with torch.no_grad():
        q = learner.critic(b["obs_norm"], b["actions"])
    if algo == "tqc":  # every quantile against the one atom r
        expected = float(quantile_huber_loss(q, b["rewards"][:, None]))
    else:
        expected = float((q - b["rewards"]).pow(2).mean(-1).sum())
    assert loss == pytest.approx(expected, rel=1e-5)


def test_sac_critic_target_by_hand() -> None:
    learner = _learner("sac")
    learner.gamma = 0.9
    b = learner._normalised(_batch())
    b["not_terminal"] = torch.tensor([1.0, 0.0, 1.0, 1.0, 0.0])
    torch.manual_seed(3)
    loss = float(learner.critic_loss(b, temperature=0.3).detach())
    torch.manual_seed(3)
    next_pi = learner.ac.distribution(b["next_obs_norm"])
    raw = next_pi.sample()
    v = learner.critic_target(b["next_obs_norm"], torch.tanh(raw)).min(0).values - 0.3 * tanh_log_prob(next_pi, raw)
    target = b["rewards"] + 0.9 * b["not_terminal"] * v
    expected = (learner.critic(b["obs_norm"], b["actions"]) - target).pow(2).mean(-1).sum()
    assert loss == pytest.approx(float(expected.detach()), rel=1e-5)


def test_iql_losses_by_hand() -> None:
    learner = _learner("iql", iql_expectile=0.8, iql_beta=2.0)
    learner.gamma = 0.9
    b = learner._normalised(_batch())
    terms = learner.losses(b)
    with torch.no_grad():
        q_t = learner.critic_target(b["obs_norm"], b["actions"]).min(0).values
        v = learner.value(b["obs_norm"]).squeeze(-1)
        diff = q_t - v
        v_loss = (torch.where(diff < 0, 0.2, 0.8) * diff**2).mean()
        target = b["rewards"] + 0.9 * learner.value(b["next_obs_norm"]).squeeze(-1)
        q_loss = (learner.critic(b["obs_norm"], b["actions"]) - target).pow(2).mean(-1).sum()
        pi = learner.ac.distribution(b["obs_norm"])
        logp = (pi.log_prob(torch.atanh(b["actions"])) - torch.log(1 - b["actions"] ** 2)).sum(-1)
        actor = -(torch.exp(2.0 * diff).clamp(max=100.0) * logp).mean()
    assert float(terms["value"].detach()) == pytest.approx(float(v_loss), rel=1e-5)
    assert float(terms["q"].detach()) == pytest.approx(float(q_loss), rel=1e-5)
    assert float(terms["actor"].detach()) == pytest.approx(float(actor), rel=1e-4)


def test_sac_actor_step_raises_its_own_q() -> None:
    """Many actor steps at temperature ~0 on a fixed batch: the actor moves towards higher critic Q."""
    learner = _learner("sac", init_temperature=1e-6, actor_lr=1e-2, critic_lr=1e-12)
    b = learner._normalised(_batch(64))
    def q_of_mean() -> float:
        with torch.no_grad():
            return float(learner.critic_q(b["obs_norm"], learner.ac.mean_action(b["obs_norm"])).mean())
    before = q_of_mean()
    for _ in range(50):
        learner._step(b)
    assert q_of_mean() > before


@pytest.mark.parametrize(("per_action", "rises"), [(-1.0, False), (3.0, True)])
def test_temperature_is_tuned_towards_the_configured_entropy(per_action: float, rises: bool) -> None:
    """The toy's actor (std 0.5) starts near tanh(N(0, 0.5))'s entropy, about 0.5 per action: a target below it
    lowers the temperature (the SAC paper's -1 per action), one above it raises it."""
    learner = _learner("sac", target_entropy_per_action=per_action, temperature_lr=1e-2)
    assert learner.target_entropy == per_action * 2
    b = learner._normalised(_batch(64))
    start = float(learner.temperature.log_value.detach().exp())
    for _ in range(10):
        learner._step(b)
    assert (float(learner.temperature.log_value.detach().exp()) > start) == rises


def test_replay_ring_order_flush_and_weighting() -> None:
    buf = ReplayBuffer(6, 1, 1, old_weight=0.25)
    def add(values: list[float]) -> None:
        t = torch.tensor(values)[:, None]
        buf.add({"obs": t, "actions": t, "rewards": t[:, 0], "next_obs": t, "not_terminal": t[:, 0]})
    add([0, 1, 2, 3])
    add([4, 5, 6])  # overwrites the oldest
    assert sorted(buf.data["obs"][:, 0].tolist()) == [1, 2, 3, 4, 5, 6] and buf.size == 6
    buf.new_stage()
    add([7, 8])  # current rung: 7, 8; earlier: 3, 4, 5, 6
    g = torch.Generator().manual_seed(0)
    drawn = buf.sample(40_000, g)["obs"][:, 0]
    p_cur = 2 / (2 + 0.25 * 4)
    assert float((drawn >= 7).float().mean()) == pytest.approx(p_cur, abs=0.01)
    assert set(drawn.tolist()) == {3.0, 4.0, 5.0, 6.0, 7.0, 8.0}
    flush = ReplayBuffer(6, 1, 1, old_weight=0.0)
    flush.add({k: v[:3] for k, v in buf.data.items()})
    flush.new_stage()
    assert flush.size == 0


def test_gradient_steps_run_on_the_update_threads_and_acting_keeps_its_own(monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = toy_config(policy={"algo": "sac", "hidden": [8]},
                     offpolicy={"critic_hidden": [8], "update_threads": 2, "batch_size": 4})
    learner = build_learner(cfg, build_actor(cfg, 3, 2))
    threads_in_step: list[int] = []
    monkeypatch.setattr(learner, "_step", lambda b: threads_in_step.append(torch.get_num_threads()) or {"q": 0.0})
    storage = RolloutStorage(4, 2, 3, 2)
    for _ in range(4):
        storage.add(torch.randn(2, 3), torch.zeros(2, 2), torch.zeros(2), torch.zeros(2), torch.zeros(2, 2),
                    torch.ones(2, 2), torch.ones(2), torch.zeros(2, dtype=torch.bool), torch.zeros(2, dtype=torch.bool))
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        learner.update(storage)
        assert threads_in_step and set(threads_in_step) == {2} and torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)
    assert _learner("sac").update_threads == 1  # 0: the cores the run holds, the toy's one
