"""A training run on disk: the trainer's checkpoint, every episode in a log,
and the curriculum's stages. ROS-free; the learner node drives it.

    runs/NAME/checkpoint.pt    Trainer state after the last recorded episode, the run's
                               stages, and how many lines of each log it covers
    runs/NAME/checkpoint.prev.pt  the checkpoint before it, to roll a damaged one back to
    runs/NAME/episodes.jsonl   one line per episode, failed ones included
    runs/NAME/updates.jsonl    one line per DLPG update
    runs/NAME/*.jsonl.dropped  log lines a resume cut (past what the checkpoint covers)
    runs/NAME/events.jsonl     what happened to the run besides episodes: pauses, resumes (append only)
    runs/NAME/lock             held (flock) by the learner using the run; holds its pid

A run is resumed only when asked (`resume=True`), and only with the config and
stages it was started with. Every write is fsynced (the checkpoint before its
rename, the directory after), and the log lines are written before the
checkpoint that covers them: after a crash or a power cut, resuming cuts the
logs back to what the checkpoint covers, so log and checkpoint never disagree
(the lines cut are kept in NAME.dropped).

A checkpoint is checked before it is read: torch.save writes a zip archive
whose every entry carries a CRC-32, which torch.load does not verify. A
damaged, truncated or empty file is refused with its path and the reason, and
the refusal says how to roll back to checkpoint.prev.pt.
"""
from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import json
import math
import os
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from dlpg.trainer import DLPGConfig, Proposal, RolloutResult, Trainer
from snapbot_description import JointTable
from snapbot_episode.rewards import load_criteria, load_mirror_contexts, meets

# (context, profile, times, positions) -> a verdict with .safe, .outcome, .max_tilt (rad):
# snapbot_evaluation.shield.ModelShield, the sim computer's package, not a dependency.
Shield = Callable[[str, str, np.ndarray, np.ndarray], object]

LOGS = ('episodes.jsonl', 'updates.jsonl')


class RunRefused(ValueError):
    """The run directory cannot be used as asked; the message says why and what to do."""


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


PREVIOUS = 'checkpoint.prev.pt'


def zip_fault(path: Path) -> str:
    """Why a torch.save file is not whole ('' if every zip entry passes its CRC-32)."""
    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()
    except (OSError, EOFError, zipfile.BadZipFile, ValueError) as e:
        return f'not a whole checkpoint ({e or type(e).__name__}): truncated or damaged'
    return '' if bad is None else f'its entry {bad} fails its CRC-32 check: the file is damaged'


def read_checkpoint(path: str | Path) -> dict:
    """A checkpoint (or an exported policy), checked whole before torch reads it:
    every zip entry's CRC-32 (torch.load checks none, and read 2000 random
    bytes as weights with NaNs in them). Refused (RunRefused) with the path,
    the reason and, where the previous checkpoint is whole, how to roll back."""
    path = Path(path)
    reason = zip_fault(path)
    if not reason:
        try:
            return torch.load(path, weights_only=True)
        except Exception as e:  # noqa: BLE001 - whatever torch found wrong, refused the same way
            reason = f'torch cannot read it ({type(e).__name__}: {str(e)[:200]})'
    hint = ''
    prev = path.with_name(PREVIOUS)
    if path.name == 'checkpoint.pt' and prev.exists() and not zip_fault(prev):
        hint = (f'. The checkpoint before it is whole: roll back with `cp {prev} {path}` and resume '
                '(the episodes only the damaged one covered are cut, into episodes.jsonl.dropped)')
    raise RunRefused(f'{path}: {reason}{hint}')


def policy_file(run_dir: str | Path) -> Path | None:
    """Where a run directory's policy is: its checkpoint, else an exported
    policy.pt (Trainer.export_policy: a shipped policy, weights and config
    only); None if it holds neither."""
    return next((Path(run_dir) / n for n in ('checkpoint.pt', 'policy.pt') if (Path(run_dir) / n).exists()), None)


def read_policy(file: Path) -> Trainer:
    """A trainer from a checkpoint or an exported policy.pt."""
    state = read_checkpoint(file)
    return Trainer.from_state(state) if 'optimizer' in state else Trainer.from_exported(state)


def load_policy(run_dir: str | Path) -> Trainer:
    """The policy of a run directory (policy_file)."""
    file = policy_file(run_dir)
    if file is None:
        raise RunRefused(f'no checkpoint.pt or policy.pt in {run_dir} (train first, or point run_dir at a run)')
    return read_policy(file)


#: What shapes a policy and its trajectories: a policy fine-tuned from another must agree on these.
ARCHITECTURE = ('n_joints', 'n_anchors', 'period', 'periodic', 'length_ratio', 'n_contexts', 'latent_dim',
                'hidden', 'activation', 'algorithm')


def start_policy(path: str | Path) -> tuple[Trainer, Path]:
    """The policy a fine-tuning starts from, and the file it came from: a run
    directory (its checkpoint), a directory holding an exported policy.pt (a
    shipped one), or either file itself."""
    path = Path(path).resolve()
    if not path.exists():
        raise RunRefused(f'start_from: {path} does not exist (a run directory or a policy.pt)')
    file = policy_file(path) if path.is_dir() else path
    if file is None:
        raise RunRefused(f'start_from: no checkpoint.pt or policy.pt in {path}')
    return read_policy(file), file


def file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def recorded(run_dir: str | Path) -> dict:
    """What a run's checkpoint says it played: {'rate', 'repeats', 'profile' (of
    its last stage)}, each only where it is on record (an exported policy.pt,
    or a run from before these were recorded, has none of them)."""
    path = Path(run_dir) / 'checkpoint.pt'
    meta = read_checkpoint(path).get('run', {}) if path.exists() else {}
    out = {k: meta[k] for k in ('rate', 'repeats') if k in meta}
    if meta.get('stages'):
        out['profile'] = meta['stages'][-1][0]
    return out


def stages_from_params(p: dict, known_profiles=None) -> list[Stage]:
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
    unknown = [name for name in p['stage_profiles'] if known_profiles is not None and name not in known_profiles]
    if unknown:
        raise ValueError(f'stage_profiles {unknown} are not reward profiles (known: {sorted(known_profiles)})')
    return [Stage(str(a), int(b), c, d) for a, b, c, d in zip(p['stage_profiles'], p['stage_episodes'], *extra)]


@dataclass(frozen=True)
class Episode:
    """One episode to run: what the reward node needs, and the proposal to record."""

    proposal: Proposal
    context: str
    profile: str
    times: np.ndarray      # (N,) s, one cycle, from 0 (first point = last point)
    positions: np.ndarray  # (N, J) rad, joint-table order, within the limits


def fresh_run_dir(seed: int, root: str | Path = 'runs', now: float | None = None) -> Path:
    """The default directory of a new run, named by its start time and seed
    (runs/sim-YYYYmmdd-HHMMSS-seedN), so that a new run never lands in an old one."""
    return Path(root) / time.strftime(f'sim-%Y%m%d-%H%M%S-seed{int(seed)}', time.localtime(now))


def fsync_dir(path: Path) -> None:
    """Make a rename or a new file in `path` durable (POSIX: the directory entry)."""
    fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def append_line(path: Path, line: str) -> None:
    """Append one line and fsync it: the line is on disk before the checkpoint covering it."""
    new = not path.exists()
    with open(path, 'a') as f:
        f.write(line + '\n')
        f.flush()
        os.fsync(f.fileno())
    if new:
        fsync_dir(path.parent)


def save_atomic(state: dict, path: Path, previous: str | None = None) -> None:
    """torch.save to a temporary file, fsync it, rename it over `path`, fsync the
    directory: after a power cut `path` holds the old state or the new, never an
    empty or half-written file. With `previous`, the old file stays beside it
    under that name (a hard link renamed into place: there is no moment without
    `path`)."""
    tmp = path.with_name(path.name + '.tmp')
    with open(tmp, 'wb') as f:
        torch.save(state, f)
        f.flush()
        os.fsync(f.fileno())
    if previous and path.exists():
        link = path.with_name(previous + '.tmp')
        link.unlink(missing_ok=True)
        os.link(path, link)
        os.replace(link, path.with_name(previous))
    os.replace(tmp, path)
    fsync_dir(path.parent)


def count_lines(path: Path) -> int:
    """Complete (newline-terminated) lines of a log; 0 when it does not exist."""
    if not path.exists():
        return 0
    return path.read_bytes().count(b'\n')


def reconcile_log(path: Path, lines: int) -> int:
    """Cut a log back to its first `lines` complete lines (what the checkpoint covers):
    a line written just before a crash, with no checkpoint after it, is dropped, and
    so is a half-written one. Returns the number of lines dropped. A log shorter than
    the checkpoint says is damage this cannot repair: refused."""
    data = path.read_bytes() if path.exists() else b''
    have = data.count(b'\n')
    if have < lines:
        raise RunRefused(f'{path} has {have} lines but the checkpoint covers {lines}: '
                         'the log was truncated or replaced; the run cannot be resumed safely')
    end = 0
    for _ in range(lines):
        end = data.index(b'\n', end) + 1
    if end == len(data):
        return 0
    with open(path.with_name(path.name + '.dropped'), 'ab') as kept:  # cut, not lost
        kept.write(data[end:] if data.endswith(b'\n') else data[end:] + b'\n')
        kept.flush()
        os.fsync(kept.fileno())
    with open(path, 'r+b') as f:
        f.truncate(end)
        f.flush()
        os.fsync(f.fileno())
    return have - lines + (0 if data.endswith(b'\n') else 1)


class RunLock:
    """An exclusive flock on RUN_DIR/lock for as long as a learner uses the run.

    The kernel releases a flock when its holder dies, so the lock of a crashed
    learner (its pid still written in the file) is simply taken over; a live
    holder is named by pid in the refusal.
    """

    def __init__(self, run_dir: Path):
        self.path = Path(run_dir) / 'lock'
        f = open(self.path, 'a+')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.seek(0)
            holder = f.read().strip() or 'unknown'
            f.close()
            raise RunRefused(f'{run_dir} is in use by another learner (pid {holder}); '
                             'stop it, or choose another run_dir') from None
        f.seek(0)
        self.stale_pid = f.read().strip() or None   # a dead learner's, if any
        f.seek(0)
        f.truncate()
        f.write(f'{os.getpid()}\n')
        f.flush()
        os.fsync(f.fileno())
        self._file = f

    def release(self) -> None:
        if self._file is not None:
            self._file.close()   # closing the descriptor drops the flock
            self._file = None


def lock_holder(run_dir: Path) -> str | None:
    """The pid of the live learner that holds the run's lock, if one does (the lock is left as it was)."""
    path = Path(run_dir) / 'lock'
    if not path.exists():
        return None
    with open(path) as f:
        try:
            fcntl.flock(f, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return f.read().strip() or 'unknown'
    return None


def check_run_dir(run_dir: str | Path, resume: bool) -> dict | None:
    """What a learner would refuse about RUN_DIR before it trains in it: a run
    there and no resume, a resume and no run, logs of no run, a damaged
    checkpoint (RunRefused, why and what to do). The checkpoint when there is
    one to resume, else None. train_sim.sh asks this before it starts any node,
    so that a refused start starts nothing and touches no log."""
    run_dir = Path(run_dir)
    checkpoint = run_dir / 'checkpoint.pt'
    if not checkpoint.exists():
        if resume:
            raise RunRefused(f'resume: no checkpoint in {run_dir}; nothing to resume')
        stale = [n for n in LOGS if count_lines(run_dir / n)]
        if stale:
            raise RunRefused(f'{run_dir} holds {", ".join(stale)} but no checkpoint: '
                             'not a run this learner started; choose another run_dir')
        return None
    state = read_checkpoint(checkpoint)
    if not resume:
        raise RunRefused(f'{run_dir} already holds a run ({state["n_episodes"]} valid episodes); '
                         'resume it with resume:=true (train_sim.sh --resume), '
                         'or start a new run in another run_dir')
    return state


def main(argv: list[str] | None = None) -> int:
    """python -m dlpg_learner.run check RUN_DIR [--resume]: exit 2 with the reason if a
    learner would refuse it, or if a live learner holds it; exit 0 if it may start."""
    import argparse
    import sys
    ap = argparse.ArgumentParser(prog='python -m dlpg_learner.run', description=main.__doc__.splitlines()[0])
    ap.add_argument('command', choices=['check'])
    ap.add_argument('run_dir')
    ap.add_argument('--resume', action='store_true')
    args = ap.parse_args(argv)
    try:
        holder = lock_holder(Path(args.run_dir))
        if holder:
            raise RunRefused(f'{args.run_dir} is in use by another learner (pid {holder}); '
                             'stop it, or choose another run_dir')
        check_run_dir(args.run_dir, args.resume)
    except RunRefused as e:
        print(f'refused: {e}', file=sys.stderr)
        return 2
    return 0


def _config_mismatch(saved: dict, wanted: DLPGConfig) -> list[str]:
    a, b = dataclasses.asdict(DLPGConfig(**saved)), dataclasses.asdict(wanted)
    return [f'{k} {b[k]!r} (the run has {a[k]!r})' for k in a if a[k] != b[k]]


class TrainingRun:
    """A run directory opened for training (locked) or, `read_only`, for deploy.

    A directory that already holds a checkpoint is resumed only with
    `resume=True`, and only when its config and stages are the ones asked for;
    otherwise RunRefused says what differs. `resume=True` on a directory with
    no checkpoint is refused too (nothing to resume: a typo, most likely).
    """

    def __init__(self, run_dir: str | Path, config: DLPGConfig, stages: list[Stage],
                 contexts: list[str], table: JointTable, rate: float, repeats: int,
                 resume: bool = False, read_only: bool = False, start_from: str = ''):
        if config.n_joints != len(table) or config.n_contexts != len(contexts):
            raise ValueError(f'config has {config.n_joints} joints and {config.n_contexts} contexts; '
                             f'the robot has {len(table)} joints and {len(contexts)} contexts')
        if not stages or any(s.episodes < 1 for s in stages):
            raise ValueError('a run needs at least one stage of at least one episode')
        self.dir = Path(run_dir)
        self.stages, self.contexts, self.table, self.rate = list(stages), list(contexts), table, rate
        self.repeats = repeats
        self.start_from = str(Path(start_from).resolve()) if start_from else ''
        self.origin: dict | None = None   # the policy a fine-tuning started from: path, sha256, episodes
        self.checkpoint = self.dir / 'checkpoint.pt'
        self.read_only = read_only
        self.flying: dict[int, int] = {}   # proposal id: context index, proposed, not yet recorded
        self.falls = 0       # episodes of the run that ended in a fall
        self.shielded = 0    # proposals the model shield kept off the robot (next_episode), this process
        self.criteria = load_criteria()   # the gaits' (snapbot_episode), for RolloutResult.met
        self.lock: RunLock | None = None
        self.dropped_lines = 0   # log lines past the checkpoint, cut on resume
        self.timing: dict[str, float] = {}   # wall s of the last record(), by part
        self._unsaved: dict | None = None    # a checkpoint record() left to flush()
        if read_only:
            self.trainer = load_policy(self.dir)
            self.resumed = True
            return
        self.dir.mkdir(parents=True, exist_ok=True)
        self.lock = RunLock(self.dir)   # before looking: two learners never both pass the checks
        try:
            self._open(config, resume)
        except BaseException:
            self.close()
            raise

    def _open(self, config: DLPGConfig, resume: bool) -> None:
        state = check_run_dir(self.dir, resume)
        if state is None:
            self.trainer = Trainer.from_joint_table(config, self.table, mirror_contexts=load_mirror_contexts())
            if self.start_from:
                self._start_from_policy()
            first = self.stages[0]   # the first stage's exploration too, not the config's
            self.trainer.begin_stage(0, first.noise_std, first.prior_prob)
            self.resumed = False
            self.lines = dict.fromkeys(LOGS, 0)
            self._save()   # the run exists on disk from its first moment, stages and all
            return
        meta = state.get('run', {})
        diff = _config_mismatch(state['config'], config)
        asked = [dataclasses.astuple(s) for s in self.stages]
        if 'stages' in meta and [tuple(s) for s in meta['stages']] != asked:
            diff.append(f'stages {asked} (the run has {[tuple(s) for s in meta["stages"]]})')
        for name in ('rate', 'repeats'):
            if name in meta and meta[name] != getattr(self, name):
                diff.append(f'{name} {getattr(self, name)} (the run has {meta[name]})')
        origin = meta.get('start_from')
        if (origin or {}).get('path', '') != self.start_from:
            diff.append(f'start_from {self.start_from!r} (the run has {(origin or {}).get("path", "")!r})')
        self.origin = origin
        if diff:
            raise RunRefused(f'resume {self.dir}: asked for ' + '; '.join(diff)
                             + '. Resume with the run\'s own settings, or start a new run')
        self.lines = {name: int(meta.get(name, count_lines(self.dir / name))) for name in LOGS}
        for name in LOGS:
            self.dropped_lines += reconcile_log(self.dir / name, self.lines[name])
            check_log(self.dir / name)
        self.trainer = Trainer.from_state(state)
        self.falls = sum(e.get('outcome') == 'fall' for e in read_episodes(self.dir))
        self.resumed = True

    def _start_from_policy(self) -> None:
        """A new run that starts with another policy's weights (fine-tuning):
        the architecture, the joint limits and the mirror map must be the
        run's; the optimiser, the episodes and the schedule start afresh."""
        origin, file = start_policy(self.start_from)
        mine, theirs = dataclasses.asdict(self.trainer.cfg), dataclasses.asdict(origin.cfg)
        diff = [f'{k} {mine[k]!r} (the policy has {theirs[k]!r})' for k in ARCHITECTURE if mine[k] != theirs[k]]
        for name in ('lower', 'upper', 'home'):
            if not np.allclose(getattr(self.trainer, name), getattr(origin, name)):
                diff.append(f'joint {name} of the joint table (the policy was trained with others)')
        if self.trainer.mirror != origin.mirror:
            diff.append('the mirror map')
        if diff:
            raise RunRefused(f'start_from {file}: ' + '; '.join(diff) + '. Fine-tune a policy of this robot '
                             'and DLPG architecture, or train from scratch')
        self.trainer.policy.load_state_dict(origin.policy.state_dict())
        self.origin = {'path': self.start_from, 'file': str(file), 'sha256': file_sha256(file),
                       'episodes': origin.n_episodes}

    def close(self) -> None:
        """Write what is left to write and release the run directory (the process
        ending releases it too)."""
        if self.lock is not None:
            self.flush()
            self.lock.release()
            self.lock = None

    def _state(self) -> dict:
        """The checkpoint, with the stages and the log lines it covers."""
        meta = {'stages': [list(dataclasses.astuple(s)) for s in self.stages], 'rate': self.rate,
                'repeats': self.repeats, 'start_from': self.origin, **self.lines}
        return {**self.trainer.state_dict(), 'run': meta}

    def _save(self) -> None:
        save_atomic(self._state(), self.checkpoint, PREVIOUS)

    def flush(self) -> None:
        """Write the checkpoint of a record(defer_checkpoint=True), if one is left."""
        if self._unsaved is not None:
            t0 = time.perf_counter()
            state, self._unsaved = self._unsaved, None
            save_atomic(state, self.checkpoint, PREVIOUS)
            self.timing['checkpoint'] = time.perf_counter() - t0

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

    @property
    def in_flight(self) -> int:
        return len(self.flying)

    def can_propose(self) -> bool:
        """Room for another episode, counting those in flight (several workers):
        a run ends at its budget, not one episode per worker past it."""
        return self.stage_index(self.in_flight) is not None

    def next_episode(self, ready: Callable[[str], bool] | None = None, shield: Shield | None = None,
                     tries: int = 5) -> Episode:
        """The next episode to play. Its context is drawn from p(c), or, given
        ``ready`` (whether the robot could start a context where it stands),
        from those the batch still owes (Trainer.owed_contexts): of the ready
        ones the one owed most, so that a context the robot is seldom ready
        for is not left to the batch's end; if none is ready, from p(c).
        Each context keeps its share of every batch either way.

        ``shield`` (snapbot_evaluation.shield.ModelShield): a path from the
        policy is played on the model first; one the model judges unsafe is
        dropped (never played, nor learned from; events.jsonl says so) and
        another is drawn, ``tries`` at most, the last played whatever the
        model says. p0's paths are not shielded: they are the search's."""
        for k in range(tries):
            ep = self._draw(ready)
            if shield is None or ep.proposal.source != 'policy' or k == tries - 1:
                return ep
            verdict = shield(ep.context, ep.profile, ep.times, ep.positions)
            if verdict.safe:
                return ep
            self.flying.pop(ep.proposal.id, None)
            self.shielded += 1
            self.event('shielded', proposal=ep.proposal.id, context=ep.context, outcome=verdict.outcome,
                       max_tilt=None if math.isnan(verdict.max_tilt) else round(verdict.max_tilt, 4))
        return ep

    def _draw(self, ready: Callable[[str], bool] | None) -> Episode:
        i = self.stage_index(self.in_flight)
        if i is None:
            raise RuntimeError('the run is complete')
        if i != self.trainer.stage['index']:
            st = self.stages[i]
            self.trainer.begin_stage(i, st.noise_std, st.prior_prob)
        context = None
        if ready is not None:
            owed = self.trainer.owed_contexts(self.flying.values())
            here = [c for c in owed if ready(self.contexts[c])]
            most = max(map(here.count, here), default=0)
            context = int(self.trainer.rng.choice([c for c in here if here.count(c) == most] or owed))
        p = self.trainer.propose(context)
        self.flying[p.id] = p.context
        t, q = cycle(p.path, self.table, self.rate)
        return Episode(p, self.contexts[p.context], self.stages[i].profile, t, q)

    def deploy_trajectory(self, context: str) -> tuple[np.ndarray, np.ndarray]:
        """The policy's trajectory for a context, without exploration noise."""
        if context not in self.contexts:
            shown = context if len(context) <= 40 else f'{context[:40]}... ({len(context)} characters)'
            raise ValueError(f'unknown context {shown!r}; expected one of {self.contexts}')
        return policy_cycle(self.trainer, self.contexts.index(context), self.table, self.rate)

    def record(self, episode: Episode, reward: float, valid: bool, info: dict | None = None,
               defer_checkpoint: bool = False) -> dict | None:
        """Log the episode, learn from it if valid, checkpoint; the update's stats if one ran.

        defer_checkpoint: the checkpoint is taken now and written by flush()
        (the learner's, once the next episode is on its way: its 10 ms no
        longer hold the robot up). Nothing else may change the trainer until
        then; the next record() flushes first. Whatever happens in between,
        the log has no line the checkpoint on disk does not cover but this
        episode's, which a resume drops and runs again, as after a crash
        during a checkpoint's write."""
        if self.read_only or self.lock is None:
            raise RuntimeError(f'{self.dir} is not open for training')
        self.flush()
        self.flying.pop(episode.proposal.id, None)
        info = info or {}
        fall = info.get('outcome') == 'fall'
        t0 = time.perf_counter()
        stats = self.trainer.record(episode.proposal, RolloutResult(float(reward), bool(valid), group=episode.profile,
                                                                    fall=fall, met=self.met(episode.context, info)))
        t1 = time.perf_counter()
        line = {'time': time.time(), 'proposal': episode.proposal.id, 'context': episode.context,
                'profile': episode.profile, 'source': episode.proposal.source,
                'reward': float(reward), 'valid': bool(valid),
                'episodes_done': self.episodes_done, 'step': self.trainer.step, **info}
        self._append('episodes.jsonl', json.dumps(line))
        self.falls += fall
        if stats is not None:
            self._append('updates.jsonl', json.dumps(
                {k: v for k, v in stats.items() if isinstance(v, (int, float, str))}))
        t2 = time.perf_counter()
        if defer_checkpoint:
            self._unsaved = self._state()
        else:
            self._save()
        # Wall s of this record (profiling only, scripts/bench.sh bench_graph): the trainer
        # (an update every rollouts_per_update episodes), the log lines, the checkpoint
        # (deferred: taking it; flush() puts the writing's time here).
        self.timing = {'learn': t1 - t0, 'log': t2 - t1, 'checkpoint': time.perf_counter() - t2}
        return stats

    def met(self, context: str, info: dict) -> bool | None:
        """Whether an episode did what its context asks (the gait criteria, upright:
        the trainer's p(c)); None for one not scored whole (truncated, invalid) or
        without its measurement."""
        if info.get('outcome') == 'fall':
            return False
        if info.get('outcome') != 'valid' or not {'d_fwd', 'heading_change'} <= info.keys():
            return None
        return meets(context, self.criteria, float(info['d_fwd']), float(info['heading_change']))

    def _append(self, name: str, line: str) -> None:
        append_line(self.dir / name, line)
        self.lines[name] += 1

    def event(self, kind: str, **fields) -> None:
        """A line of events.jsonl: what happened besides episodes (a pause and
        its reasons, a resume). Not covered by the checkpoint: never cut."""
        append_line(self.dir / 'events.jsonl', json.dumps(
            {'time': time.time(), 'event': kind, 'episodes_done': self.episodes_done, **fields}))

    def status(self) -> dict:
        i = self.stage_index()
        return {'episodes_done': self.episodes_done, 'updates': self.trainer.step, 'falls': self.falls,
                'stage': i, 'profile': None if i is None else self.stages[i].profile,
                'episodes_total': sum(s.episodes for s in self.stages), 'done': i is None}


def parse_log(text: str) -> tuple[list[dict], list[int]]:
    """(the records of a JSON-lines log, the numbers of its lines that are none)."""
    records, bad = [], []
    for i, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except ValueError:
            record = None
        if isinstance(record, dict):
            records.append(record)
        else:
            bad.append(i)
    return records, bad


def check_log(path: Path) -> None:
    """Refuse to resume on a log with a line that is not a JSON record: the
    episodes the checkpoint covers are the run's record and must all read."""
    if path.exists():
        _, bad = parse_log(path.read_text(errors='replace'))
        if bad:
            raise RunRefused(f'{path}: line {bad[0]} is not a JSON record ({len(bad)} such lines); '
                             'the log is damaged; the run cannot be resumed safely')


def read_episodes(run_dir: str | Path, name: str = 'episodes.jsonl') -> list[dict]:
    """A run's log lines (episodes.jsonl, or evaluations.jsonl); also from NAME.gz
    (a run kept in the repository, docs/gaits/runs). A line that is not a JSON
    record (a damaged line, one cut by a crash) is skipped and named on stderr."""
    path = Path(run_dir) / name
    if path.exists():
        text = path.read_text(errors='replace')
    elif path.with_name(name + '.gz').exists():
        import gzip
        text = gzip.decompress(path.with_name(name + '.gz').read_bytes()).decode(errors='replace')
    else:
        return []
    records, bad = parse_log(text)
    if bad:
        import sys
        print(f'{path}: skipped {len(bad)} line(s) that are not JSON records: {bad[:5]}', file=sys.stderr)
    return records


if __name__ == '__main__':
    raise SystemExit(main())
