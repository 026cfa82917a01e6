# Paper, "Influence of Different Resolution Scheduling" (fig. middle_threshold, panel c): the target success
# rate τ that moves training to the next rung (every rung but the last; the final target stays 0.95).
# τ = 0.9 is configs/prpd_cpu.yaml's own, ablation_baseline's PRPD runs.
description: middle target τ 0.5, 0.7 and 0.9 (final target 0.95)
paper: "fig. middle_threshold (c: samples to each rung's target for each τ)"
base: configs/prpd_cpu.yaml
# the final test (schedule.final_test): 100 deterministic episodes at Δ30 confirm the training success
overlay: {schedule: {final_test: evaluation}}
seeds: [0, 1, 2]
runs:
  tau90: {from: ablation_baseline/prpd, seeds: [0, 1, 2], label: "τ = 0.9"}
  tau70: {label: "τ = 0.7", overlay: {schedule: {middle_target: 0.7}}}
  tau50: {label: "τ = 0.5", overlay: {schedule: {middle_target: 0.5}}}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, samples, wall_h, wall_h_pooled, rung_samples, evaluations]
  figure: rung_samples
