#!/usr/bin/env python3
"""Writes the reference CDR encodings in cdr/ with the `rosbags` library (an independent ROS 2
serializer), from the values that cdr/index.json lists.

    python3 -m venv /tmp/rb && /tmp/rb/bin/pip install rosbags==0.11.9 numpy
    /tmp/rb/bin/python tests/data/regenerate_cdr.py            # rewrite cdr/*.cdr
    /tmp/rb/bin/python tests/data/regenerate_cdr.py --check    # compare with the files kept here
"""

import sys
from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_HUMBLE)
T = TS.types
OUT = Path(__file__).resolve().parent / "cdr"


def header(sec=1_700_000_000, nanosec=123_456_789, frame_id="camera_color_optical_frame"):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame_id)


def vec3(x, y, z):
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def pose():
    return T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=0.1, y=-0.2, z=1.25),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.38268343236, w=0.92387953251),
    )


def duration(sec, nanosec):
    return T["builtin_interfaces/msg/Duration"](sec=sec, nanosec=nanosec)


def messages():
    image_data = np.array([0, 800, 801, 1500, 65535, 7], dtype="<u2").view(np.uint8)
    yield T["std_msgs/msg/Header"], header()
    yield T["sensor_msgs/msg/Image"], T["sensor_msgs/msg/Image"](
        header=header(), height=2, width=3, encoding="16UC1", is_bigendian=0, step=6, data=image_data
    )
    yield T["sensor_msgs/msg/CameraInfo"], T["sensor_msgs/msg/CameraInfo"](
        header=header(),
        height=480,
        width=640,
        distortion_model="plumb_bob",
        d=np.array([0.01, -0.02, 0.0, 0.0, 0.003]),
        k=np.array([570.3, 0, 319.5, 0, 570.3, 239.5, 0, 0, 1.0]),
        r=np.eye(3).reshape(9),
        p=np.array([570.3, 0, 319.5, 0, 0, 570.3, 239.5, 0, 0, 0, 1, 0.0]),
        binning_x=0,
        binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
    )
    yield T["geometry_msgs/msg/PointStamped"], T["geometry_msgs/msg/PointStamped"](
        header=header(), point=T["geometry_msgs/msg/Point"](x=0.05, y=0.1, z=0.9)
    )
    yield T["geometry_msgs/msg/PoseStamped"], T["geometry_msgs/msg/PoseStamped"](header=header(), pose=pose())
    yield T["geometry_msgs/msg/Twist"], T["geometry_msgs/msg/Twist"](linear=vec3(0.2, 0, 0), angular=vec3(0, 0, -0.5))
    yield T["sensor_msgs/msg/JointState"], T["sensor_msgs/msg/JointState"](
        header=header(5, 0, ""),
        name=["joint1", "joint2"],
        position=np.array([0.1, -0.2]),
        velocity=np.array([], dtype=np.float64),
        effort=np.array([], dtype=np.float64),
    )
    zeros36 = np.zeros(36)
    yield T["nav_msgs/msg/Odometry"], T["nav_msgs/msg/Odometry"](
        header=header(5, 500, "odom"),
        child_frame_id="base_footprint",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose(), covariance=zeros36),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=vec3(0.2, 0, 0), angular=vec3(0, 0, 0.1)), covariance=zeros36
        ),
    )
    point = T["trajectory_msgs/msg/JointTrajectoryPoint"]
    empty = np.array([], dtype=np.float64)
    yield T["trajectory_msgs/msg/JointTrajectory"], T["trajectory_msgs/msg/JointTrajectory"](
        header=header(0, 0, ""),
        joint_names=["joint1", "joint2"],
        points=[
            point(
                positions=np.array([0.0, 0.1]),
                velocities=np.array([0.0, 0.0]),
                accelerations=empty,
                effort=empty,
                time_from_start=duration(0, 0),
            ),
            point(
                positions=np.array([0.5, 0.6]),
                velocities=empty,
                accelerations=empty,
                effort=empty,
                time_from_start=duration(1, 500_000_000),
            ),
        ],
    )
    yield T["visualization_msgs/msg/Marker"], T["visualization_msgs/msg/Marker"](
        header=header(),
        ns="rung",
        id=3,
        type=3,
        action=0,
        pose=pose(),
        scale=vec3(0.032, 0.032, 0.4),
        color=T["std_msgs/msg/ColorRGBA"](r=0.1, g=0.8, b=0.2, a=1.0),
        lifetime=duration(0, 0),
        frame_locked=False,
        points=[],
        colors=[],
        texture_resource="",
        texture=T["sensor_msgs/msg/CompressedImage"](header=header(0, 0, ""), format="", data=np.array([], dtype=np.uint8)),
        uv_coordinates=[],
        text="",
        mesh_resource="",
        mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.array([], dtype=np.uint8)),
        mesh_use_embedded_materials=False,
    )


def main():
    check = "--check" in sys.argv[1:]
    differ = 0
    for msg_type, value in messages():
        name = msg_type.__msgtype__
        path = OUT / (name.replace("/", "__") + ".cdr")
        data = bytes(TS.serialize_cdr(value, name))
        if check:
            same = path.read_bytes() == data
            differ += not same
            print(f"{'same' if same else 'DIFFERS'}: {path.name} ({len(data)} bytes)")
        else:
            path.write_bytes(data)
            print(f"wrote {path.name} ({len(data)} bytes)")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
