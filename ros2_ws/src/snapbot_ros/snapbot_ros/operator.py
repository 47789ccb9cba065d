"""The call for the person at the robot (snapbot_interfaces/OperatorCall):
its topic and QoS in one place. Latched, so that a subscriber that comes
later gets the open call; the reward node and the learner publish it, the
learner and the sim's operator take it, and all must agree: a
transient-local subscriber does not match a volatile publisher."""
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

OPERATOR_TOPIC = 'snapbot/operator'
OPERATOR_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
