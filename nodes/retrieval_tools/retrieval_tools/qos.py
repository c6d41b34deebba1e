"""QoS of recorded and replayed topics: what the publishers offered,
converted between rclpy and rosbags (the recording's
``offered_qos_profiles``)."""
from __future__ import annotations

import os
from pathlib import Path


def large_data_profile() -> None:
    """Points Fast DDS at the project's profile with 4 MiB socket buffers
    (large messages from the Rust nodes are lost without it), unless the
    user named a profile; call before rclpy.init."""
    profile = Path(__file__).resolve().parents[3] / "config" / "fastdds_large_data.xml"
    if profile.is_file():
        os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(profile))


def subscription_qos(infos):
    """A subscription QoS compatible with every publisher in ``infos``
    (rclpy TopicEndpointInfo): reliable and transient-local only when all
    offer it, so late joiners still get latched data."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    transient = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
    )


def to_bag(profile):
    """rclpy QoSProfile -> rosbags Qos."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def t(d):
        ns = int(getattr(d, "nanoseconds", 0))
        return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)

    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=t(profile.deadline),
        lifespan=t(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=t(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def from_bag(profiles):
    """The rclpy publisher QoS for replaying a topic recorded with
    ``profiles`` (rosbags Qos list). A writer offering reliable and
    transient-local matches every reader, whatever it requests, so replay
    offers that always; the recorded profiles only set the history depth
    (keep last, at least 10)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    depth = max([10] + [int(p.depth) for p in profiles if int(p.depth) > 0])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
