# The embedded default of `prpd main` (`make run`): a short PRPD run on the 2-core CPU machine, then
# the evaluation of this run's policy and the reference policy (policies/) through the ROS nodes.
# Ladder 70 -> 50 (ΔR = 20), the two cheapest rungs of configs/prpd_cpu.yaml; 64 envs x 128 steps =
# 8,192 samples per iteration. The 7.5-minute budget buys about 60 iterations (~0.5 M samples): enough to
# see the success rise at Δ70, not to learn the task (configs/prpd_cpu.yaml reaches its target after
# 1.6 M samples, 90 minutes). The reference policy shows what the full run gives.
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
  max_wall_s: 450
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
