#!/usr/bin/env python3
"""Benchmark the servo driver on the emulated bus: command period jitter at
20 Hz and CPU use, against baselines measured in the same run.

  scripts/bench.sh bench_driver [--seconds 10] [--json out.json]

The emulator runs in its own process (its CPU is reported apart); the driver
core (ServoPlayer + ServoBus on the unmodified dynamixel_sdk, exactly what
driver_node runs) runs here. Scenarios:

  baseline   a bare loop that sleeps to absolute 20 Hz deadlines, no I/O
  driver     the player playing a 20 Hz trajectory (repeated), sync write
             of 8 goals + sync read of 8 positions each command
  idle       the player between goals (25 Hz state reads)
  busy-wait  the same bus I/O with a spin-until-deadline loop: what the
             driver would cost if it waited like the SDK polls

Jitter is |period - 50 ms| of consecutive commands (the driver's own write
timestamps); CPU is process CPU time over wall time (100 % = one core).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

PERIOD = 0.05


def cpu_of(pid: int) -> float:
    """utime + stime of a process, seconds (Linux /proc)."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def stats(stamps, cpu_s, wall_s):
    periods = np.diff(np.asarray(stamps))
    jitter = np.abs(periods - PERIOD) * 1e3
    return {'commands': len(stamps), 'period_median_ms': float(np.median(periods) * 1e3),
            'jitter_median_ms': float(np.median(jitter)), 'jitter_p99_ms': float(np.percentile(jitter, 99)),
            'jitter_max_ms': float(jitter.max()), 'cpu_percent': 100.0 * cpu_s / wall_s}


def measure(fn):
    c0, w0 = time.process_time(), time.monotonic()
    stamps = fn()
    return stamps, time.process_time() - c0, time.monotonic() - w0


def baseline(seconds):
    stamps, t0 = [], time.monotonic()
    for k in range(int(seconds / PERIOD)):
        time.sleep(max(0.0, t0 + k * PERIOD - time.monotonic()))
        stamps.append(time.monotonic())
    return stamps


def timed_writes(bus) -> list[float]:
    """The time of every goal write on this bus, kept by the benchmark alone."""
    stamps, write = [], bus.write_goals

    def timed(goals):
        result = write(goals)
        stamps.append(time.monotonic())
        return result
    bus.write_goals = timed
    return stamps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=10.0, help='per scenario')
    ap.add_argument('--model', default='xl320')
    ap.add_argument('--latency-timer-ms', type=float, default=16.0)
    ap.add_argument('--json', help='also write the results here')
    args = ap.parse_args()

    from snapbot_description import load_joint_table, make_plan
    from snapbot_driver.player import State, player_from_params

    # The baseline first, with nothing else of ours running in this process.
    stamps, cpu, wall = measure(lambda: baseline(args.seconds))
    results = {'baseline': stats(stamps, cpu, wall)}

    emu = subprocess.Popen([sys.executable, '-m', 'snapbot_driver.emulator', '--model', args.model,
                            '--ids', '1-8', '--speed', '6.0'],
                           stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    port = emu.stdout.readline().strip()
    table = load_joint_table()
    ex = player_from_params({'port': port, 'servo_model': args.model,
                               'latency_timer_ms': args.latency_timer_ms}, table)
    writes = timed_writes(ex.bus)
    ex.start()
    try:
        end = time.monotonic() + 10
        while not (ex.status()[0] is State.READY and ex.status()[2]):
            assert time.monotonic() < end, f'driver not ready: {ex.status()}'
            time.sleep(0.05)

        # 2 s gait-like trajectory at 20 Hz, repeated to fill the time.
        t = np.arange(41) * PERIOD
        q = 0.4 * np.sin(2 * np.pi * t / 2.0)[:, None] * np.resize([1, -1, 0.5, -0.5], 8)
        plan = make_plan(table.names, t, q, max(1, int(args.seconds / 2.0)), table)
        e0 = cpu_of(emu.pid)

        def run():
            n = len(writes)
            r = ex.execute(plan, lambda _p: None, lambda: False)
            assert r.success, r.message
            return writes[n:]
        stamps, cpu, wall = measure(run)
        results['driver'] = stats(stamps, cpu, wall)
        results['driver']['emulator_cpu_percent'] = 100.0 * (cpu_of(emu.pid) - e0) / wall

        c0, w0 = time.process_time(), time.monotonic()
        time.sleep(min(5.0, args.seconds))
        results['idle'] = {'cpu_percent': 100.0 * (time.process_time() - c0) / (time.monotonic() - w0)}

        # The same I/O, waiting by spinning: run on the bus thread as a job.
        def spin_loop():
            bus, cal = ex.bus, ex.cal
            goals = dict(zip(cal.ids, cal.to_ticks(np.zeros(8)).tolist()))
            out, t0 = [], time.monotonic()
            for k in range(int(min(3.0, args.seconds) / PERIOD)):
                while time.monotonic() < t0 + k * PERIOD:
                    pass
                bus.read_positions()
                bus.write_goals(goals)
                out.append(time.monotonic())
            return out
        stamps, cpu, wall = measure(lambda: ex._submit(spin_loop))
        results['busy-wait'] = stats(stamps, cpu, wall)
    finally:
        ex.shutdown()
        emu.stdin.close()
        emu.terminate()
        emu.wait(5)

    base = results['baseline']
    for name in ('driver', 'busy-wait'):
        r = results[name]
        r['jitter_p99_ratio'] = r['jitter_p99_ms'] / max(base['jitter_p99_ms'], 1e-6)
        r['jitter_median_ratio'] = r['jitter_median_ms'] / max(base['jitter_median_ms'], 1e-6)
        r['cpu_ratio'] = r['cpu_percent'] / max(base['cpu_percent'], 1e-6)
    results['idle']['cpu_ratio'] = results['idle']['cpu_percent'] / max(base['cpu_percent'], 1e-6)

    print(f'{"scenario":10} {"cmds":>5} {"period ms":>9} {"jitter median ms":>16} {"jitter p99 ms":>13}'
          f' {"CPU %":>6} {"median x":>8} {"p99 x":>6} {"CPU x":>6}')
    for name, r in results.items():
        timing = (f'{r["commands"]:>5} {r["period_median_ms"]:9.2f} {r["jitter_median_ms"]:16.3f} '
                  f'{r["jitter_p99_ms"]:13.3f}' if 'commands' in r else ' ' * 46)
        ratios = ''.join(f' {r[k]:{w}.{d}f}' if k in r else ' ' * (w + 1)
                         for k, w, d in (('jitter_median_ratio', 8, 2), ('jitter_p99_ratio', 6, 2),
                                         ('cpu_ratio', 6, 1)))
        print(f'{name:10} {timing} {r["cpu_percent"]:6.2f}{ratios}')
    print(f'emulator process during the driver run: {results["driver"]["emulator_cpu_percent"]:.1f} % CPU')
    if args.json:
        with open(args.json, 'w') as f:
            json.dump(results, f, indent=2)


if __name__ == '__main__':
    main()
