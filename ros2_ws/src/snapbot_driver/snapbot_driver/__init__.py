"""Open-loop joint trajectory player over a Dynamixel servo bus."""
