"""/clock and /joint_states under use_sim_time: their rate in sim time, and a wall-clock cap."""
import time
from types import SimpleNamespace

from snapbot_sim.sim_node import WALL_PERIOD, Capped


def test_a_capped_message_keeps_its_rate_in_sim_time_and_one_per_wall_period():
    settings = SimpleNamespace(clock_rate=100.0)
    clock = Capped('clock_rate')
    assert clock.due(0.0, settings)
    assert not clock.due(0.05, settings)  # sim time has gone on, but not WALL_PERIOD of wall time
    time.sleep(WALL_PERIOD)
    assert not clock.due(0.005, settings)  # wall time has, but not 1/rate of sim time since the last
    assert clock.due(0.0101, settings)
    settings.clock_rate = 10.0  # a changed rate counts from the next message
    time.sleep(WALL_PERIOD)
    assert clock.due(0.0201, settings)
    time.sleep(WALL_PERIOD)
    assert not clock.due(0.1, settings) and clock.due(0.1202, settings)
