# DLPG on gymnasium HalfCheetah-v5, the paper's section IV-A setup.
# `dlpg` holds DLPGConfig fields, `task` the gym_tasks.TaskConfig fields.
dlpg:
  n_joints: 6
  n_anchors: 20          # a joint, over one period; first = last (19 free)
  period: 0.3333333333333333
  periodic: true
  length_ratio: 0.083    # ~T/12 = 1.6 anchor gaps: smooth, K_a well conditioned (cond ~1e4)
  n_contexts: 1          # no context input in IV-A
  latent_dim: 32
  hidden: [128, 128]
  activation: softplus
  laplace_b: 1.0
  rollouts_per_update: 50
  prior_prob: 0.5
  prior_decay: 2.0
  prior_std: 0.5
  noise_std: 0.2
  noise_decay: 0.9
  noise_min: 0.05
  fall_shrink: 1.0                 # off: a gym rollout reports no falls
  fall_regrow: 1.25
  fall_floor: 0.1
  met_weight: 1.0                  # uniform p(c): one context, nothing judged
  met_window: 10
  lr: 0.001
  n_iters: 200
  batch_size: 128
  kl_weight: 0.3
  weight_transform: exp
  weight_temperature: 0.5
  reinforce_iters: 5               # 20 steps an update drifted out of the joint limits
  reinforce_likelihood: laplace    # DLPG's likelihood (paper: identical configuration)
  # Stated, not inherited from DLPGConfig's code or from dlpg.yaml (the
  # Snapbot's): the paper's comparison as the benchmark ran it.
  algorithm: dlpg                  # or reinforce, the baseline (--methods)
  top_fraction: 0.333              # rank weights only
  weights_per_context: true
  covariate_baseline: false
  covariate_ridge: 0.1
  mirror: false                    # no mirror map on the gym robots
  mirror_self_shift: 0.5
  seed: 0                          # the benchmark's --seeds set it per run
task:
  env_id: HalfCheetah-v5
  episode_seconds: 5.0
