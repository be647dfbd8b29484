#!/usr/bin/env python3
"""An independent ROS 2 peer for the DDS tests: Eclipse Cyclone DDS (`pip install cyclonedds`)
plays the camera driver, the base and the operator of the assist node, with the ROS 2 types
written here as IDL structs from their .msg files, and reads back the rung_msgs/RungEstimate.

    cyclone_peer.py FRAME_DIR PREFIX

FRAME_DIR holds what the Rust test rendered: frame.json (sizes, intrinsics, the base pose, the
clicked point in odom) and depth.bin (16UC1, little endian) and color.bin (rgb8). Prints one
JSON line with the estimate, or exits non-zero after 40 s without one.
"""

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Image(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
    header: Header
    height: uint32
    width: uint32
    encoding: str
    is_bigendian: uint8
    step: uint32
    data: sequence[uint8]


@dataclass
class RegionOfInterest(IdlStruct, typename="sensor_msgs::msg::dds_::RegionOfInterest_"):
    x_offset: uint32
    y_offset: uint32
    height: uint32
    width: uint32
    do_rectify: bool


@dataclass
class CameraInfo(IdlStruct, typename="sensor_msgs::msg::dds_::CameraInfo_"):
    header: Header
    height: uint32
    width: uint32
    distortion_model: str
    d: sequence[float64]
    k: array[float64, 9]
    r: array[float64, 9]
    p: array[float64, 12]
    binning_x: uint32
    binning_y: uint32
    roi: RegionOfInterest


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: array[float64, 36]


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: array[float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class PointStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PointStamped_"):
    header: Header
    point: Point


@dataclass
class RungEstimate(IdlStruct, typename="rung_msgs::msg::dds_::RungEstimate_"):
    header: Header
    pose: Pose
    diameter_m: float64
    point_mean_m: float64
    point_std_m: float64
    edge_mean_m: float64
    edge_std_m: float64
    weight_point: float64
    weight_edge: float64
    frames_fused: uint32
    method: str


def main():
    frame_dir, prefix = Path(sys.argv[1]), "/" + sys.argv[2].strip("/")
    meta = json.loads((frame_dir / "frame.json").read_text())
    depth = list((frame_dir / "depth.bin").read_bytes())
    color = list((frame_dir / "color.bin").read_bytes())
    w, h = meta["width"], meta["height"]
    participant = DomainParticipant(0)
    reliable = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(10))
    # The node reads images best effort ("sensor data"); a reliable writer matches it.
    def writer(topic, kind):
        return DataWriter(participant, Topic(participant, f"rt{prefix}{topic}", kind), qos=reliable)

    color_w = writer("/camera/color/image_raw", Image)
    depth_w = writer("/camera/aligned_depth_to_color/image_raw", Image)
    info_w = writer("/camera/color/camera_info", CameraInfo)
    odom_w = writer("/odom", Odometry)
    click_w = writer("/clicked_point", PointStamped)
    estimate_r = DataReader(participant, Topic(participant, f"rt{prefix}/rung/estimate", RungEstimate), qos=reliable)
    fx, fy, cx, cy = meta["fx"], meta["fy"], meta["cx"], meta["cy"]
    bx, by, btheta = meta["base"]
    started = time.time()
    k = 0
    while time.time() - started < 40:
        now = time.time()
        stamp = Time(sec=int(now), nanosec=int((now % 1) * 1e9))
        optical = Header(stamp=stamp, frame_id="camera_color_optical_frame")
        info_w.write(CameraInfo(
            header=optical, height=h, width=w, distortion_model="plumb_bob", d=[0.0] * 5,
            k=[fx, 0, cx, 0, fy, cy, 0, 0, 1], r=[1, 0, 0, 0, 1, 0, 0, 0, 1],
            p=[fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0], binning_x=0, binning_y=0,
            roi=RegionOfInterest(0, 0, 0, 0, False)))
        color_w.write(Image(header=optical, height=h, width=w, encoding="rgb8", is_bigendian=0, step=3 * w, data=color))
        depth_w.write(Image(header=optical, height=h, width=w, encoding="16UC1", is_bigendian=0, step=2 * w, data=depth))
        # The base at rest, its odometry stamped with each frame.
        q = Quaternion(0.0, 0.0, math.sin(btheta / 2), math.cos(btheta / 2))
        odom_w.write(Odometry(
            header=Header(stamp=stamp, frame_id="odom"), child_frame_id="base_link",
            pose=PoseWithCovariance(Pose(Point(bx, by, 0.0), q), [0.0] * 36),
            twist=TwistWithCovariance(Twist(Vector3(0, 0, 0), Vector3(0, 0, 0)), [0.0] * 36)))
        if k % 20 == 15:
            px, py, pz = meta["click"]
            click_w.write(PointStamped(header=Header(stamp=stamp, frame_id="odom"), point=Point(px, py, pz)))
        for sample in estimate_r.take(N=10):
            print(json.dumps({
                "diameter_m": sample.diameter_m, "point_mean_m": sample.point_mean_m,
                "edge_mean_m": sample.edge_mean_m, "frames_fused": sample.frames_fused,
                "method": sample.method, "frame_id": sample.header.frame_id,
            }), flush=True)
            return 0
        k += 1
        time.sleep(0.1)
    print("no estimate within 40 s", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
