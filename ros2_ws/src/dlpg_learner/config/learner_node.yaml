# learner_node parameters (dlpg_learner). Defaults: the paper's curriculum on
# the simulation. Units: seconds, Hz.
/**:
  ros__parameters:
    mode: train                # train: Algorithm 1; deploy: play the policy for /snapbot/command
    # deploy: a command that arrives while a gait plays waits for it (a queue of
    # one). A further one is dropped (queue) or takes the waiting one's place
    # (replace: the latest wish plays next). Gaits start where the robot stands.
    on_busy: queue
    # checkpoint.pt, episodes.jsonl, updates.jsonl. '' = a new directory
    # runs/sim-YYYYmmdd-HHMMSS-seedN (under the working directory).
    run_dir: ''
    resume: false              # true: continue the run in run_dir (same config and stages); never implied
    # Fine-tuning: a new run that starts with another policy's weights (a run
    # directory, or a shipped policy.pt; same robot and DLPG architecture) and
    # learns on from there. '' = from scratch. config/fine_tune.yaml holds the
    # schedule that goes with it (docs/dlpg.md, fine-tuning).
    start_from: ''
    dlpg_config: ''            # '' = dlpg/config/dlpg.yaml
    dlpg_section: dlpg         # its section: dlpg (the paper's), fine_tune (fine-tuning's)
    seed: -1                   # of every random number of the run; -1 = the DLPG config's (dlpg.yaml: 0)
    # Curriculum (section IV-B-2): stage 1 rewards going forward, stage 2 the
    # context; the same policy carries over. One stage = learning from scratch.
    stage_profiles: [curriculum_1, curriculum_2]
    stage_episodes: [600, 600]  # valid episodes per stage
    # Exploration restarts at each stage (the band's std at the anchors,
    # normalised; p0's probability), then decays per update as in dlpg.yaml.
    # Without the restart stage 2 starts at the floor (0.05) and cannot find turns.
    # One value a stage; a shorter list repeats its last value.
    stage_noise_std: [0.2]
    stage_prior_prob: [0.5]    # p0's probability at each stage's start (stage_noise_std: the band's)
    repeats: 3                 # cycles of the 2 s trajectory per episode (6 s)
    rate: 20.0                 # Hz of trajectory points (paper: 20 Hz)
    # Rollout workers: namespaces of reward nodes ('' = /dlpg/run_episode,
    # 'w1' = /w1/dlpg/run_episode); episodes go to all of them at once.
    workers: ['']
    # Walk-back (train, with the reward node's reset: workspace; docs/graph.md,
    # walk-back): before each episode, a robot that stands where the next
    # episode could leave the camera's view walks back, one hand-written gait
    # cycle at a time, closed-loop on the pose each cycle ends at: turning to
    # a heading with room ahead, or towards the workspace's middle and there.
    # The view and the workspace are the reward node's (its parameters).
    # Deploy: the same before each gait but the first, from where the last left it.
    walk_back: false
    walk_back_reach: 0.5       # m ahead of the robot that must lie in view before a walking episode
    walk_back_turn_reach: 0.25 # m around the robot that must lie in view before a turn
    # Choose each episode's context from those the batch still owes (an even
    # share of each context in every batch), the ready one owed most where
    # the robot stands, and walk back only for it (a turn also with room
    # around it). Off: measured on 3 seeds, no less walking back, and turns
    # that learned worse (docs/graph.md, walk-back).
    context_from_place: false
    walk_back_heading: 0.4363  # rad (25 deg): facing the middle within this, walk; else turn
    walk_back_max_steps: 20    # gait cycles at most before an episode (16 from the worst corner); then the reset waits
    # The run's own gait walks back instead of the hand-written one once each
    # of its context's last N episodes from the policy met the gait criteria
    # (snapbot_episode config/reward_profiles.yaml) upright; until then, and
    # after one falls short again, the hand-written one. 0 = hand-written only.
    walk_back_own_after: 5
    episode_timeout: 120.0     # s for one episode, reset included; not counted while the operator is called
    max_failures_in_a_row: 20  # then stop: something is broken, not unlucky
    progress_period: 10.0      # s of wall time between progress lines (terminal and learner.log)
    # After every update, play the policy for each context in perturbed
    # in-process sims (config/evaluation.yaml) and append the verdict to
    # RUN_DIR/evaluations.jsonl. Sim training only; about 2 s an update.
    evaluate_every_update: false
    # The robot those sims are: a variant of snapbot_sim config/variants.yaml
    # (train_sim.sh --variant NAME sets it to the one trained on); '' = the model.
    evaluate_variant: ''
    # The model shield (train; docs/gaits.md, the model shield): each path from
    # the policy plays on the model (the MJCF, in-process) before the robot;
    # one that tips past shield_tilt there, or falls, is dropped, neither
    # played nor learned from, and another drawn (events.jsonl: shielded), at
    # most shield_tries, the last played whatever the model says. p0's paths
    # are not shielded. Needs snapbot_evaluation (MuJoCo) beside the learner.
    shield: false
    shield_tilt: 0.4363        # rad (25 deg): most upright episodes stay under 20 (reward_node.yaml's guard: 35)
    shield_tries: 5            # paths drawn at most for one episode; the last plays whatever the model says
    # Threads of torch's update (set once at start). One: on 2 cores the
    # update shares the machine with the sims, and two threads beside a busy
    # CPU took 3.5-3.9 times as long as one (scripts/bench.sh bench_update
    # --threads 1,2; docs/speed.md, Table 3). One also gives the same
    # weights whatever the machine's core count.
    torch_threads: 1
