# Paper, "Effect of Conservative Policy Transfer" (fig. alpha, panel a): the policy mixture rate α optimised
# (eq. 7) against a constant α = 0 (no previous policy) and α = 1 (the previous policy, no optimisation).
# α = opt is ablation_baseline's PRPD runs (seeds 0-2, the same folders). α acts only once there is a previous
# policy, so the α = 0 and α = 1 runs that start after this change fork from their seed's baseline at its first
# shift (`fork`, prpd_core/rl/fork.py): the same runs as from scratch, without training its Δ70 rung again.
description: policy mixture rate α optimised against α = 0 and α = 1
paper: "fig. alpha (a: samples to each rung's target for each α pattern)"
base: configs/prpd_cpu.yaml
# the final test (schedule.final_test): 100 deterministic episodes at Δ30 confirm the training success
overlay: {schedule: {final_test: evaluation}}
seeds: [0, 1, 2]
runs:
  opt: {from: ablation_baseline/prpd, seeds: [0, 1, 2], label: "α = opt"}
  alpha0: {label: "α = 0", overlay: {transfer: {alpha: 0.0}}, fork: ablation_baseline/prpd}
  alpha1: {label: "α = 1", overlay: {transfer: {alpha: 1.0}}, fork: ablation_baseline/prpd}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, samples, wall_h, wall_h_pooled, rung_samples, evaluations]
  figure: rung_samples
