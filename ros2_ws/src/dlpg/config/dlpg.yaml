# DLPG for Snapbot (paper section IV-B). Keys are the fields of
# dlpg.trainer.DLPGConfig (each field's docstring says what it does);
# load with dlpg.trainer.load_config(). Units: seconds; anchors are
# normalised, joint = home + half_range * u, from the joint table's limits.
dlpg: &dlpg
  # The trajectory: 8 joints, 2 s, 10 anchors a joint, first = last (paper),
  # played 3 times (the repeat count is the rollout's business).
  n_joints: 8
  n_anchors: 10
  period: 2.0
  periodic: true
  # SE length scale = 0.125 * 2 s = 0.25 s, about one anchor gap (2 s / 9).
  # The paper's "1/(4T)" taken as seconds is longer than the period and
  # flattens the mean; we use a fraction of the period instead.
  length_ratio: 0.125
  # Policy: 2 hidden layers of 256 tanh (paper), z of 32, one-hot of 3 contexts
  # (turn_left, go_straight, turn_right), Laplace likelihood b = 1.
  n_contexts: 3
  latent_dim: 32
  hidden: [256, 256]
  activation: tanh
  laplace_b: 1.0
  # Algorithm 1: p0 with probability 0.5 exp(-step / 2), one update every 50 rollouts.
  algorithm: dlpg
  rollouts_per_update: 50
  prior_prob: 0.5
  prior_decay: 2.0
  # p0's std at its free anchors (normalised joint units). 0.3, not 0.5: on
  # the simulated Snapbot, seeds 0-2, 1200 episodes, the robot fell in 0-3 of
  # the first 200 episodes instead of 17-18, 5-10 of 1200 instead of 42-46,
  # and all three runs passed the evaluator (at 0.5, two of three): wide
  # random anchors throw a 1 kg robot over (docs/dlpg.md, choices).
  prior_std: 0.3
  # Exploration: the leveraged-GRP band around the decoded anchors: smooth
  # noise of std 0.2 (normalised) at the anchors, x0.9 per update, floor 0.05.
  noise_std: 0.2
  noise_decay: 0.9
  noise_min: 0.05
  # A fall while a policy path played narrows the band of its context (and
  # of its mirror image) x0.5, down to a tenth of the schedule's; each update
  # without one widens it x1.25 back. Off (1.0) in the default: measured only
  # with the fast setting (every 15, best fifth; docs/gaits.md), where it
  # kept falls within 1 % on seeds 0, 1, 3 and 4 and halved seed 2's.
  fall_shrink: 1.0
  fall_regrow: 1.25
  fall_floor: 0.1
  # p(c), line 4 of Algorithm 1: a context's weight is 1 less the share of its
  # last 10 policy episodes that met its gait criteria (reward_profiles.yaml),
  # at least met_weight. Off (1.0, uniform, the paper's) in the default.
  met_weight: 1.0
  met_window: 10
  # Update: Adam 1e-3, 200 minibatch steps of 128 on D_{step-1} U D_step.
  lr: 0.001
  n_iters: 200
  batch_size: 128
  # KL weight 0.3: 1 collapsed the posterior in an earlier HalfCheetah try;
  # 0.05 kept the KL up but let z ~ p(z) decode between modes (tests/dlpg).
  kl_weight: 0.3
  # Weights: by rank within each context (and profile): the best third,
  # falling linearly (weights.py; the paper's raw R cannot be used). Ranks
  # keep one outlier (a fall's fixed penalty, a tracking penalty) from
  # flattening everyone else's weights, as exp(z / 0.5) of the z-score did;
  # measured on seed 0 (docs/gaits.md): at 1200 episodes rank averaged 1036,
  # exp 708, and rank's go_straight walked 545 mm where exp's walked 343.
  weight_transform: rank
  weight_temperature: 0.5
  top_fraction: 0.333
  weights_per_context: true
  covariate_baseline: false       # weight by the reward less what the start state explains: off
  covariate_ridge: 0.1
  # Learn from every episode's left-right mirror image too (the robot is
  # symmetric; joints.yaml `mirror`, reward_profiles.yaml `mirror_contexts`):
  # a turn left mirrored is a turn right with the same reward, and going
  # straight, mirrored half a period later (a trot is its own mirror image
  # then), teaches the straight part of the gait. Without it go_straight
  # walked 343-545 mm but veered 40-50 degrees in every seed tried; with it,
  # straight within 5 degrees (docs/gaits.md). An extension of the paper.
  mirror: true
  mirror_self_shift: 0.5
  reinforce_iters: 5               # 20 steps an update drifted out of the joint limits
  reinforce_likelihood: laplace    # DLPG's likelihood (paper: identical configuration)
  seed: 0

# Fine-tuning a policy on a robot that is not the one it learned on (the
# learner's start_from, dlpg_learner config/fine_tune.yaml): the paper's
# settings but for what a policy that already walks needs. Small noise
# around it (0.05, the paper's floor, from the first episode): a gait near a
# good one, not a search of the whole space (on servos_weak, 3 seeds, 0.05
# passed 34 of 45 evaluator trials and fell 6 times in 300 episodes; 0.1, 7
# of 15 with 5 falls in 100; 0.2, 9 of 15 with 10; docs/dlpg.md). No p0: its random
# paths would undo the policy, not refine it. An update every 20 episodes, so
# that 100 robot episodes give 5 updates, not 2 (the first on 20 episodes of
# the starting policy, then on D_{step-1} U D_step as always).
fine_tune:
  <<: *dlpg
  rollouts_per_update: 20
  prior_prob: 0.0
  noise_std: 0.05

# Learning from scratch in fewer episodes (dlpg_learner config/fewer_episodes.yaml,
# train_sim.sh --fewer-episodes): an update every 15 episodes instead of 50
# (progress goes with updates, not episodes), on the best fifth instead of the
# best third, and a fall narrowing its context's band; with the learner's
# model shield and one stage of Scratch (docs/gaits.md, fewer episodes and
# the model shield). The paper's method otherwise.
fewer_episodes:
  <<: *dlpg
  rollouts_per_update: 15
  top_fraction: 0.2
  fall_shrink: 0.5
