"""c4 (the auxiliary Q loss's weight, eq. 10) reaches the actor only through the gradient-norm clip that actor,
critic and Q share: with the clip out of reach two c4 give the same policy updates, with it they part at once.
This is why loss_scale's c4 arms are not paired with their baseline at the first rung (docs/prpd.md, "Q")."""

from __future__ import annotations

from prpd_core.rl.metrics import read_metrics
from prpd_core.rl.runner import Runner
from tests.rl.conftest import toy_config


def _updates(tmp_path, name: str, c4: float, max_grad_norm: float) -> list[tuple[float, float, float]]:
    """(surrogate, grad_norm, grad_clipped) of each of two iterations."""
    cfg = toy_config(schedule={"max_iterations": 2}, transfer={"c4": c4},
                     ppo={"max_grad_norm": max_grad_norm})
    Runner(cfg, tmp_path / name).train()
    rows = read_metrics(tmp_path / name / "metrics.jsonl")
    return [(r["surrogate"], r["grad_norm"], r["grad_clipped"]) for r in rows]


def test_c4_moves_the_actor_only_through_the_shared_gradient_clip(tmp_path) -> None:
    free = [_updates(tmp_path, f"free{c4}", c4, 1e9) for c4 in (1.0, 0.25)]
    assert len(free[0]) == 2 and all(clipped == 0.0 for run in free for _, _, clipped in run)
    assert [s for s, _, _ in free[0]] == [s for s, _, _ in free[1]]  # the same actor updates ...
    assert free[0][0][1] > free[1][0][1]  # ... though the summed gradient (Q's part weighed by c4) differs
    clipped = [_updates(tmp_path, f"clip{c4}", c4, 1.0) for c4 in (1.0, 0.25)]
    assert 0.0 < clipped[0][0][2] <= 1.0
    assert [s for s, _, _ in clipped[0]] != [s for s, _, _ in clipped[1]]
