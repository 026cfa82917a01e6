# Excavation smoke run: under five minutes on the CPU machine, shifts resolution at least once.
# Tiny batch (8 envs, one 128-step episode each per iteration), the cheapest rungs (70 -> 60) and low
# targets, so that the scheduler moves after a few iterations; max_wall_s bounds the run.
seed: 0
torch_threads: 1
env:
  task: excavation
  num_envs: 8
  dr_profile: paper
  backend: newton
  device: cpu
schedule:
  mode: prpd
  ladder: [70, 60]
  middle_target: 0.125     # one success among the iteration's 8 episodes moves to Δ60
  final_target: 0.25
  max_iterations: 20
  max_wall_s: 240
ppo:
  num_steps: 128
  num_epochs: 4
  num_mini_batches: 4
  learning_rate: 1.0e-3
transfer:
  q_hidden: [64, 64]
policy:
  arch: mlp
  hidden: [64, 64]
log:
  checkpoint_interval: 2
  eval_interval: 0
  tensorboard: false
  progress: true
