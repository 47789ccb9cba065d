"""Play a policy's gait for each context in perturbed sims and check it, ROS-free.

The trajectory is the one deploy plays (``run.policy_cycle``: z = 0, no
exploration), run by the reward node's EpisodeRunner on the simulator
in-process (``SimIO``), so a trial is scored, and a fall caught, exactly as
in training. Perturbations: config/evaluation.yaml; criteria: snapbot_episode's
config/reward_profiles.yaml (the learner judges its own walk-back gaits by them).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from dlpg_learner.run import policy_cycle
from snapbot_description import share_dir
from snapbot_episode.episode import EpisodeFailed, EpisodeRunner, EpisodeSettings
from snapbot_episode.rewards import load_criteria, meets
from snapbot_evaluation.sim_io import SimIO


def load_evaluation(path: str | Path | None = None) -> dict:
    """evaluation.yaml, with the gaits' criteria (snapbot_episode's) under 'criteria'."""
    path = Path(path) if path else share_dir('snapbot_evaluation') / 'config' / 'evaluation.yaml'
    with open(path) as f:
        return {**yaml.safe_load(f), 'criteria': load_criteria()}


@dataclass(frozen=True)
class Trial:
    context: str
    trial: int
    friction_scale: float
    mass_scale: float
    outcome: str
    d_fwd: float         # m
    heading_change: float  # rad
    d_total: float       # m
    max_tilt: float      # rad
    reward: float
    passed: bool
    message: str


def perturbed_sim(trial: int, cfg: dict, seed: int, robot: dict | None = None):
    """A SnapbotSim for one trial: nominal for trial 0, else scaled friction and
    mass. `robot`: sim parameters of a robot that is not the model (a variant,
    snapbot_sim config/variants.yaml); its friction and mass scales multiply
    the trial's."""
    from snapbot_sim.simulator import SnapbotSim
    robot = dict(robot or {})
    rng = np.random.default_rng([seed, trial])
    f = 1.0 if trial == 0 else float(rng.uniform(*cfg['friction_scale']))
    m = 1.0 if trial == 0 else float(rng.uniform(*cfg['mass_scale']))
    f *= robot.pop('friction_scale', [1.0])[0]
    m *= robot.pop('mass_scale', [1.0])[0]
    sim = SnapbotSim(reset_noise=0.0 if trial == 0 else float(cfg['reset_noise']), seed=seed * 1000 + trial,
                     friction_scale=(f, f), mass_scale=(m, m), **robot)
    sim.reset()  # the trial's reset noise, drawn after the construction's, as it always was
    return sim, f, m


def play_trial(sim, context: str, t, q, table, profile, settings: EpisodeSettings, repeats: int,
               criteria: dict):
    """One trial: the trajectory (t, q) through the episode path on ``sim``;
    returns (its Score, whether it meets the context's criteria without a fall).
    Raises EpisodeFailed if it could not be run."""
    s = EpisodeRunner(SimIO(sim), table, settings).run(profile, context, t, q, repeats).score
    return s, s.outcome == 'valid' and meets(context, criteria, s.measurement.d_fwd, s.measurement.heading_change)


def evaluate(trainer, contexts: list[str], table, profile, settings: EpisodeSettings,
             repeats: int, rate: float, cfg: dict | None = None, trials: int | None = None,
             seed: int = 0, robot: dict | None = None) -> list[Trial]:
    """Every context's policy gait over ``trials`` perturbed sims (of the robot
    `robot` describes, perturbed_sim)."""
    cfg = cfg or load_evaluation()
    n = int(cfg['trials'] if trials is None else trials)
    out = []
    for ci, context in enumerate(contexts):
        t, q = policy_cycle(trainer, ci, table, rate)
        for k in range(n):
            sim, f, m = perturbed_sim(k, cfg, seed, robot)
            try:
                s, ok = play_trial(sim, context, t, q, table, profile, settings, repeats, cfg['criteria'])
                out.append(Trial(context, k, f, m, s.outcome, s.measurement.d_fwd, s.measurement.heading_change,
                                 s.measurement.d_total, s.max_tilt, s.reward.total, ok, s.message))
            except EpisodeFailed as e:
                out.append(Trial(context, k, f, m, 'invalid', math.nan, math.nan, math.nan, math.nan,
                                 math.nan, False, str(e)))
            finally:
                sim.close()
    return out


def summary(trials: list[Trial]) -> dict:
    """Per context: means over trials, falls, and whether every trial passed."""
    out = {}
    for c in dict.fromkeys(t.context for t in trials):
        ts = [t for t in trials if t.context == c]
        out[c] = {'trials': len(ts), 'passed': sum(t.passed for t in ts), 'pass': all(t.passed for t in ts),
                  'falls': sum(t.outcome == 'fall' for t in ts),
                  'd_fwd': float(np.nanmean([t.d_fwd for t in ts])),
                  'heading_change_deg': float(np.degrees(np.nanmean([t.heading_change for t in ts]))),
                  'd_total': float(np.nanmean([t.d_total for t in ts])),
                  'max_tilt_deg': float(np.degrees(np.nanmax([t.max_tilt for t in ts])))}
    return out


def table_text(trials: list[Trial]) -> str:
    rows = ['context      trial fric  mass  outcome  d_fwd mm  turn deg  path mm  tilt deg  pass']
    for t in trials:
        rows.append(f'{t.context:<12} {t.trial:>5} {t.friction_scale:4.2f}  {t.mass_scale:4.2f}  {t.outcome:<7} '
                    f'{1000 * t.d_fwd:>9.0f} {math.degrees(t.heading_change):>9.1f} {1000 * t.d_total:>8.0f} '
                    f'{math.degrees(t.max_tilt):>9.1f}  {"yes" if t.passed else "NO"}')
    for c, s in summary(trials).items():
        rows.append(f'{c}: {s["passed"]}/{s["trials"]} passed, {s["falls"]} falls, d_fwd {1000 * s["d_fwd"]:.0f} mm, '
                    f'turn {s["heading_change_deg"]:.0f} deg' + ('  PASS' if s['pass'] else '  FAIL'))
    return '\n'.join(rows)


def evaluate_run(run, profiles: dict, settings: EpisodeSettings,
                 cfg: dict | None = None, trials: int | None = None, variant_name: str = '') -> dict:
    """Evaluate a TrainingRun's current policy (its rate, repeats and last stage's profile) and append
    the summary to RUN_DIR/evaluations.jsonl, so the episode at which each
    criterion first held is on record. ``variant_name``: played on that robot
    (snapbot_sim config/variants.yaml; '' = the model), as a run trained on it."""
    import json
    from snapbot_sim.variants import variant
    profile = profiles[run.stages[-1].profile]
    robot = variant(variant_name) if variant_name else None
    result = evaluate(run.trainer, run.contexts, run.table, profile, settings, run.repeats, run.rate, cfg, trials,
                      robot=robot)
    line = {'episodes': run.episodes_done, 'updates': run.trainer.step, 'summary': summary(result),
            **({'variant': variant_name} if variant_name else {})}
    with open(run.dir / 'evaluations.jsonl', 'a') as f:
        f.write(json.dumps(line) + '\n')
    return line
