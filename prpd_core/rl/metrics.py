"""Per-iteration metrics: one JSON object per line, mirrored to TensorBoard when it is enabled."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from prpd_core.values import is_number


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
