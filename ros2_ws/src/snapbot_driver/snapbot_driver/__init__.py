"""Open-loop joint trajectory executor over a Dynamixel servo bus."""
