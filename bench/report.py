"""Shared output of the benchmark scripts: the result as JSON on stdout and, if asked, in a file."""

from __future__ import annotations

import json
from pathlib import Path


def emit_json(result: dict, path: Path | None) -> None:
    """Print ``result`` as indented JSON; also write it to ``path`` when given."""
    text = json.dumps(result, indent=2)
    print(text)
    if path:
        path.write_text(text + "\n")
