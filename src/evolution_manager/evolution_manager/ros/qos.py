"""rclpy QoS profiles of the neatnav worker topics (the numbers are in ros/protocol.py)."""

from __future__ import annotations

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from evolution_manager.ros.protocol import WORK_QUEUE_DEPTH

# Work, results and heartbeats: nothing may be dropped while a worker is busy simulating.
WORK_QOS = QoSProfile(
    depth=WORK_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST
)
