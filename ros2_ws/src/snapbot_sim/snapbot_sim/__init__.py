"""MuJoCo simulation of Snapbot: stands in for the driver and the ceiling camera."""
