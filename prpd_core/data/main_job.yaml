# The embedded default of `prpd main` (`make run`): a short PRPD run on the 2-core CPU machine.
# Ladder 70 -> 50 (ΔR = 20): the two cheapest rungs of configs/prpd_cpu.yaml, so the run shows the
# resolution shift and the conservative transfer within its ~12-minute budget (64 envs x 128 steps =
# 8,192 samples per iteration, ~12 s at Δ70 and ~14 s at Δ50 on this machine). It is far too short to
# reach the paper's 0.95: `prpd train --config configs/prpd_cpu.yaml` is the full run.
seed: 0
torch_threads: 1
env:
  task: excavation
  num_envs: 64
  dr_profile: paper
  backend: newton
  device: cpu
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
