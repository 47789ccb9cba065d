# learner_node parameters for fine-tuning (train_sim.sh --fine-tune FROM
# passes this file and start_from:=FROM): one stage of 100 valid episodes,
# 10 robot minutes at 6 s each, on the final stage's reward (the context's);
# no curriculum restart, small noise, no p0 (dlpg/config/dlpg.yaml, fine_tune,
# says why). -p after it overrides any of these.
/**:
  ros__parameters:
    dlpg_section: fine_tune
    stage_profiles: [curriculum_2]
    stage_episodes: [100]
    stage_noise_std: [0.05]
    stage_prior_prob: [0.0]
