# The ablations' shared baseline: PRPD on configs/prpd_cpu.yaml's ladder (70 -> 50 -> 30) with its own α, ΔR,
# τ, c3 and c4, at the current code. alpha, interval, middle_target, loss_scale and auto_interval borrow these
# runs (`from: ablation_baseline/prpd`), so that each ablated run and its baseline at one seed are the same run
# up to where their configs part (the trainer is deterministic given seed, config and code). learning_time's
# PRPD runs are the same config at older code: their first rung already differs (seed 1: 113 iterations at
# Δ70 against 57), so they are not that pair. Runs: docs/experiments/README.md.
description: PRPD on the CPU ladder at the current code, the ablations' shared baseline
base: configs/prpd_cpu.yaml
# the final test (schedule.final_test): 100 deterministic episodes at Δ30 confirm the training success
overlay: {schedule: {final_test: evaluation}}
seeds: [0, 1, 2]
runs:
  prpd: {label: PRPD}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, iterations, samples, wall_h, wall_h_pooled, rung_samples, evaluations]
  figure: rung_samples
