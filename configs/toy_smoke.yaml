# PRPD on the toy heat-rod task (prpd_core/toy): the trainer's test bed and the docs example of PRPD on a
# non-excavation task. Resolution = grid cell size in mm (cost per step ~ resolution^-3). Seconds on a CPU.
seed: 0
env:
  task: toy
  num_envs: 64
  dr_profile: paper
schedule:
  mode: prpd
  ladder: [40, 20]
  middle_target: 0.7
  final_target: 0.8
  max_iterations: 150
ppo:
  num_steps: 32          # one 32-step episode per environment per iteration
  num_epochs: 4
  num_mini_batches: 4
  learning_rate: 1.0e-3
  entropy_coef: 0.0
transfer:
  alpha: opt
  alpha0: 2.0
  c3: 0.5
  c4: 1.0
  q_hidden: [64, 64]
policy:
  arch: mlp
  hidden: [64, 64]
  init_std: 0.5
log:
  checkpoint_interval: 10
  eval_interval: 10
  eval_episodes: 64
  tensorboard: false
  progress: false
