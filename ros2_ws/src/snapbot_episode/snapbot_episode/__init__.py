"""One Snapbot episode, ROS-free (episode, rewards, settings), and the reward
node that runs it for the learner (reward_node)."""
