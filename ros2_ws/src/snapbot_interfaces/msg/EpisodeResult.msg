# One episode: scored, or failed ('invalid', with its message; episode_id 0).
# SI units, except the reward terms, which follow the
# paper's formulas (Table I, in mm, deg and servo ticks) and are unitless.

uint64 episode_id
# turn_left | go_straight | turn_right
string context
string reward_profile

# Total reward and its four terms (reward = r_fwd + r_rot + r_mov + r_track).
float64 reward
float64 r_fwd
float64 r_rot
float64 r_mov
float64 r_track

# Displacement along the start heading (m).
float64 d_fwd
# Path length of the body's floor track over the episode (m).
float64 d_total
# Heading change, end minus start, counter-clockwise positive, unwrapped (rad).
float64 heading_change
# Largest servo tracking error over the episode (rad).
float64 tracking_error
# Length of the motion in ROS time (s): sim time under use_sim_time.
float64 duration

# The first and last poses seen in the episode, stamped with the time of the
# image or sim step they describe.
geometry_msgs/PoseStamped start_pose
geometry_msgs/PoseStamped end_pose

# How the episode ended: 'valid' (scored with its profile), 'invalid' (it could
# not be run or measured: refused, a fault, markers lost while upright; not
# learned from) or 'fall' (the robot tipped over, or tipped past the reward
# node's guard_tilt and was stopped before it went over, "caught: ..." in the
# message; scored with the profile's fall penalty so that the learner learns
# away from it).
string outcome
# Largest tilt of the torso's up axis from the vertical seen in the episode
# (rad), from the tilt topic (the sim's IMU, or on the robot the localizer's
# lower bound from the markers' spacing); NaN without one.
float64 max_tilt
# True when the robot walked out of the camera's view before the end: scored
# on the poses seen until then.
bool truncated

# True when the episode may be learned from (outcome 'valid' or 'fall');
# invalid episodes are kept on disk but never used for an update.
bool valid
# Why it is invalid, or how it fell; empty when valid.
string message
