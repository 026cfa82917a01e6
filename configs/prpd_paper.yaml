# PRPD with the paper's parameters (Table "Learning parameters of PRPD"; GPU-sized: 128 envs x 128 steps).
# Ladder Δ 70 -> 10 by ΔR = 10 mm, target success 0.95 at every rung, alpha optimised (eq. 7),
# c3 = 0.5 (distillation), c4 = 1 (Q loss), K = 64 minibatches x 8 epochs per iteration, gamma 0.99.
# The network is recurrent as in the paper (an LSTM actor-critic). Evaluation: 100 episodes at Δ10.
seed: 0
torch_threads: 0           # torch's default thread count
env:
  task: excavation
  num_envs: 128            # E: episodes per iteration (all envs finish together after T steps)
  dr_profile: paper
  backend: newton
  device: cuda
  workers: 1               # one simulator process: on a GPU the batch is parallel already
schedule:
  mode: prpd
  ladder: [70, 60, 50, 40, 30, 20, 10]
  middle_target: 0.95
  final_target: 0.95
  max_iterations: 3000
ppo:
  num_steps: 128           # T: one full episode per environment per iteration
  num_epochs: 8            # K = 64 x 8
  num_mini_batches: 64
  gamma: 0.99
  lam: 0.95
  clip: 0.2
  value_coef: 1.0
  entropy_coef: 0.0
  learning_rate: 3.0e-4
  lr_schedule: adaptive
  desired_kl: 0.01
  max_grad_norm: 1.0
transfer:
  alpha: opt               # or a constant: 0 (no transfer), 1 (always the previous policy), ...
  alpha0: 2.0
  c3: 0.5
  c4: 1.0
  kl_samples: 4
  q_samples: 4
  q_hidden: [256, 128]
policy:
  arch: lstm
  lstm_size: 128
  hidden: [256, 128]
  activation: elu
  init_std: 1.0
log:
  checkpoint_interval: 10
  eval_interval: 10        # every 10 iterations, 100 deterministic episodes at the finest resolution
  eval_episodes: 100
  tensorboard: true
  progress: true
