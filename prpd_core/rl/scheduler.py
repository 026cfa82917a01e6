"""Resolution scheduler (paper section "Resolution Scheduling"): walk a coarse-to-fine ladder.

Training stays at the current rung until the success rate over an iteration's episodes reaches the
rung's target (``middle_target`` on every rung but the last, ``final_target`` on the last), then
moves one rung on. Reaching the final target at the last rung ends the schedule: with the paper's rule
at once; with a ``confirm`` callable (``schedule.final_test: evaluation``) only if deterministic
evaluation episodes reach it too, so that a weaker policy does not end the run on one lucky iteration;
``accept_evaluation`` lets a periodic deterministic evaluation at the final target end it as well
(``schedule.final_test: any_evaluation``).
With a ``probe`` callable (``schedule.auto_interval``) a shift picks its own interval: the current policy
is evaluated on the finer rungs in turn, and the next rung is the first one where it is still below the
middle target (the rungs it already masters are skipped), or the last rung. Any strictly decreasing ladder
is allowed: [70, 60, ..., 10], [70, 40, 10], or a single rung (fixed-resolution PPO).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field


@dataclass
class StageRecord:
    """What happened at one rung: iterations and samples spent, and the success rate it ended with."""

    resolution: float
    iterations: int = 0
    samples: int = 0
    last_success: float | None = None
    reached_target: bool = False
    final_tests: list[float] = field(default_factory=list)
    """Success of each confirming evaluation run on this rung (``final_test: evaluation``)."""
    ended_by_evaluation: bool = False
    """The run ended on a periodic evaluation at the final target (``final_test: any_evaluation``)."""
    probes: list[list[float]] = field(default_factory=list)
    """[resolution, success] of each finer rung probed when leaving this rung (``auto_interval``)."""


@dataclass
class ResolutionScheduler:
    """State machine over the ladder; ``observe`` is called once per iteration."""

    ladder: list[float]
    middle_target: float
    final_target: float
    stage: int = 0
    finished: bool = False
    history: list[StageRecord] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.ladder:
            raise ValueError("the ladder needs at least one resolution")
        if not self.history:
            self.history = [StageRecord(float(self.ladder[0]))]

    @property
    def resolution(self) -> float:
        return float(self.ladder[self.stage])

    @property
    def is_final(self) -> bool:
        return self.stage == len(self.ladder) - 1

    @property
    def target(self) -> float:
        return self.final_target if self.is_final else self.middle_target

    def observe(self, success_rate: float | None, samples: int, confirm: Callable[[], float] | None = None,
                probe: Callable[[float], float] | None = None) -> str:
        """Account one iteration; returns "stay", "shift" (to the next rung) or "done".

        ``success_rate`` is None when no episode ended in the iteration (then nothing can be judged).
        ``confirm`` (final rung only): called when the training episodes reach the final target; its
        success rate must reach it too, or the run stays. ``probe(resolution)``: the current policy's success
        at a finer rung, asked at a shift to skip the rungs it already masters.
        """
        if self.finished:
            return "done"
        rec = self.history[self.stage]
        rec.iterations += 1
        rec.samples += samples
        if success_rate is None:
            return "stay"
        rec.last_success = float(success_rate)
        if success_rate < self.target:
            return "stay"
        if self.is_final:
            if confirm is not None:
                rec.final_tests.append(float(confirm()))
                if rec.final_tests[-1] < self.target:
                    return "stay"
            rec.reached_target = True
            self.finished = True
            return "done"
        rec.reached_target = True
        following = self._next_stage(rec, probe)
        for resolution, success in rec.probes[: following - self.stage - 1]:  # skipped: mastered without training
            self.history.append(StageRecord(resolution, last_success=success, reached_target=True))
        self.stage = following
        self.history.append(StageRecord(self.resolution))
        return "shift"

    def accept_evaluation(self, success: float) -> bool:
        """A periodic deterministic evaluation at the finest Δ found ``success``: on the last rung at or above
        the final target it ends the schedule (returns True), anywhere else it changes nothing."""
        if self.finished or not self.is_final or success < self.target:
            return False
        rec = self.history[self.stage]
        rec.reached_target = rec.ended_by_evaluation = True
        self.finished = True
        return True

    def _next_stage(self, rec: StageRecord, probe: Callable[[float], float] | None) -> int:
        last = len(self.ladder) - 1
        if probe is None:
            return self.stage + 1
        for stage in range(self.stage + 1, last):
            success = float(probe(float(self.ladder[stage])))
            rec.probes.append([float(self.ladder[stage]), success])
            if success < self.middle_target:
                return stage
        return last

    def state_dict(self) -> dict:
        """JSON-serialisable state (stored in checkpoints and the policy file's provenance)."""
        return {
            "ladder": list(self.ladder), "middle_target": self.middle_target,
            "final_target": self.final_target, "stage": self.stage, "finished": self.finished,
            "history": [asdict(h) for h in self.history],
        }

    @classmethod
    def from_state_dict(cls, state: dict) -> ResolutionScheduler:
        return cls(
            ladder=[float(r) for r in state["ladder"]], middle_target=float(state["middle_target"]),
            final_target=float(state["final_target"]), stage=int(state["stage"]),
            finished=bool(state["finished"]), history=[StageRecord(**h) for h in state["history"]],
        )
