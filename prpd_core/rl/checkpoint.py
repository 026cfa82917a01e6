"""Training checkpoints: a dict of tensors plus JSON strings, written atomically, loaded without pickle code.

``torch.load(..., weights_only=True)`` only rebuilds tensors and plain containers, so a checkpoint
cannot run code; a truncated or damaged file raises ``PrpdError`` naming it.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import torch

from prpd_core.atomic_file import write_atomic
from prpd_core.errors import PrpdError

FORMAT = "prpd-checkpoint-1"


def save_checkpoint(path: str | Path, tensors: dict[str, Any], meta: dict) -> None:
    """Write ``{tensors..., "meta_json": json}`` via a temp file, fsync and rename (SIGKILL-safe)."""
    path = Path(path)
    payload = dict(tensors)
    payload["format"] = FORMAT
    payload["meta_json"] = json.dumps(meta, sort_keys=True)
    buf = io.BytesIO()
    torch.save(payload, buf)
    write_atomic(path, buf.getvalue())


def load_checkpoint(path: str | Path) -> tuple[dict[str, Any], dict]:
    """Read a checkpoint; returns (tensor payload, meta dict). Raises ``PrpdError`` when unusable."""
    path = Path(path)
    if not path.is_file():
        raise PrpdError(f"no checkpoint at {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for damaged zips and pickles
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise PrpdError(f"checkpoint {path} is corrupt or not a PRPD checkpoint: {first}") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise PrpdError(f"{path} is not a PRPD checkpoint (format tag missing)")
    try:
        meta = json.loads(payload.pop("meta_json"))
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise PrpdError(f"checkpoint {path} is corrupt: bad meta_json") from exc
    payload.pop("format")
    return payload, meta
