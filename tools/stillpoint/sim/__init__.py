"""Scenario generator: rendered RGB-D and stereo sequences with exact ground truth."""
