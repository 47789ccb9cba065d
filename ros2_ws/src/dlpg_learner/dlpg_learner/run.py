"""A training run on disk: the trainer's checkpoint, every episode in a log,
and the curriculum's stages. ROS-free; the learner node drives it.

    runs/NAME/checkpoint.pt    Trainer state after the last recorded episode
    runs/NAME/episodes.jsonl   one line per episode, failed ones included
    runs/NAME/updates.jsonl    one line per DLPG update

A run that is stopped (Ctrl-C, a crash, a killed node) resumes from these
files: the checkpoint is written atomically after every recorded episode.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dlpg_learner.rewards import load_mirror_contexts
from dlpg_learner.trainer import DLPGConfig, Proposal, RolloutResult, Trainer
from snapbot_description import JointTable


def cycle(path, table: JointTable, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """One cycle of a GRP path at `rate`, clipped to the joint limits
    (the mean between anchors may overshoot them slightly)."""
    t, q = path.sample(rate, repeats=1)
    return t, table.clip(q)


def policy_cycle(trainer: Trainer, context: int, table: JointTable, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """The policy's trajectory for a context, without exploration noise: what deploy plays."""
    return cycle(trainer.deploy_path(context), table, rate)


@dataclass(frozen=True)
class Stage:
    """Train with `profile` until `episodes` valid episodes have been recorded in it.

    The exploration schedule (the band's std, p0's probability) starts again
    at each stage from `noise_std` and `prior_prob` (None: the DLPG config's)."""

    profile: str
    episodes: int
    noise_std: float | None = None
    prior_prob: float | None = None


def stages_from_params(p: dict) -> list[Stage]:
    """The curriculum from learner_node parameters: stage_profiles and stage_episodes
    have one entry a stage; stage_noise_std and stage_prior_prob one a stage, or
    fewer, the last repeated for the stages after it (none: the DLPG config's)."""
    n = len(p['stage_profiles'])
    extra = []
    for key in ('stage_noise_std', 'stage_prior_prob'):
        values = list(p.get(key) or [])
        if len(values) > n:
            raise ValueError(f'{key} {values} has more entries than there are stages ({n})')
        values = values + values[-1:] * (n - len(values))
        if any(not 0 <= v <= 1 for v in values):
            raise ValueError(f'{key} {values}: each value must be in [0, 1]')
        extra.append(values or [None] * n)
    if len(p['stage_episodes']) != n:
        raise ValueError(f"stage_profiles {p['stage_profiles']} needs one entry of stage_episodes each")
    return [Stage(str(a), int(b), c, d) for a, b, c, d in zip(p['stage_profiles'], p['stage_episodes'], *extra)]


@dataclass(frozen=True)
class Episode:
    """One episode to run: what the reward node needs, and the proposal to record."""

    proposal: Proposal
    context: str
    profile: str
    times: np.ndarray      # (N,) s, one cycle, from 0 (first point = last point)
    positions: np.ndarray  # (N, J) rad, joint-table order, within the limits


class TrainingRun:
    def __init__(self, run_dir: str | Path, config: DLPGConfig, stages: list[Stage],
                 contexts: list[str], table: JointTable, rate: float = 20.0):
        if config.n_joints != len(table) or config.n_contexts != len(contexts):
            raise ValueError(f'config has {config.n_joints} joints and {config.n_contexts} contexts; '
                             f'the robot has {len(table)} joints and {len(contexts)} contexts')
        if not stages or any(s.episodes < 1 for s in stages):
            raise ValueError('a run needs at least one stage of at least one episode')
        self.dir = Path(run_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.stages, self.contexts, self.table, self.rate = list(stages), list(contexts), table, rate
        self.checkpoint = self.dir / 'checkpoint.pt'
        self.in_flight = 0   # proposed, not yet recorded
        if self.checkpoint.exists():
            self.trainer = Trainer.load(self.checkpoint)
            self.resumed = True
        else:
            self.trainer = Trainer.from_joint_table(config, table, mirror_contexts=load_mirror_contexts())
            self.resumed = False

    @property
    def episodes_done(self) -> int:
        """Valid episodes recorded (failed ones do not count towards a stage)."""
        return self.trainer.n_episodes

    def stage_index(self, ahead: int = 0) -> int | None:
        """The stage of the episode after `ahead` more; None past the end of the run."""
        end = 0
        for i, s in enumerate(self.stages):
            end += s.episodes
            if self.episodes_done + ahead < end:
                return i
        return None

    def done(self) -> bool:
        return self.stage_index() is None

    def can_propose(self) -> bool:
        """Room for another episode, counting those in flight (several workers):
        a run ends at its budget, not one episode per worker past it."""
        return self.stage_index(self.in_flight) is not None

    def next_episode(self) -> Episode:
        i = self.stage_index(self.in_flight)
        if i is None:
            raise RuntimeError('the run is complete')
        self.in_flight += 1
        if i != self.trainer.stage['index']:
            st = self.stages[i]
            self.trainer.begin_stage(i, st.noise_std, st.prior_prob)
        p = self.trainer.propose()
        t, q = cycle(p.path, self.table, self.rate)
        return Episode(p, self.contexts[p.context], self.stages[i].profile, t, q)

    def deploy_trajectory(self, context: str) -> tuple[np.ndarray, np.ndarray]:
        """The policy's trajectory for a context, without exploration noise."""
        if context not in self.contexts:
            raise ValueError(f'unknown context {context!r}; expected one of {self.contexts}')
        return policy_cycle(self.trainer, self.contexts.index(context), self.table, self.rate)

    def record(self, episode: Episode, reward: float, valid: bool, info: dict | None = None) -> dict | None:
        """Log the episode, learn from it if valid, checkpoint; the update's stats if one ran."""
        self.in_flight = max(0, self.in_flight - 1)
        stats = self.trainer.record(episode.proposal, RolloutResult(float(reward), bool(valid),
                                                                    group=episode.profile))
        line = {'time': time.time(), 'proposal': episode.proposal.id, 'context': episode.context,
                'profile': episode.profile, 'source': episode.proposal.source,
                'reward': float(reward), 'valid': bool(valid),
                'episodes_done': self.episodes_done, 'step': self.trainer.step, **(info or {})}
        with open(self.dir / 'episodes.jsonl', 'a') as f:
            f.write(json.dumps(line) + '\n')
        if stats is not None:
            with open(self.dir / 'updates.jsonl', 'a') as f:
                f.write(json.dumps({k: v for k, v in stats.items()
                                    if isinstance(v, (int, float, str))}) + '\n')
        self.trainer.save(self.checkpoint)
        return stats

    def status(self) -> dict:
        i = self.stage_index()
        return {'episodes_done': self.episodes_done, 'updates': self.trainer.step,
                'stage': i, 'profile': None if i is None else self.stages[i].profile,
                'episodes_total': sum(s.episodes for s in self.stages), 'done': i is None}


def read_episodes(run_dir: str | Path) -> list[dict]:
    path = Path(run_dir) / 'episodes.jsonl'
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
