"""Evaluation: evaluators (in-process, processes, ROS workers), work items, the test-set showcase runs."""
