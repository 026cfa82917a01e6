# Paper, "Effect of Resolution Scheduling for Short-time Learning" (fig. learning_time): PRPD against PPO at one
# fixed resolution (each rung of the CPU ladder 70 -> 50 -> 30) and "Mix" (every rung at once, the envs split
# over them), all on configs/prpd_cpu.yaml with its budget (2 h of training; 1,000 iterations as a backstop).
# The headline pair (PRPD and fixed Δ30, the finest rung) has 5 seeds, the other arms 3. Seed 0 is the
# config's own; with an earlier simulator it fell into a local optimum at Δ70 (configs/prpd_cpu.yaml).
# Every arm's in-run evaluation is at the finest Δ (log.eval_resolution: 30 for the coarser fixed arms), as
# in the paper's figure; every run's final policy is evaluated there too. Runs: docs/experiments/README.md.
description: PRPD against fixed-resolution PPO at each rung and Mix, success against time and samples
paper: "fig. learning_time (top: success against learning time; bottom: success and α over iterations)"
base: configs/prpd_cpu.yaml
# the final test (schedule.final_test): 100 deterministic episodes at Δ30 confirm the training success
overlay: {schedule: {final_test: evaluation}}
seeds: [0, 1, 2]
runs:
  prpd: {label: PRPD, seeds: [0, 1, 2, 3, 4]}
  fixed30: {label: "Δ30", seeds: [0, 1, 2, 3, 4], overlay: {schedule: {mode: fixed, fixed_resolution: 30}}}
  fixed50: {label: "Δ50", overlay: {schedule: {mode: fixed, fixed_resolution: 50}, log: {eval_resolution: 30}}}
  fixed70: {label: "Δ70", overlay: {schedule: {mode: fixed, fixed_resolution: 70}, log: {eval_resolution: 30}}}
  mix: {label: Mix, overlay: {schedule: {mode: mix}}}
evaluations:
  - {resolution: finest, episodes: 100, dr: paper, seed: 12345}
report:
  table: [runs, reached, iterations, samples, wall_h, milestones, evaluations]
  milestones: {levels: [0.5, 0.9], window: 10}   # training success at Δ30, mean over 10 iterations
  figure: learning_time
  ratio: [fixed30, prpd]   # fixed Δ30 time and samples over PRPD's
