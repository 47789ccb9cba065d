# One scored episode. SI units, except the reward terms, which follow the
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
# Wall-clock length of the motion (s).
float64 duration

geometry_msgs/PoseStamped start_pose
geometry_msgs/PoseStamped end_pose

# False when the measurement cannot be trusted (markers lost, execution
# failed); such an episode is kept on disk but never used for an update.
bool valid
# Why it is invalid; empty when valid.
string message
