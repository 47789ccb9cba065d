# The graph needs a person at the robot, or no longer does (snapbot/operator,
# latched: a late subscriber gets the current state). Said once a call, by the
# node that waits: the reward node (the robot out of view, outside its
# workspace, leaning or fallen) or the learner (a servo fault, too hot, the
# battery low). Training goes on by itself once the cause is gone (the camera
# sees the robot back in place, the servos report OK), or at once when the
# operator says it is done: std_srvs/Trigger on snapbot/operator_done.

builtin_interfaces/Time stamp
# true: a person is needed; false: the call before is over.
bool needed
# What is wrong, one word: out_of_view | outside_workspace | leaning | fallen | hold
string reason
# Who calls: reward | learner
string source
# What to do, for the person: one sentence.
string what_to_do
# When needed is false: how it ended (seen back in place | confirmed | resumed)
# and the seconds the call lasted.
string how
float64 waited
