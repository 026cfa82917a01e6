# Paper, "Influence of Different Resolution Scheduling" (fig. interval, panel b): the resolution interval ΔR
# between rungs, from 70 to the CPU ladder's finest Δ30: ΔR = 10 (70-60-50-40-30), 20 (the CPU ladder,
# ablation_baseline's PRPD runs) and 40 (70-30). All three share the first rung, Δ70, so the ΔR 10 and 40 runs that
# start after this change fork from their seed's baseline at its first shift (`fork`, prpd_core/rl/fork.py).
description: resolution interval ΔR 10, 20 and 40 mm from Δ70 to Δ30
paper: "fig. interval (b: samples to each rung's target for each ΔR)"
base: configs/prpd_cpu.yaml
# the final test (schedule.final_test): 100 deterministic episodes at Δ30 confirm the training success
overlay: {schedule: {final_test: evaluation}}
seeds: [0, 1, 2]
runs:
  dr20: {from: ablation_baseline/prpd, seeds: [0, 1, 2], label: "ΔR = 20"}
  dr10: {label: "ΔR = 10", overlay: {schedule: {ladder: [70, 60, 50, 40, 30]}}, fork: ablation_baseline/prpd}
  dr40: {label: "ΔR = 40", overlay: {schedule: {ladder: [70, 30]}}, fork: ablation_baseline/prpd}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, samples, wall_h, wall_h_pooled, rung_samples, evaluations]
  figure: rung_samples
