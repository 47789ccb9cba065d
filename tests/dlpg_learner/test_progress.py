"""The training's terminal lines: tqdm's meter over the valid
episodes, the stage, updates, recent rewards and falls, at most every period;
a summary that says what to do next."""
from dlpg_learner.progress import Progress
from harness.clocks import ManualClock as Clock


def status(done, total=1200, stage=0, profile='curriculum_1', updates=0, falls=0):
    return {'episodes_done': done, 'episodes_total': total, 'stage': stage, 'profile': profile,
            'updates': updates, 'falls': falls, 'done': stage is None}


def test_a_line_every_period_with_the_stage_rewards_falls_and_time_left():
    clock = Clock()
    p = Progress(status(100), period=10.0, now=clock)   # a resumed run: 100 valid before
    assert p.due() and not p.due()                       # the first now, the next after the period
    for k in range(50):
        clock.t += 1.0
        p.add(True, float(k), 'fall' if k % 10 == 0 else 'valid')
    p.add(False, 0.0, 'invalid')
    clock.t = 50.0
    assert p.due()
    line = p.line(status(150, updates=3))
    assert line.startswith('run 150/1200, stage 1 curriculum_1:')
    assert '50/1100' in line and '00:50<' in line    # counts since this start, elapsed and time left
    assert 'updates 3' in line and 'mean reward 24.5, falls 5' in line and 'failed 1' in line
    fresh = Progress(status(0), now=clock).line(status(0))
    assert fresh.startswith('stage 1 curriculum_1:') and '0/1200' in fresh


def test_the_summary_says_what_to_do_next():
    clock = Clock()
    p = Progress(status(0, total=6), now=clock)
    for _ in range(6):
        p.add(True, 1.0, 'valid')
    clock.t = 65.0
    done = p.summary(status(6, total=6, stage=None, updates=1, falls=3), 'runs/x', complete=True)
    # The run's falls (a resumed run's too), beside this start's.
    assert done.startswith('training complete: 6/6 valid episodes, 3 falls (50.0 %), updates 1') and '01:05' in done
    assert 'evaluate runs/x' in done
    stopped = p.summary(status(3, total=6), 'runs/x', complete=False)
    assert stopped.startswith('training stopped') and 'train_sim.sh --resume runs/x' in stopped


def test_walk_backs_and_operator_calls_are_counted_apart_from_the_episodes():
    clock = Clock()
    p = Progress(status(0, total=6), period=10.0, now=clock)
    for _ in range(6):
        p.add(True, 1.0, 'valid', duration=6.0)
    p.walked(3, 6.0)
    p.walked(1, 2.0)
    p.operator(True, 0.0)
    p.operator(False, 30.0)
    clock.t = 100.0
    line = p.line(status(6, total=6, stage=None, updates=1))
    assert 'robot time 00:36 in episodes, 00:08 walking back (18 %, 2 walk-backs, 4 gait cycles)' in line
    assert 'operator called 1 times' in line
    done = p.summary(status(6, total=6, stage=None, updates=1), 'runs/x', complete=True)
    assert 'Robot time 00:36 in episodes, 00:08 walking back' in done and 'called 1 times (00:30 in all)' in done
