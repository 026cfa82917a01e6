# Excavation smoke run: under five minutes on the 2-core CPU machine, shifts resolution at least once.
# It exercises the whole pipeline (simulator, rollouts, PPO + Q, the shift with a frozen previous
# policy, alpha and the KL term, checkpoints, the policy file); it is too short to learn excavation.
# Measured (Newton, CPU, shared machine): Δ70 ~220 ms per step for 32 envs (~28 s per iteration of
# 32 x 128 samples), Δ60 ~330 ms per step. middle_target 0.0 moves to Δ60 after the first iteration
# (a random policy scores 0 % at Δ70); max_wall_s 200 leaves room for start-up and one overshooting
# iteration within the five minutes.
seed: 0
torch_threads: 1
env:
  task: excavation
  num_envs: 32
  dr_profile: paper
  backend: newton
  device: cpu
schedule:
  mode: prpd
  ladder: [70, 60]
  middle_target: 0.0
  final_target: 0.25
  max_iterations: 20
  max_wall_s: 200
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
