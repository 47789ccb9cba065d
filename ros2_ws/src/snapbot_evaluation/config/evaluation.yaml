# The evaluator: each context's policy trajectory (z = 0, no exploration)
# over several trials, each in a perturbed sim, judged by the criteria of
# snapbot_episode config/reward_profiles.yaml (load_evaluation adds them).
# Every context: no trial may fall (the reward node's fall_tilt).
trials: 5
# Trial 0 is the nominal sim; the others draw, uniformly, a scale of every
# geom's sliding friction and of every body's mass, and reset noise (rad, on
# the joints and the start heading).
friction_scale: [0.8, 1.2]
mass_scale: [0.8, 1.2]
reset_noise: 0.03
