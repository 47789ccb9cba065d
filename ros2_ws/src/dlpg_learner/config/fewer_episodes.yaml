# learner_node parameters for learning from scratch in fewer episodes
# (train_sim.sh --fewer-episodes passes this file): one stage of the Scratch
# profile, 600 valid episodes, DLPG's `fewer_episodes` section (dlpg/config/
# dlpg.yaml: an update every 15 episodes on the best fifth, a fall narrows
# its context's band) and the model shield. Measured through the graph on
# six seeds (docs/gaits.md, the model shield). -p after it overrides any of these.
/**:
  ros__parameters:
    dlpg_section: fewer_episodes
    stage_profiles: [scratch]
    stage_episodes: [600]
    shield: true
