# The embedded default of `prpd main` (`make run`): a short PRPD run on the 2-core CPU machine.
# Ladder 70 -> 50 (ΔR = 20), the two cheapest rungs of configs/prpd_cpu.yaml; 64 envs x 128 steps =
# 8,192 samples per iteration, ~9 s at Δ70 on a quiet machine, so the 12-minute budget buys ~70
# iterations (~0.6 M samples). That is far too few to learn the excavation (the full CPU run had not
# left Δ70 after 1 M samples): expect ~0 % success and no shift; the job shows the pipeline end to end
# (training, policy file, nodes, bags). `prpd train --config configs/prpd_cpu.yaml` is the full run, and
# `prpd main --policy FILE` evaluates a trained policy instead.
seed: 0
torch_threads: 1
env:
  task: excavation
  num_envs: 64
  dr_profile: paper
  backend: newton
  device: cpu
  workers: 0               # simulator processes, 0 = one per core (docs/decisions.md, sharded environments)
schedule:
  mode: prpd
  ladder: [70, 50]
  middle_target: 0.3
  final_target: 0.95
  max_iterations: 200
  max_wall_s: 720
ppo:
  num_steps: 128
  num_epochs: 5
  num_mini_batches: 8
  learning_rate: 3.0e-4
  lr_schedule: adaptive
  desired_kl: 0.01
transfer:
  alpha: opt
  alpha0: 2.0
  c3: 0.5
  c4: 1.0
policy:
  arch: mlp
  hidden: [256, 128, 64]
log:
  checkpoint_interval: 5
  eval_interval: 0
  tensorboard: false
  progress: true
