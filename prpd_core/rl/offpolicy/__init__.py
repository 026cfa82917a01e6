"""Off-policy learners inside PRPD (``policy.algo``: sac, esac, tqc, redq, iql), driven by the same runner,
schedule and transfer as PPO. One job per module: ``actor.py`` (the squashed-Gaussian actor in the policy
file's format), ``replay.py``, ``critics.py`` (critic ensembles and their backups), ``learner.py`` (what the
learners share: acting, the update loop, alpha and the KL to the mixture), ``sac.py`` (SAC, E-SAC, REDQ, TQC),
``iql.py``."""

from __future__ import annotations

from prpd_core.rl.config import RunConfig
from prpd_core.rl.offpolicy.actor import SquashedGaussianActor
from prpd_core.rl.offpolicy.critics import QEnsemble, make_backup
from prpd_core.rl.offpolicy.iql import IQLLearner
from prpd_core.rl.offpolicy.learner import OffPolicyLearner
from prpd_core.rl.offpolicy.sac import SACLearner
from prpd_core.rl.tasks import resolve_task


def build_actor(cfg: RunConfig, num_obs: int, num_actions: int) -> SquashedGaussianActor:
    """The actor the ``policy`` section describes, for ``num_obs`` inputs (observation history included)."""
    pol = cfg.policy
    return SquashedGaussianActor(num_obs, num_actions, tuple(pol.hidden), pol.activation, pol.init_std,
                                 pol.obs_history)


def build_learner(cfg: RunConfig, actor: SquashedGaussianActor) -> OffPolicyLearner:
    """The learner ``policy.algo`` names, its critics sized by the ``offpolicy`` section."""
    algo, off = cfg.policy.algo, cfg.offpolicy
    backup = make_backup(algo, off.redq_subset, off.esac_mask, off.tqc_quantiles, off.tqc_drop)
    critic = QEnsemble(actor.num_obs, actor.num_actions, tuple(off.critic_hidden), cfg.policy.activation,
                       off.critics(algo), backup.outputs)
    threads = off.update_threads or resolve_task(cfg.env.task).cores(cfg.env)  # the cores the run holds
    args = (off, cfg.transfer, cfg.ppo.gamma, cfg.ppo.num_steps, cfg.seed, threads)
    if algo == "iql":
        return IQLLearner(actor, critic, *args)
    return SACLearner(actor, critic, backup, *args)
