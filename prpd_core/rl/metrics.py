"""Per-iteration metrics: one JSON object per line, mirrored to TensorBoard when it is enabled."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from prpd_core.values import is_number

if TYPE_CHECKING:
    from prpd_core.rl.config import RunConfig


class MetricsLog:
    """Append-only ``metrics.jsonl``; on resume, lines past the checkpoint's iteration are dropped."""

    def __init__(self, out_dir: Path, tensorboard: bool, resume_iteration: int | None = None) -> None:
        self.path = out_dir / "metrics.jsonl"
        if resume_iteration is not None and self.path.exists():
            kept = [ln for ln in self.path.read_text().splitlines()
                    if ln.strip() and _iteration(ln) is not None and _iteration(ln) < resume_iteration]
            self.path.write_text("".join(f"{ln}\n" for ln in kept))
        elif resume_iteration is None:
            self.path.write_text("")
        self._file = self.path.open("a")
        self._tb = None
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter  # imported lazily: slow import

            self._tb = SummaryWriter(str(out_dir / "tb"), purge_step=resume_iteration)

    def write(self, record: dict[str, Any]) -> None:
        self._file.write(json.dumps(record, sort_keys=True) + "\n")
        self._file.flush()
        if self._tb is not None:
            step = int(record["iteration"])
            for key, value in record.items():
                if is_number(value) and key != "iteration":
                    self._tb.add_scalar(key, value, step)

    def close(self) -> None:
        self._file.close()
        if self._tb is not None:
            self._tb.close()


def _iteration(line: str) -> int | None:
    try:
        return int(json.loads(line)["iteration"])
    except (ValueError, KeyError, TypeError):
        return None


def read_metrics(path: str | Path) -> list[dict]:
    """All records of a ``metrics.jsonl`` file."""
    return [json.loads(ln) for ln in Path(path).read_text().splitlines() if ln.strip()]


@dataclass(frozen=True)
class Throughput:
    """Means over a run's iterations: seconds of simulation, acting, update and the whole iteration, and the
    gradient steps an iteration."""

    samples_per_iteration: int
    sim_s: float
    act_s: float
    update_s: float
    iteration_s: float
    gradient_steps: float

    @property
    def updates_per_sample(self) -> float:
        return self.gradient_steps / self.samples_per_iteration

    @property
    def wall_s_per_1000(self) -> float:
        return 1000 * self.iteration_s / self.samples_per_iteration


def throughput(records: list[dict], cfg: RunConfig) -> Throughput | None:
    """``records``' (a run's metrics) means; PPO's gradient steps, which its metrics do not count, are its
    epochs x minibatches. None without an iteration's timings."""
    rows = [r for r in records if "time_iteration_s" in r]
    if not rows:
        return None

    def mean(values: list[float]) -> float:
        return sum(values) / len(values)

    return Throughput(cfg.env.num_envs * cfg.ppo.num_steps, *(mean([r[k] for r in rows]) for k in (
        "time_sim_s", "time_act_s", "time_update_s", "time_iteration_s")),
        mean([r.get("gradient_steps", cfg.ppo.num_epochs * cfg.ppo.num_mini_batches) for r in rows]))
