"""scripts/bench.sh bench_update measures the update the learner runs (structure only: no timing asserts)."""
import os
from pathlib import Path

import torch

from snapbot_bench import bench_update

torch.set_num_threads(1)


def test_bench_update_times_the_trainers_update_on_twice_the_step_data():
    bench = bench_update
    tr, d_prev, d_step = bench.make_trainer('gym_ant.yaml', 20)
    assert len(d_prev) == len(d_step) == 20 and d_step[0]['tau'].shape == (8 * 19,)
    res = bench.time_update('gym_halfcheetah.yaml', 20, repeats=1, n_iters=10)
    assert res['d_train'] == 40 and res['n_iters'] == 10 and len(res['wall_s_all']) == 1
    assert res['cpu_s'] > 0 and res['peak_rss_mb'] > 0 and res['rss_before_mb'] > 0


def children() -> set[int]:
    """PIDs of this process's children (every thread's)."""
    tasks = Path(f'/proc/{os.getpid()}/task')
    return {int(pid) for t in tasks.iterdir() for pid in (t / 'children').read_text().split()}


def test_bench_update_compares_thread_counts_idle_and_beside_busy_cpus_and_stops_its_spinners():
    bench = bench_update
    before = children()
    try:
        rows = bench.time_threads('gym_halfcheetah.yaml', 10, repeats=1, counts=[1, 2], n_iters=3)
    finally:
        torch.set_num_threads(1)
    others = len(os.sched_getaffinity(0)) - 1
    assert [(r['threads'], r['busy_cpus']) for r in rows] == [(1, 0), (2, 0), (1, others), (2, others)]
    assert all(r['wall_s'] > 0 and r['cpu_s'] > 0 for r in rows)
    assert children() == before   # the busy processes it started are gone
