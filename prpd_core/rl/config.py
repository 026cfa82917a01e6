"""Run configuration: YAML -> nested dataclasses, with unknown keys and bad values reported clearly.

One ``RunConfig`` describes a whole experiment: the task and its environments, the resolution
schedule (PRPD, fixed-resolution PPO or "Mix"), PPO, the PRPD transfer terms, the networks and the
logging. ``load_config(path)`` raises ``PrpdError`` naming the offending key and value.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from prpd_core.errors import PrpdError
from prpd_core.machine import machine_cores
from prpd_core.rl.tasks import resolve_task
from prpd_core.tasks import DEFAULT_TASK
from prpd_core.values import is_number

MODES = ("prpd", "fixed", "mix")
ALGOS = ("ppo", "sac", "esac", "tqc", "redq", "iql")
"""``policy.algo``: PPO (the paper's learner) or an off-policy learner of ``prpd_core.rl.offpolicy``."""
DEFAULT_CRITICS = {"sac": 2, "esac": 5, "tqc": 5, "redq": 10, "iql": 2}
"""Critics per off-policy learner when ``offpolicy.num_critics`` is 0 (each paper's default)."""
FINAL_TESTS = ("iteration", "evaluation", "any_evaluation")
MAX_OBS_HISTORY = 32
"""Longest observation history (agent steps) a policy may see; 32 steps are 3.2 s of an episode."""

DR_PROFILES = ("nominal", "paper")
"""The base DR profiles (``is_dr_profile`` also takes the one-factor-at-a-time forms)."""


@dataclass
class EnvSection:
    """Which task (a built-in name or ``module:ATTR``, ``prpd_core.rl.tasks``), how many environments, and
    the task's own ``options``, typed by its options dataclass (a YAML mapping is converted and checked)."""

    task: str = DEFAULT_TASK
    num_envs: int = 128
    """The paper's E; with one worker per core it costs no more per sample than 64 (docs/benchmarks.md)."""
    dr_profile: str = "paper"
    backend: str = "newton"
    device: str = "cpu"
    workers: int = 0
    """Simulator processes the environments are sharded over (a task that shards); 0 = one per core, resolved
    here."""
    options: Any = None

    def __post_init__(self) -> None:
        try:
            task = resolve_task(self.task)
        except PrpdError as exc:
            raise PrpdError(f"config: env.task: {exc}") from None
        if not isinstance(self.options, task.options):
            self.options = _build(task.options, self.options, "env.options")
        if task.check is not None:
            task.check(self.options)
        if self.workers == 0:
            self.workers = machine_cores()

    def validate(self) -> None:
        _positive("env.num_envs", self.num_envs)
        _positive("env.workers", self.workers)
        if not is_dr_profile(self.dr_profile):
            raise PrpdError(f"config: env.dr_profile must be nominal, paper, nominal+FACTOR[,...] or "
                            f"paper-FACTOR[,...] (the task checks the factors), got {self.dr_profile!r}")


def is_dr_profile(value: object) -> bool:
    """Whether ``value`` names a DR profile: ``nominal``, ``paper``, or one factor at a time,
    ``nominal+FACTOR[,...]`` / ``paper-FACTOR[,...]`` (the task checks the factors when it builds its env)."""
    return value in DR_PROFILES or (isinstance(value, str) and value.startswith(("nominal+", "paper-")))


@dataclass
class ScheduleSection:
    """Resolution ladder (decreasing = coarse to fine) and the success targets that move along it."""

    mode: str = "prpd"
    ladder: list[float] = field(default_factory=lambda: [70.0, 60.0, 50.0, 40.0, 30.0, 20.0, 10.0])
    middle_target: float = 0.95
    final_target: float = 0.95
    fixed_resolution: float | None = None
    max_iterations: int = 1000
    max_samples: int = 0
    max_wall_s: float = 0.0
    final_test: str = "iteration"
    """``iteration``: the paper's rule, one iteration's training episodes at the final target end the run;
    ``evaluation``: then ``final_test_episodes`` deterministic episodes at the finest Δ must reach it too;
    ``any_evaluation``: as ``evaluation``, and a periodic evaluation (``log.eval_interval``) on the last rung at
    the final target ends the run as well (it must run at the finest Δ, with ``final_test_episodes`` or more)."""
    final_test_episodes: int = 100
    auto_interval: bool = False
    """At a shift, probe the finer rungs with the current policy (``probe_episodes`` deterministic episodes
    each) and go to the first one it does not master yet (``prpd_core.rl.scheduler``)."""
    probe_episodes: int = 32

    def validate(self) -> None:
        _choice("schedule.mode", self.mode, MODES)
        if not self.ladder:
            raise PrpdError("config: schedule.ladder is empty")
        if any(r <= 0 for r in self.ladder):
            raise PrpdError(f"config: schedule.ladder must hold positive resolutions, got {self.ladder}")
        if any(b >= a for a, b in zip(self.ladder, self.ladder[1:], strict=False)):
            raise PrpdError(
                f"config: schedule.ladder must be strictly decreasing (coarse to fine), got {self.ladder}")
        _unit("schedule.middle_target", self.middle_target)
        _unit("schedule.final_target", self.final_target)
        if self.fixed_resolution is not None and self.fixed_resolution <= 0:
            raise PrpdError(f"config: schedule.fixed_resolution must be > 0, got {self.fixed_resolution}")
        _positive("schedule.max_iterations", self.max_iterations)
        _choice("schedule.final_test", self.final_test, FINAL_TESTS)
        _positive("schedule.final_test_episodes", self.final_test_episodes)
        _positive("schedule.probe_episodes", self.probe_episodes)
        if self.max_samples < 0 or self.max_wall_s < 0:
            raise PrpdError("config: schedule.max_samples and max_wall_s must be >= 0 (0 = no limit)")

    def resolutions(self) -> list[float]:
        """The ladder the scheduler walks: one rung for fixed-resolution PPO, the whole ladder otherwise."""
        if self.mode == "fixed":
            return [float(self.fixed_resolution if self.fixed_resolution is not None else self.ladder[-1])]
        return [float(r) for r in self.ladder]


@dataclass
class PPOSection:
    """PPO with GAE (paper eq. 3); K = num_mini_batches x num_epochs updates per iteration."""

    num_steps: int = 128
    num_epochs: int = 8
    num_mini_batches: int = 64
    gamma: float = 0.99
    lam: float = 0.95
    clip: float = 0.2
    value_coef: float = 1.0
    value_clip: bool = True
    entropy_coef: float = 0.0
    learning_rate: float = 3e-4
    lr_schedule: str = "adaptive"
    desired_kl: float = 0.01
    max_grad_norm: float = 1.0
    bootstrap_time_outs: bool = True
    normalize_advantages: bool = True

    def validate(self) -> None:
        for name in ("num_steps", "num_epochs", "num_mini_batches"):
            _positive(f"ppo.{name}", getattr(self, name))
        _unit("ppo.gamma", self.gamma)
        _unit("ppo.lam", self.lam)
        for name in ("clip", "learning_rate", "desired_kl", "max_grad_norm"):
            _positive(f"ppo.{name}", getattr(self, name))
        if self.value_coef < 0 or self.entropy_coef < 0:
            raise PrpdError("config: ppo.value_coef and ppo.entropy_coef must be >= 0")
        _choice("ppo.lr_schedule", self.lr_schedule, ("fixed", "adaptive"))


@dataclass
class TransferSection:
    """Conservative policy transfer: alpha "opt" (paper eq. 7) or a constant in [0, 1]; weights c3, c4."""

    alpha: str | float = "opt"
    alpha0: float = 2.0
    c3: float = 0.5
    c4: float = 1.0
    kl_samples: int = 4
    q_samples: int = 4
    q_hidden: list[int] = field(default_factory=lambda: [128, 128])

    def validate(self) -> None:
        if isinstance(self.alpha, str):
            if self.alpha != "opt":
                raise PrpdError(f"config: transfer.alpha must be 'opt' or in [0, 1], got {self.alpha!r}")
        else:
            _unit("transfer.alpha", self.alpha)
        if self.alpha0 < 0 or self.c3 < 0 or self.c4 < 0:
            raise PrpdError("config: transfer.alpha0, c3 and c4 must be >= 0")
        _positive("transfer.kl_samples", self.kl_samples)
        _positive("transfer.q_samples", self.q_samples)


@dataclass
class PolicySection:
    """Actor-critic architecture: ``mlp`` or ``lstm`` (the paper's network is recurrent).

    ``obs_history`` k > 1 feeds the MLP its last k observations, newest first (``prpd_core.rl.history``)."""

    algo: str = "ppo"
    """``ppo``, or an off-policy learner (``sac``, ``esac``, ``tqc``, ``redq``, ``iql``; the ``offpolicy``
    section); all of them under the same schedule and PRPD transfer."""
    arch: str = "mlp"
    hidden: list[int] = field(default_factory=lambda: [128, 128])
    lstm_size: int = 64
    activation: str = "elu"
    init_std: float = 1.0
    obs_history: int = 1

    def validate(self) -> None:
        _choice("policy.algo", self.algo, ALGOS)
        _choice("policy.arch", self.arch, ("mlp", "lstm"))
        _choice("policy.activation", self.activation, ("elu", "tanh", "relu"))
        _positive("policy.lstm_size", self.lstm_size)
        _positive("policy.init_std", self.init_std)
        if type(self.obs_history) is not int or not 1 <= self.obs_history <= MAX_OBS_HISTORY:
            raise PrpdError(f"config: policy.obs_history must be an integer in [1, {MAX_OBS_HISTORY}], "
                            f"got {self.obs_history!r}")
        if self.obs_history > 1 and self.arch != "mlp":
            raise PrpdError("config: policy.obs_history > 1 is for the mlp (the lstm has its own memory)")
        if not self.hidden or any(h <= 0 for h in self.hidden):
            raise PrpdError(f"config: policy.hidden must be positive layer sizes, got {self.hidden}")


@dataclass
class OffPolicySection:
    """The off-policy learners (``policy.algo`` other than ``ppo``): replay, critics, update rate.

    An iteration is still ``ppo.num_steps`` steps of every environment, and ``ppo.gamma`` the discount; the
    rest of the ``ppo`` section is PPO's alone. ``updates_per_step`` gradient steps follow each of an
    iteration's vectorised steps, taken after its rollout."""

    buffer_size: int = 1_000_000
    batch_size: int = 512
    updates_per_step: float = 1.0
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4
    temperature_lr: float = 3e-4
    init_temperature: float = 1.0
    """The SAC family's entropy temperature at the start (tuned towards ``target_entropy_per_action``)."""
    target_entropy_per_action: float = -1.0
    """The entropy the SAC family's temperature is tuned towards, per action dimension: -1 is the SAC paper's
    -num_actions; a higher value keeps more exploration (docs/decisions.md)."""
    tau: float = 0.005
    """Polyak rate of the target critics."""
    critic_hidden: list[int] = field(default_factory=lambda: [256, 256])
    num_critics: int = 0
    """0: the learner's own default (sac 2, esac 5, tqc 5, redq 10, iql 2)."""
    redq_subset: int = 2
    tqc_quantiles: int = 25
    tqc_drop: int = 2
    """Target quantiles dropped per critic (TQC's d)."""
    esac_mask: float = 0.5
    """Probability that a critic of E-SAC's ensemble trains on a sample (bootstrap mask)."""
    iql_expectile: float = 0.7
    iql_beta: float = 3.0
    update_threads: int = 0
    """Torch threads for the gradient steps only (acting keeps ``torch_threads``); 0: the cores the run holds
    (excavation: ``env.workers``, whose simulator processes wait while the learner updates; the toy: 1)."""
    replay_old_weight: float = 1.0
    """At a resolution shift: how likely a sample of an earlier rung is drawn, relative to one of the current
    rung (1: keep the replay as it is; 0: flush it; docs/decisions.md)."""

    def validate(self) -> None:
        for name in ("buffer_size", "batch_size", "updates_per_step", "actor_lr", "critic_lr", "temperature_lr",
                     "init_temperature", "redq_subset", "tqc_quantiles", "iql_beta"):
            _positive(f"offpolicy.{name}", getattr(self, name))
        if self.batch_size > self.buffer_size:
            raise PrpdError(f"config: offpolicy.batch_size {self.batch_size} exceeds buffer_size {self.buffer_size}")
        if not math.isfinite(self.target_entropy_per_action):
            raise PrpdError(f"config: offpolicy.target_entropy_per_action must be finite, "
                            f"got {self.target_entropy_per_action!r}")
        if not 0.0 < self.tau <= 1.0:
            raise PrpdError(f"config: offpolicy.tau must be in (0, 1], got {self.tau!r}")
        if not self.critic_hidden or any(h <= 0 for h in self.critic_hidden):
            raise PrpdError(f"config: offpolicy.critic_hidden must be positive layer sizes, got {self.critic_hidden}")
        if self.num_critics < 0 or self.tqc_drop < 0 or self.update_threads < 0:
            raise PrpdError("config: offpolicy.num_critics, tqc_drop and update_threads must be >= 0")
        if not 0.0 < self.esac_mask <= 1.0:
            raise PrpdError(f"config: offpolicy.esac_mask must be in (0, 1], got {self.esac_mask!r}")
        if not 0.0 < self.iql_expectile < 1.0:
            raise PrpdError(f"config: offpolicy.iql_expectile must be in (0, 1), got {self.iql_expectile!r}")
        _unit("offpolicy.replay_old_weight", self.replay_old_weight)

    def critics(self, algo: str) -> int:
        """How many critics ``algo`` trains."""
        return self.num_critics or DEFAULT_CRITICS[algo]


@dataclass
class WarmStartSection:
    """Start from another run's networks (``checkpoint.pt``) instead of random weights: a fine-tuning stage.

    Only the actor-critic (with its observation normaliser) and the Q network are taken; optimiser, schedule
    and counters start fresh. ``std`` replaces the loaded exploration std (null keeps it)."""

    checkpoint: str | None = None
    std: float | None = None

    def validate(self) -> None:
        if self.std is not None:
            _positive("warm_start.std", self.std)
        if self.std is not None and self.checkpoint is None:
            raise PrpdError("config: warm_start.std needs warm_start.checkpoint")


@dataclass
class LogSection:
    """Checkpoints, periodic evaluation at the finest resolution, TensorBoard and the progress bar."""

    checkpoint_interval: int = 10
    eval_interval: int = 0
    eval_episodes: int = 100
    eval_num_envs: int = 0
    eval_resolution: float | None = None
    """Where the periodic evaluation runs; None: the finest rung the run trains on. A fixed-resolution
    baseline set to the ladder's finest Δ is evaluated where PRPD is (the paper's learning-time figure)."""
    tensorboard: bool = True
    progress: bool = True

    def validate(self) -> None:
        _positive("log.checkpoint_interval", self.checkpoint_interval)
        if self.eval_interval < 0 or self.eval_num_envs < 0:
            raise PrpdError("config: log.eval_interval and log.eval_num_envs must be >= 0 (0 = off / auto)")
        _positive("log.eval_episodes", self.eval_episodes)
        if self.eval_resolution is not None:
            _positive("log.eval_resolution", self.eval_resolution)


@dataclass
class RunConfig:
    """A whole experiment; every section has defaults, the YAML overrides them."""

    seed: int = 0
    torch_threads: int = 1
    env: EnvSection = field(default_factory=EnvSection)
    schedule: ScheduleSection = field(default_factory=ScheduleSection)
    ppo: PPOSection = field(default_factory=PPOSection)
    transfer: TransferSection = field(default_factory=TransferSection)
    policy: PolicySection = field(default_factory=PolicySection)
    offpolicy: OffPolicySection = field(default_factory=OffPolicySection)
    warm_start: WarmStartSection = field(default_factory=WarmStartSection)
    log: LogSection = field(default_factory=LogSection)

    def validate(self) -> None:
        if self.torch_threads < 0:
            raise PrpdError(f"config: torch_threads must be >= 0 (0 = default), got {self.torch_threads}")
        for f in dataclasses.fields(self):
            section = getattr(self, f.name)
            if hasattr(section, "validate"):
                section.validate()
        if self.schedule.mode == "mix" and self.env.num_envs < len(self.schedule.ladder):
            raise PrpdError(f"config: mode 'mix' needs env.num_envs >= {len(self.schedule.ladder)}")
        if self.schedule.final_test == "any_evaluation" and (problem := periodic_final_test_problem(self)):
            raise PrpdError(f"config: schedule.final_test 'any_evaluation' {problem}")
        if self.policy.algo != "ppo":
            self._validate_offpolicy()
        if self.policy.arch == "mlp" and self.ppo.num_mini_batches > self.ppo.num_steps * self.env.num_envs:
            raise PrpdError("config: ppo.num_mini_batches exceeds the samples per iteration")
        if self.policy.arch == "lstm" and self.ppo.num_mini_batches > self.env.num_envs:
            raise PrpdError("config: with policy.arch 'lstm', ppo.num_mini_batches must be <= env.num_envs "
                            "(minibatches are whole environment sequences)")

    def _validate_offpolicy(self) -> None:
        algo, off = self.policy.algo, self.offpolicy
        if self.policy.arch != "mlp":
            raise PrpdError(f"config: policy.algo {algo!r} needs policy.arch 'mlp' (the lstm is PPO's)")
        if self.warm_start.checkpoint is not None:
            raise PrpdError(f"config: warm_start is for policy.algo 'ppo', not {algo!r}")
        if self.transfer.c4 != 1.0:
            raise PrpdError(f"config: transfer.c4 weighs PPO's auxiliary Q loss; policy.algo {algo!r} trains its "
                            f"critics by their own loss and optimiser (leave c4 at 1)")
        critics = off.critics(algo)
        if (algo == "sac" and critics < 2) or (algo == "iql" and critics != 2):
            raise PrpdError(f"config: offpolicy.num_critics for {algo!r} must be {'2' if algo == 'iql' else '>= 2'}, "
                            f"got {critics}")
        if algo == "redq" and not 1 <= off.redq_subset <= critics:
            raise PrpdError(f"config: offpolicy.redq_subset must be in [1, num_critics {critics}], "
                            f"got {off.redq_subset}")
        if algo == "tqc" and off.tqc_drop >= off.tqc_quantiles:
            raise PrpdError(f"config: offpolicy.tqc_drop must be < tqc_quantiles {off.tqc_quantiles}, "
                            f"got {off.tqc_drop}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def periodic_final_test_problem(cfg: RunConfig) -> str:
    """Why ``cfg``'s periodic evaluation cannot serve as its final test (``final_test: any_evaluation``),
    or '' when it can: it must run, at the finest Δ, with at least the confirmation's episodes."""
    log, sched = cfg.log, cfg.schedule
    finest = sched.resolutions()[-1]
    if not log.eval_interval:
        return "needs a periodic evaluation (log.eval_interval > 0)"
    if log.eval_resolution is not None and float(log.eval_resolution) != finest:
        return (f"needs the periodic evaluation at the finest Δ{finest:g} (log.eval_resolution), "
                f"not Δ{log.eval_resolution:g}")
    if log.eval_episodes < sched.final_test_episodes:
        return (f"needs log.eval_episodes >= schedule.final_test_episodes ({log.eval_episodes} < "
                f"{sched.final_test_episodes})")
    return ""


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise PrpdError(f"config: {name} must be one of {', '.join(choices)}; got {value!r}")


def _positive(name: str, value: float) -> None:
    if not value > 0:
        raise PrpdError(f"config: {name} must be > 0, got {value!r}")


def _unit(name: str, value: float) -> None:
    if not 0.0 <= value <= 1.0:
        raise PrpdError(f"config: {name} must be in [0, 1], got {value!r}")


def _coerce(name: str, value: Any, hint: Any) -> Any:
    """Check ``value`` against the type ``hint`` (ints are accepted as floats)."""
    if hint is Any:
        return value
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        for option in typing.get_args(hint):
            try:
                return _coerce(name, value, option)
            except PrpdError:
                continue
        raise PrpdError(f"config: {name} has a bad value {value!r} (expected {hint})")
    if hint is type(None):
        if value is None:
            return None
        raise PrpdError(f"config: {name} must be null, got {value!r}")
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, name)
    if origin is list:
        if not isinstance(value, list):
            raise PrpdError(f"config: {name} must be a list, got {value!r}")
        (item,) = typing.get_args(hint)
        return [_coerce(f"{name}[{i}]", v, item) for i, v in enumerate(value)]
    if origin is tuple:
        items = typing.get_args(hint)
        if not isinstance(value, list | tuple) or len(value) != len(items):
            raise PrpdError(f"config: {name} must be a list of {len(items)}, got {value!r}")
        return tuple(_coerce(f"{name}[{i}]", v, t) for i, (v, t) in enumerate(zip(value, items, strict=True)))
    if hint is dict or origin is dict:
        if not isinstance(value, dict):
            raise PrpdError(f"config: {name} must be a mapping, got {value!r}")
        return dict(value)
    if hint is bool:
        if isinstance(value, bool):
            return value
    elif hint is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif hint is float:
        if is_number(value):
            return float(value)
    elif hint is str and isinstance(value, str):
        return value
    raise PrpdError(f"config: {name} must be {getattr(hint, '__name__', hint)}, got {value!r}")


def _build(cls: type, data: Any, prefix: str) -> Any:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise PrpdError(f"config: {prefix or 'the file'} must be a mapping, got {data!r}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names))
    if unknown:
        where = f"{prefix}." if prefix else ""
        raise PrpdError(f"config: unknown key '{where}{unknown[0]}' (known: {', '.join(names)})")
    kwargs = {k: _coerce(f"{prefix}.{k}" if prefix else k, v, hints[k]) for k, v in data.items()}
    return cls(**kwargs)


def saved_env_options(env: dict) -> dict:
    """The task options of a saved env section (a policy file's or checkpoint's config): ``options``, or
    ``params``, their former name."""
    return dict(env.get("options") or env.get("params") or {})


def config_from_dict(data: dict) -> RunConfig:
    """Build and validate a ``RunConfig`` from a plain mapping (``env.params``, the former name of
    ``env.options``, is read as it)."""
    env = (data or {}).get("env")
    if isinstance(env, dict) and "params" in env and "options" not in env:
        data = {**data, "env": {**{k: v for k, v in env.items() if k != "params"}, "options": env["params"]}}
    cfg = _build(RunConfig, data, "")
    cfg.validate()
    return cfg


def merge_config(base: dict, overlay: dict) -> dict:
    """``overlay`` on ``base``: mappings merge key by key, anything else (lists too) replaces."""
    out = dict(base)
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge_config(out[key], value)
        else:
            out[key] = value
    return out


def read_config_data(path: str | Path, _chain: tuple[Path, ...] = ()) -> dict:
    """A config file as a plain mapping, its ``base:`` (a file path relative to it) merged underneath,
    recursively; PrpdError for an unreadable file, bad YAML or a loop of bases."""
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text())
    except OSError as exc:
        raise PrpdError(f"cannot read config {p}: {exc.strerror}") from exc
    except yaml.YAMLError as exc:
        raise PrpdError(f"config {p} is not valid YAML: {str(exc).splitlines()[0]}") from exc
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise PrpdError(f"config {p} must be a mapping, got {type(data).__name__}")
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise PrpdError(f"config {p}: base must be a file name, got {base!r}")
    base_path = (p.parent / base).resolve()
    if base_path in _chain or base_path == p.resolve():
        raise PrpdError(f"config {p}: base {base} leads back to itself")
    return merge_config(read_config_data(base_path, (*_chain, p.resolve())), data)


def load_config(path: str | Path) -> RunConfig:
    """Read a YAML file (and its ``base:`` chain) into a validated ``RunConfig``; any problem raises
    ``PrpdError`` naming the file."""
    p = Path(path)
    data = read_config_data(p)
    try:
        return config_from_dict(data)
    except PrpdError as exc:
        raise PrpdError(f"{p}: {exc}") from exc
