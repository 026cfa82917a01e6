"""Forking a run from another run's first-shift checkpoint: a variant that parts from its baseline only after
the baseline's first resolution shift trains those iterations once, in the baseline.

At a shift the trainer starts its training environments anew (seeded by the run's seed, stage and iteration),
and every deterministic evaluation draws its episodes from its own seed (``runner.evaluation_seed``); so a run
restored from the checkpoint written at a shift (``shift_checkpoint``) goes on exactly as the uninterrupted
run does. A config that differs from the checkpoint's only where nothing acts before the first shift
(``FORK_KEYS``, and a ladder with the same first and last rungs) is therefore, iteration for iteration, the
run it would have been from scratch on that code and CPU: the fork takes the source's iterations up to the
shift (their metrics rows, samples and training time), and its own scheduler at that shift
(``scheduler_at_fork``), and trains on from there.
"""

from __future__ import annotations

from pathlib import Path

from prpd_core.errors import PrpdError
from prpd_core.rl.scheduler import ResolutionScheduler, StageRecord

FORK_KEYS = ("transfer.alpha", "transfer.alpha0", "transfer.c3", "transfer.kl_samples")
"""Config keys a fork may change: the mixture rate (eq. 7's α or a constant, its α0) and the KL term (c3, its
samples), which act only once there is a previous policy. Everything else, c4 and the Q samples included, acts
from the first iteration; the ladder is checked on its own (``refused_keys``)."""
LADDER = "schedule.ladder"
ALLOWED = (f"a fork may change only {', '.join(FORK_KEYS)}, the ladder after its first rung (keeping its "
           "last, where the periodic evaluations run) and the budget, which act after the first shift")


def shift_checkpoint(run_dir: str | Path, stage: int) -> Path:
    """The checkpoint a run writes when its scheduler enters ``stage`` (1 at the first shift), and keeps."""
    return Path(run_dir) / f"shift{stage}.pt"


def shift_checkpoints(run_dir: str | Path) -> list[Path]:
    """Every shift checkpoint in ``run_dir``."""
    return sorted(Path(run_dir).glob("shift[0-9]*.pt"))


def refused_keys(differing: list[str], source: dict, target: dict) -> list[str]:
    """The keys of ``differing`` (dotted, budget keys left out) in which config dict ``target`` may not fork
    from config dict ``source``."""
    theirs, mine = source["schedule"]["ladder"], target["schedule"]["ladder"]
    same_ends = len(mine) > 1 and (theirs[0], theirs[-1]) == (mine[0], mine[-1])
    return [k for k in differing if k not in FORK_KEYS and not (k == LADDER and same_ends)]


def check_fork(path: Path, meta: dict, source: dict, target: dict, differing: list[str]) -> None:
    """PrpdError unless the checkpoint at ``path`` (its ``meta``, its config dict ``source``) can be forked into
    config dict ``target``, which differs from ``source`` in ``differing``."""
    if not meta.get("shift") or meta.get("scheduler", {}).get("stage") != 1:
        raise PrpdError(f"--fork: {path} was not written at a run's first shift; only that checkpoint "
                        "(shift1.pt) is continued exactly")
    if source["policy"]["algo"] != "ppo":
        raise PrpdError(f"--fork: {path} is an off-policy run's; its replay is kept beside its last checkpoint "
                        "only, so it cannot be forked")
    refused = refused_keys(differing, source, target)
    if refused:
        raise PrpdError(f"--fork: the config differs from the one {path} used in {', '.join(refused)}; {ALLOWED}")


def scheduler_at_fork(state: dict, ladder: list[float]) -> ResolutionScheduler:
    """The scheduler on ``ladder`` right after the first shift of the run whose scheduler ``state`` a first-shift
    checkpoint holds: that run's first rung as it was, then ``ladder``'s second."""
    first = StageRecord(**state["history"][0])
    return ResolutionScheduler([float(r) for r in ladder], float(state["middle_target"]),
                               float(state["final_target"]), stage=1,
                               history=[first, StageRecord(float(ladder[1]))])
