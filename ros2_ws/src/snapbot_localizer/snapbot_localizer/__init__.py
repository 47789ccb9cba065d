"""Snapbot pose from a ceiling camera (yellow and blue circles, Hough transform)."""
