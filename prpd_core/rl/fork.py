"""Forking a run from another run's shift checkpoint: a variant that parts from its baseline only after the
baseline's first resolution shift trains those iterations once, in the baseline.

At a shift the trainer starts its training environments anew (seeded by the run's seed, stage and iteration),
and every deterministic evaluation draws its episodes from its own seed (``runner.evaluation_seed``); so a run
restored from the checkpoint written at a shift (``shift_checkpoint``) goes on exactly as the uninterrupted
run does. A config that differs from the checkpoint's only in keys that act after a shift (``FORK_KEYS``:
none of them enters an update while there is no previous policy) is therefore, iteration for iteration, the
run it would have been from scratch on that code and CPU: the fork takes the source's iterations up to the
shift (their metrics rows, samples and training time) and trains on from there.
"""

from __future__ import annotations

from pathlib import Path

from prpd_core.errors import PrpdError

FORK_KEYS = ("transfer.alpha", "transfer.alpha0", "transfer.c3", "transfer.kl_samples")
"""Config keys a fork may change: the mixture rate (eq. 7's α or a constant, its α0) and the KL term (c3, its
samples). Everything else, c4 and the Q samples included, acts from the first iteration."""


def shift_checkpoint(run_dir: str | Path, stage: int) -> Path:
    """The checkpoint a run writes when its scheduler enters ``stage`` (1 at the first shift), and keeps."""
    return Path(run_dir) / f"shift{stage}.pt"


def shift_checkpoints(run_dir: str | Path) -> list[Path]:
    """Every shift checkpoint in ``run_dir``."""
    return sorted(Path(run_dir).glob("shift[0-9]*.pt"))


def check_fork(path: Path, meta: dict, differing: list[str]) -> None:
    """PrpdError unless the checkpoint at ``path`` (its ``meta``) can be forked into a config that differs from
    its own in ``differing`` (dotted keys, budget keys left out)."""
    if not meta.get("shift"):
        raise PrpdError(f"--fork: {path} was not written at a shift; only a shift's checkpoint (shiftN.pt) is "
                        "continued exactly")
    if meta.get("config", {}).get("policy", {}).get("algo", "ppo") != "ppo":
        raise PrpdError(f"--fork: {path} is an off-policy run's; its replay is kept beside its last checkpoint "
                        "only, so it cannot be forked")
    refused = refused_keys(differing)
    if refused:
        raise PrpdError(f"--fork: the config differs from the one {path} used in {', '.join(refused)}; {ALLOWED}")


ALLOWED = f"a fork may change only {', '.join(FORK_KEYS)} (and the budget), which act after a shift"


def refused_keys(differing: list[str]) -> list[str]:
    """The keys of ``differing`` (dotted, budget keys left out) that a fork may not change."""
    return [k for k in differing if k not in FORK_KEYS]
