"""The graph's QoS profiles, named once (ARCHITECTURE.md, node conventions)."""
from __future__ import annotations

from rclpy.qos import QoSProfile, qos_profile_sensor_data

# Sensors (camera, sonars, encoders): best effort, volatile, as rclpy's sensor-data profile.
SENSOR_QOS: QoSProfile = qos_profile_sensor_data
# The camera's consumers keep only the newest frame.
LATEST_FRAME_QOS: QoSProfile = QoSProfile(
    history=qos_profile_sensor_data.history, depth=1,
    reliability=qos_profile_sensor_data.reliability,
    durability=qos_profile_sensor_data.durability)
# Commands (/cmd_vel, /wheel/command) and derived results: reliable, depth 10.
COMMAND_QOS: QoSProfile = QoSProfile(depth=10)
