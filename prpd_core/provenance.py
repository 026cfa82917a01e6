"""Versions and code identity recorded next to every run's outputs and in its policy file."""

from __future__ import annotations

import platform
import subprocess
from pathlib import Path

import numpy as np
import torch

from prpd_core import __version__
from prpd_core.machine import cpu_model, machine_cores

_REPO = Path(__file__).resolve().parents[1]


def git_commit() -> str:
    """``git rev-parse HEAD`` of the source tree, with ``-dirty`` when it has local changes."""
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=_REPO, capture_output=True, text=True,
                             timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=_REPO,
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return f"{sha}-dirty" if dirty else sha
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def versions() -> dict:
    """The software and machine a run or evaluation ran on: its cores, for reading its wall times, and its CPU model
    and the vector instructions torch uses, for telling whether two runs of one seed can be the same run."""
    return {
        "python": platform.python_version(), "torch": torch.__version__, "numpy": np.__version__,
        "prpd_core": __version__, "git_commit": git_commit(), "platform": platform.platform(),
        "cpus": machine_cores(), "cpu_model": cpu_model(), "cpu_capability": torch.backends.cpu.get_cpu_capability(),
    }
