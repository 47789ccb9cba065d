"""learner_node: DLPG (Algorithm 1) over the node graph, or the learned policy on command.

train: propose episodes, send them to every worker's /dlpg/run_episode at
once, record the rewards, update every N episodes, checkpoint after each
episode (run.py; written while the next episode plays); a failed episode is
logged, not learned from. deploy: for each std_msgs/String on
/snapbot/command (turn_left | go_straight | turn_right), play the policy's
trajectory for it from where the robot stands (no reset); a command that
arrives during a gait waits in a queue of one (`on_busy`). Progress:
/dlpg/status (JSON). One learner a graph: each says who it is on /dlpg/status,
and the one that started later stops (exit 2) before it sends an episode.
Parameters: config/learner_node.yaml (settings.LearnerSettings); what shapes
the run is read-only.

| endpoint | type | role |
| --- | --- | --- |
| [workers] dlpg/run_episode | snapbot_interfaces/RunEpisode | clients: one a worker (W/dlpg/run_episode) |
| dlpg/status | std_msgs/String | published: the run's progress (JSON), a wall second; subscribed: another learner's |
| snapbot/command | std_msgs/String | subscribed in deploy: turn_left, go_straight, turn_right |
| diagnostics | diagnostic_msgs/DiagnosticArray | subscribed in train: an ERROR (a servo too hot, the battery low) pauses it |
| [workers] reward node's get_parameters | rcl_interfaces/GetParameters | client with walk_back: its view and workspace |
| snapbot/operator | snapbot_interfaces/OperatorCall | subscribed in train (latched): logged and counted; published for a hold a person must clear |

walk_back: before each episode, a robot left standing where the next episode
could leave the camera's view walks back (context_from_place: the episode's
context is first chosen among those the batch still owes, one with room
where the robot stands if any), one gait cycle a request
(RunEpisode walk_back, from where it stands: hand-written, or the run's own
once its recent episodes pass the gait criteria), closed-loop on the pose
each cycle ends at (snapbot_episode.walk_back); each walk-back is a line
of RUN_DIR/events.jsonl with its steps and robot time, never an episode.
In deploy the same before each gait but the first (it knows where the robot
stands from the last reply), in the log only.
"""
import importlib
import json
import math
import os
import threading
import time
import uuid
from dataclasses import replace

import rclpy
import torch
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from snapbot_interfaces.msg import OperatorCall
from snapbot_interfaces.srv import RunEpisode
from std_msgs.msg import String

from dlpg.trainer import load_config
from dlpg_learner.holds import Holds, advice, needs_person
from dlpg_learner.progress import Progress
from dlpg_learner.run import TrainingRun, fresh_run_dir, policy_cycle, read_episodes, stages_from_params
from dlpg_learner.settings import LearnerSettings
from snapbot_description import gaits, load_joint_table
from snapbot_episode.episode import LOG_FIELDS
from snapbot_episode.rewards import load_contexts, load_criteria, load_reward_profiles
from snapbot_episode.settings import RewardSettings
from snapbot_episode.walk_back import OwnGaits, WalkBack
from snapbot_ros.floor_pose import floor_pose
from snapbot_ros.node_main import run_node
from snapbot_ros.node_parameters import ParameterSettings
from snapbot_ros.operator import OPERATOR_QOS, OPERATOR_TOPIC
from snapbot_ros.ready import get_parameters_of, wait_answered
from snapbot_ros.trajectory_server import trajectory_msg


#: s a learner listens on /dlpg/status for an earlier one before its first episode (status: 1 Hz).
ALONE_AFTER = 2.5
#: The reward node's parameters a walk-back needs (the robot's view may be the user's).
WALK_BACK_GEOMETRY = ('view', 'view_margin', 'workspace')


def seen(pose) -> bool:
    """Whether a reply's pose was measured (the reward node leaves an unseen one unstamped)."""
    return bool(pose.header.stamp.sec or pose.header.stamp.nanosec)


def standing(result) -> tuple[float, float, float] | None:
    """Where a RunEpisode reply left the robot, if it still stands in view: the
    end pose (x, y, yaw); None after a fall, a walk out of view, or no reply."""
    if result is None or not result.success:
        return None
    r = result.result
    return floor_pose(r.end_pose) if seen(r.end_pose) and r.outcome != 'fall' and not r.truncated else None


def moved(result) -> float:
    """m from where an episode started to where it ended (nan unless both were seen)."""
    r = result.result
    if not (seen(r.start_pose) and seen(r.end_pose)):
        return math.nan
    (x0, y0, _), (x1, y1, _) = floor_pose(r.start_pose), floor_pose(r.end_pose)
    return math.hypot(x1 - x0, y1 - y0)


class LearnerNode(Node):
    def __init__(self):
        super().__init__('learner')
        # Read where used (self.p['name']): on_busy, episode_timeout,
        # max_failures_in_a_row and evaluate_every_update apply at once.
        self.p = ParameterSettings(self, LearnerSettings)
        p = self.p.value.as_dict()
        torch.set_num_threads(p['torch_threads'])
        self.profiles = load_reward_profiles()
        self.episode_settings = RewardSettings.from_values().episode_settings()
        stages = stages_from_params(p, self.profiles)
        self.table = load_joint_table()
        config = load_config(p['dlpg_config'] or None, p['dlpg_section'],
                             **({'seed': p['seed']} if p['seed'] >= 0 else {}))
        deploy = p['mode'] == 'deploy'
        run_dir = p['run_dir'] or str(fresh_run_dir(config.seed))
        self.run = TrainingRun(run_dir, config, stages, load_contexts(), self.table, p['rate'], p['repeats'],
                               resume=p['resume'], read_only=deploy, start_from=p['start_from'])
        if self.run.origin and not self.run.resumed:
            self.get_logger().info(f"fine-tuning from {self.run.origin['file']} "
                                   f"({self.run.origin['episodes']} episodes)")
        if self.run.lock is not None and self.run.lock.stale_pid:
            self.get_logger().info(f'took over the lock of pid {self.run.lock.stale_pid} (no longer running)')
        if self.run.dropped_lines:
            self.get_logger().warning(f'dropped {self.run.dropped_lines} log line(s) past the checkpoint '
                                      '(written just before the last stop; the episode runs again)')
        self.lock = threading.Lock()
        group = ReentrantCallbackGroup()
        self.status_pub = self.create_publisher(String, 'dlpg/status', 10)
        # Who this learner is, for the others on the graph: the later of two stops.
        self.me = {'learner': uuid.uuid4().hex, 'started': time.time(), 'run_dir': run_dir, 'mode': p['mode']}
        self.alone = threading.Event()   # set once no earlier learner spoke for ALONE_AFTER s
        self.exit_code = 0
        self.create_subscription(String, 'dlpg/status', self.on_status, 10, callback_group=group)
        self.warned: set[str] = set()
        alone = threading.Timer(ALONE_AFTER, self.alone.set)
        alone.daemon = True
        alone.start()
        self.clients_ = [self.create_client(RunEpisode, f'/{w.strip("/")}/dlpg/run_episode' if w else 'dlpg/run_episode',
                                            callback_group=group) for w in p['workers']]
        self.answered: set[str] = set()   # reward nodes that have answered a probe (snapbot_ros.ready)
        self.called = False   # an operator call is open (snapbot/operator)
        self.probes: dict = {}
        # A heartbeat for whoever watches: once a wall second, also under sim
        # time (in ROS time at 50x it was 50 a second). The learner keeps no
        # time of the sim's: its episode_timeout is a wait for a reply.
        self.create_timer(1.0, self.publish_status, callback_group=group,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"{p['mode']} in {run_dir}, {torch.get_num_threads()} torch thread(s)"
                               + (f' (resumed at {self.run.episodes_done} episodes)' if self.run.resumed else ''))
        self.walks: dict[str, WalkBack] = {}   # a worker's, from its reward node's parameters
        self.stands: dict[str, tuple | None] = {}   # a worker's robot, as its last reply left it
        self.walk_gaits = gaits.walk_back(rate=p['rate'], table=self.table)
        # Deploy walks back with the hand-written gaits only (no episodes to judge its own by).
        self.own = OwnGaits(load_criteria(), 0 if deploy else p['walk_back_own_after'], p['repeats'])
        if p['mode'] == 'deploy':
            self.commands = threading.Condition()
            self.pending: tuple | None = None   # (command, times, positions): the queue of one
            # One at a time, in arrival order: in the reentrant group two commands sent
            # back to back were taken by two threads and could be queued the other way round.
            self.create_subscription(String, 'snapbot/command', self.on_command, 10,
                                     callback_group=MutuallyExclusiveCallbackGroup())
            threading.Thread(target=self.player, daemon=True).start()
        else:
            self.failures, self.active = 0, len(self.clients_)
            self.holds, self.paused = Holds(), False
            for e in read_episodes(run_dir)[-50:] if self.run.resumed else []:
                self.own.add(e['context'], e['source'], e.get('outcome', ''), e.get('d_fwd', 0.0),
                             e.get('heading_change', 0.0), e.get('d_moved', math.nan))
            self.create_subscription(DiagnosticArray, 'diagnostics', self.on_diagnostics, 10, callback_group=group)
            self.operator_pub = self.create_publisher(OperatorCall, OPERATOR_TOPIC, OPERATOR_QOS)
            self.create_subscription(OperatorCall, OPERATOR_TOPIC, self.on_operator, OPERATOR_QOS,
                                     callback_group=group)
            self.progress = Progress(self.run.status(), self.p['progress_period'])
            # The model shield (snapbot_evaluation: MuJoCo beside the learner, LearnerSettings checks).
            self.shield = (importlib.import_module('snapbot_evaluation.shield').ModelShield(
                p['shield_tilt'], self.episode_settings, self.profiles, p['repeats'], self.table)
                if p['shield'] else None)
            self.finished = False
            for c in self.clients_:
                threading.Thread(target=self.worker, args=(c,), daemon=True).start()

    # --- train -------------------------------------------------------------
    def on_diagnostics(self, msg: DiagnosticArray):
        """The robot's reports: every ERROR holds the next episode back, by reporter."""
        by_source: dict[str, list[str]] = {}
        for st in msg.status:
            source = st.name.split(':', 1)[0]
            by_source.setdefault(source, [])
            if st.level == DiagnosticStatus.ERROR:
                by_source[source].append(f'{st.name}: {st.message}')
        for source, reasons in by_source.items():
            self.holds.report(source, reasons)

    def on_operator(self, msg: OperatorCall):
        """A call for the person at the robot: in the terminal and RUN/events.jsonl, counted."""
        if msg.source == 'learner':
            return   # this node's own (wait_for_holds said it)
        self.called = msg.needed   # the reward node waits for the person: so does its reply
        if msg.needed:
            self.get_logger().warning(f'operator needed ({msg.reason}): {msg.what_to_do}')
        else:
            self.get_logger().info(f'operator call ({msg.reason}) over after {msg.waited:.0f} s: {msg.how}')
        with self.lock:
            self.progress.operator(msg.needed, msg.waited)
            self.run.event('operator_call' if msg.needed else 'operator_over', reason=msg.reason, source=msg.source,
                           **({'what_to_do': msg.what_to_do} if msg.needed else {'how': msg.how, 'waited': msg.waited}))

    def wait_for_holds(self):
        """Before an episode: while the robot reports an error (a servo too hot,
        the battery low), wait, saying so once, and go on by itself once clear."""
        reasons = self.holds.reasons()
        if not reasons:
            return
        with self.lock:
            first, self.paused = not self.paused, True
        person = [r for r in reasons if needs_person(r)]
        if first:
            self.get_logger().warning('paused before the next episode: ' + '; '.join(
                f'{r} ({advice(r)})' for r in reasons))
            with self.lock:
                self.run.event('pause', reasons=reasons)
                self.progress.operator(bool(person), 0.0)
            if person:
                self.operator_pub.publish(OperatorCall(
                    stamp=self.get_clock().now().to_msg(), needed=True, reason='hold', source='learner',
                    what_to_do='; '.join(f'{r}: {advice(r)}' for r in person)))
        t0 = time.monotonic()
        while rclpy.ok() and not self.exit_code and not self.holds.wait_clear(1.0):
            pass
        with self.lock:
            if self.paused:
                self.paused = False
                waited = time.monotonic() - t0
                self.get_logger().info(f'resumed after a pause of {waited:.0f} s')
                self.run.event('resume', paused=waited)
                if person:
                    self.progress.operator(False, waited)
                    self.operator_pub.publish(OperatorCall(stamp=self.get_clock().now().to_msg(), needed=False,
                                                           reason='hold', source='learner', how='resumed',
                                                           waited=waited))

    def worker(self, client):
        self.alone.wait()   # no episode before another learner on the graph had its say
        while rclpy.ok() and not self.exit_code:
            self.wait_for_holds()
            ready = self.ready_here(client)
            with self.lock:
                if self.run.done() or self.failures >= self.p['max_failures_in_a_row']:
                    break
                ep = (self.run.next_episode(ready, self.shield, self.p['shield_tries'])
                      if self.run.can_propose() else None)
            if ep is None:  # the last episodes are in flight elsewhere; one may still fail
                time.sleep(0.1)
                continue
            if self.p['walk_back']:   # context_from_place off: room for any context (the draw did not look)
                self.walk_back(client, ep.context if self.p['context_from_place'] else None)
                if self.exit_code or not rclpy.ok():
                    break
            sent = self.send(client, ep.context, ep.times, ep.positions, ep.profile)
            with self.lock:
                self.run.flush()   # the last episode's checkpoint, while this one plays
            result = self.receive(client, sent)
            self.stands[client.srv_name] = standing(result)
            with self.lock:
                valid = result is not None and result.success and result.result.valid
                reward = result.result.reward if valid else 0.0
                message = 'no answer' if result is None else result.message
                self.failures = 0 if valid else self.failures + 1
                backoff = min(5.0, 0.1 * 2 ** self.failures) if not valid else 0.0
                info = ({**{k: getattr(result.result, k) for k in LOG_FIELDS}, 'd_moved': moved(result)}
                        if valid else {'outcome': 'invalid', 'message': message})
                stats = self.run.record(ep, reward, valid, info, defer_checkpoint=True)
                if valid:
                    self.own.add(ep.context, ep.proposal.source, info['outcome'], info['d_fwd'],
                                 info['heading_change'], info['d_moved'])
                self.progress.add(valid, reward, info.get('outcome', ''), result.result.duration if valid else 0.0)
                if self.progress.due():
                    self.get_logger().info(self.progress.line(self.run.status()))
                if stats is not None:
                    self.get_logger().info(f"update {stats['step']}: mean reward {stats['reward_mean']:.1f}, "
                                           f"max {stats['reward_max']:.1f}")
                    if self.p['evaluate_every_update']:
                        self.evaluate()
            self.publish_status()
            if backoff:
                with self.lock:
                    self.run.flush()
                time.sleep(backoff)  # a broken graph is not hammered with requests
        self.finish()

    def ready_here(self, client):
        """context_from_place: whether the robot, where it stands, is ready for a
        context (any, before its pose or the view is known); else None: a context at random."""
        if not (self.p['walk_back'] and self.p['context_from_place']):
            return None
        pose, walk = self.standing_in(client)
        return (lambda context: True) if pose is None or walk is None else (lambda context: walk.ready(*pose, context))

    def standing_in(self, client) -> tuple[tuple | None, WalkBack | None]:
        """Where the robot of a worker stands (its last reply's end pose) and
        the worker's WalkBack, asked for once the robot has been seen."""
        pose = self.stands.get(client.srv_name)
        return pose, self.walks.get(client.srv_name) or (self.walk_geometry(client) if pose is not None else None)

    def walk_back(self, client, context):
        """Before an episode of ``context`` (None: any): walk the robot to where it stays in view,
        a gait cycle a request, closed-loop on the pose each ends at. Stops when
        it stands ready, after walk_back_max_steps, or once the robot is not
        seen standing; the reward node's reset then waits as without it.
        Deploy: before each gait but the first (no pose yet), logged only
        (the run directory is read-only)."""
        name = client.srv_name
        pose, walk = self.standing_in(client)
        if pose is None or walk is None or walk.ready(*pose, context):
            return
        cycles, own = self.walk_cycles()
        walk = replace(walk, turn_step=self.own.turn_step([c for c in own if c in walk.turns]))
        start, steps, robot_time, failed = pose, [], 0.0, ''
        while rclpy.ok() and not self.exit_code and len(steps) < self.p['walk_back_max_steps']:
            gait = walk.step(*pose, context)
            if gait is None:
                break
            t, q = cycles[gait]
            result = self.call(client, gait, t, q, self.p['stage_profiles'][-1], skip_reset=True,
                               walk_back=True, repeats=1)
            steps.append(gait)
            if result is not None and result.success:
                robot_time += result.result.duration
            pose = standing(result)
            if pose is None:
                failed = 'no answer' if result is None else (result.message or f'ended {result.result.outcome}')
                break
        self.stands[name] = pose
        if not steps:
            return
        ready = pose is not None and walk.ready(*pose, context)
        self.get_logger().info(
            f'walked back {len(steps)} gait cycles ({robot_time:.0f} s of robot time'
            + (f"; the run's own {', '.join(own)}" if own else '') + '): '
            + ('ready' if ready else f'not ready ({failed or "out of steps"}); the reset waits for it'))
        if self.p['mode'] == 'deploy':
            return
        with self.lock:
            self.progress.walked(len(steps), robot_time)
            self.run.event('walk_back', context=context, steps=steps, robot_time=robot_time, start=list(start),
                           end=list(pose) if pose is not None else None, ready=ready, own=own,
                           **({'failed': failed} if failed else {}))

    def walk_cycles(self) -> tuple[dict, list[str]]:
        """A cycle a context to walk back with: the policy's (no exploration) for
        each context whose own gait passes (OwnGaits), else the hand-written
        one; and which are the policy's."""
        own = [c for c in self.walk_gaits if self.own.passing(c)]
        with self.lock:
            mine = {c: policy_cycle(self.run.trainer, self.run.contexts.index(c), self.table, self.p['rate'])
                    for c in own}
        return {**self.walk_gaits, **mine}, own

    def walk_geometry(self, client) -> WalkBack | None:
        """The WalkBack of a worker: its reward node's view and workspace (the
        robot's graph sets its own), with this node's reach; None if unanswered."""
        reply = wait_answered(get_parameters_of(self, client.srv_name, WALK_BACK_GEOMETRY),
                              self.p['episode_timeout'], self.context.ok)
        if reply is None:
            return None
        values = dict(zip(WALK_BACK_GEOMETRY, (parameter_value_to_python(v) for v in reply.values)))
        reward = RewardSettings.from_values({k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})
        walk = WalkBack(tuple(reward.view), reward.view_margin, tuple(reward.workspace), self.p['walk_back_reach'],
                        self.p['walk_back_heading'], turn_reach=self.p['walk_back_turn_reach'])
        self.walks[client.srv_name] = walk
        self.get_logger().info(f'walk-back on {client.srv_name}: view {[round(v, 3) for v in walk.view]} m, '
                               f'workspace {list(walk.workspace)} m, reach {walk.reach} m, turns {walk.turn_reach} m')
        return walk

    def evaluate(self):
        """The evaluator on an in-process sim (sim training only): RUN_DIR/evaluations.jsonl.
        snapbot_evaluation is the sim computer's package, not a dependency of the
        learner's: LearnerSettings refuses evaluate_every_update without it."""
        evaluate_run = importlib.import_module('snapbot_evaluation.evaluate').evaluate_run
        line = evaluate_run(self.run, self.profiles, self.episode_settings, variant_name=self.p['evaluate_variant'])
        self.get_logger().info('evaluation: ' + ', '.join(
            f"{c} {v['passed']}/{v['trials']}" for c, v in line['summary'].items()))

    def finish(self):
        """The last worker to stop ends the node (and so the training script)."""
        with self.lock:
            self.run.flush()
            self.active -= 1
            if self.active > 0:
                return
            self.finished = True
            complete = self.run.done()
            if self.failures >= self.p['max_failures_in_a_row']:
                self.get_logger().error(f'{self.failures} failed episodes in a row: stopping')
            self.get_logger().info(self.progress.summary(self.run.status(), str(self.run.dir), complete))
        self.publish_status()
        rclpy.try_shutdown()

    # --- deploy ------------------------------------------------------------
    def on_command(self, msg: String):
        """Queue the command's gait: one waits while another plays; a third is dropped
        (on_busy: queue) or takes the waiting one's place (on_busy: replace)."""
        try:
            t, q = self.run.deploy_trajectory(msg.data)
        except ValueError as e:
            self.get_logger().error(f'{e}: ignored')
            return
        with self.commands:
            if self.pending is not None:
                if self.p['on_busy'] == 'queue':
                    self.get_logger().warning(f'busy: {msg.data!r} dropped ({self.pending[0]!r} is queued)')
                    return
                self.get_logger().info(f'{self.pending[0]!r} replaced by {msg.data!r}')
            self.pending = (msg.data, t, q)
            self.commands.notify()

    def player(self):
        """Plays queued gaits one at a time, each from where the robot stands."""
        self.alone.wait()
        while rclpy.ok() and not self.exit_code:
            with self.commands:
                if not self.commands.wait_for(lambda: self.pending is not None, timeout=0.5):
                    continue
                (command, t, q), self.pending = self.pending, None
            self.get_logger().info(f'playing {command!r}')
            if not self.clients_[0].service_is_ready():
                self.get_logger().warning(
                    f"no reward node on {self.clients_[0].srv_name} yet: waiting up to {self.p['episode_timeout']:g} s. "
                    'Is the graph running on this ROS_DOMAIN_ID (scripts/start_graph.sh)?')
            if self.p['walk_back']:
                self.walk_back(self.clients_[0], command)
            result = self.call(self.clients_[0], command, t, q, self.p['stage_profiles'][-1], skip_reset=True)
            self.stands[self.clients_[0].srv_name] = standing(result)
            if result is None:
                self.get_logger().warning(
                    f"{command}: not played: no reward node answered on {self.clients_[0].srv_name} within "
                    f"{self.p['episode_timeout']:g} s. What to do: start the graph (scripts/start_graph.sh robot "
                    '--calibration FILE, or sim) on this ROS_DOMAIN_ID')
            elif not result.success:
                self.get_logger().warning(f'{command}: not played or not scored: {result.message}')
            else:
                r = result.result
                self.get_logger().info(f'{command}: reward {r.reward:.1f}, {r.outcome}, d_fwd {1000 * r.d_fwd:.0f} mm, '
                                       f'turned {math.degrees(r.heading_change):+.0f} deg')

    # --- helpers -----------------------------------------------------------
    def call(self, client, context, times, positions, profile, skip_reset=False, walk_back=False, repeats=None):
        """RunEpisode, or None when no reward node answers in time."""
        return self.receive(client, self.send(client, context, times, positions, profile, skip_reset, walk_back,
                                              repeats))

    def send(self, client, context, times, positions, profile, skip_reset=False, walk_back=False, repeats=None):
        """Ask for an episode: (future, its done event), or None when no reward node is there."""
        try:
            ready = client.wait_for_service(timeout_sec=self.p['episode_timeout'])
        except Exception:  # stopped while waiting: the context went away under the wait (rclpy's RCLError)
            if self.context.ok():
                raise
            return None
        if not ready:
            self.get_logger().warning(f'{client.srv_name} is not available')
            return None
        # Its first reply could be lost to discovery (snapbot_ros.ready): 120 s for nothing.
        if client.srv_name not in self.answered:
            probe = self.probes.setdefault(client.srv_name, get_parameters_of(self, client.srv_name))
            if not wait_answered(probe, self.p['episode_timeout'], self.context.ok):
                self.get_logger().warning(f'the node of {client.srv_name} does not answer')
                return None
            self.answered.add(client.srv_name)
        request = RunEpisode.Request(context=context, repeats=int(repeats or self.p['repeats']),
                                     reward_profile=profile, skip_reset=skip_reset, walk_back=walk_back,
                                     trajectory=trajectory_msg(self.table.names, times, positions))
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        return future, done

    def receive(self, client, sent):
        """The reply to send(), or None when none comes within episode_timeout
        s, counted from the request or from the end of an operator call (the
        reward node's reset waits for the person however long they take)."""
        if sent is None:
            return None
        future, done = sent
        since = time.monotonic()
        while not done.wait(0.5):
            if self.called:
                since = time.monotonic()
            elif time.monotonic() - since > self.p['episode_timeout']:
                break
        if not done.is_set():
            client.remove_pending_request(future)
            self.answered.discard(client.srv_name)
            self.get_logger().warning(f'{client.srv_name}: no answer in {self.p["episode_timeout"]} s')
            return None
        return future.result()

    def shutdown(self):
        """On stop (node_main): an episode being recorded finishes its writes, no other starts."""
        if self.p['mode'] == 'train':
            if self.lock.acquire(timeout=10.0):   # held for good: the workers stop at the lock
                self.run.flush()
                if not self.finished:
                    self.get_logger().info(self.progress.summary(self.run.status(), str(self.run.dir), False))

    def on_status(self, msg: String):
        """Another learner's status: the later of the two stops before it sends an episode."""
        try:
            other = json.loads(msg.data)
        except ValueError:
            return
        if other.get('learner') in (None, self.me['learner']):
            return
        if (other.get('started', 0.0), other['learner']) < (self.me['started'], self.me['learner']):
            if not self.exit_code:
                self.get_logger().error(
                    f"another learner is on this graph (ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}): "
                    f"{other.get('mode')} in {other.get('run_dir')}, started before this one; stopping. Stop it "
                    'first, or give this graph its own ROS_DOMAIN_ID')
                self.exit_code = 2
                self.alone.set()
                self.context.try_shutdown()
        elif other['learner'] not in self.warned:
            self.warned.add(other['learner'])
            self.get_logger().warning(f"a second learner ({other.get('run_dir')}) appeared on this graph; it stops")

    def publish_status(self):
        try:
            self.status_pub.publish(String(data=json.dumps({**self.me, **self.run.status()})))
        except Exception:  # a worker ending its episode after Ctrl-C's shutdown (RCLError, InvalidHandle)
            if self.context.ok():
                raise


def main():
    run_node(LearnerNode)


if __name__ == '__main__':
    main()
