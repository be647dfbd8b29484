#!/usr/bin/env python3
"""Reads and writes rosbag2 (MCAP) folders of RGB-D frames with the `rosbags` library (an
independent ROS 2 implementation), in the layout of sample_bag/: rgb8 colour on
/camera/color/image_raw, 16UC1 aligned depth on /camera/aligned_depth_to_color/image_raw and
the camera_info on /camera/color/camera_info, frame i stamped at 1700000000 s + i x 33333333 ns,
all in camera_color_optical_frame.

    python3 -m venv /tmp/rb && /tmp/rb/bin/pip install rosbags==0.11.9 numpy pillow
    bag_tool.py export BAG DIR     # the bag's frames as PNGs: DIR/color_NN.png, DIR/depth_NN.png, DIR/camera.npz
    bag_tool.py write DIR BAG      # those files back into a new bag folder
    bag_tool.py compare A B        # every message of two bags, payload by payload
    bag_tool.py compress BAG OUT   # the bag with its MCAP chunks zstd-compressed, written by the
                                   # `mcap` library (pip install mcap zstandard)

`export` then `write` then `compare` against the original gives identical payloads: that is
how sample_bag/ was checked to be reproducible from its own frames.
"""

import sys
from pathlib import Path

import numpy as np
from PIL import Image
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_HUMBLE)
T = TS.types
COLOR = "/camera/color/image_raw"
DEPTH = "/camera/aligned_depth_to_color/image_raw"
INFO = "/camera/color/camera_info"
FRAME_ID = "camera_color_optical_frame"
START_S = 1_700_000_000
PERIOD_NS = 33_333_333


def export(bag, out):
    out.mkdir(parents=True, exist_ok=True)
    counts = {COLOR: 0, DEPTH: 0}
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            msg = TS.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == INFO and not (out / "camera.npz").exists():
                np.savez(out / "camera.npz", k=msg.k, d=msg.d, p=msg.p, r=msg.r, width=msg.width, height=msg.height)
            elif conn.topic == COLOR:
                rgb = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)
                Image.fromarray(rgb).save(out / f"color_{counts[COLOR]:02}.png")
                counts[COLOR] += 1
            elif conn.topic == DEPTH:
                mm = np.frombuffer(msg.data, "<u2").reshape(msg.height, msg.width)
                Image.fromarray(mm).save(out / f"depth_{counts[DEPTH]:02}.png")
                counts[DEPTH] += 1
    print(f"exported {counts[COLOR]} colour and {counts[DEPTH]} depth frames to {out}")


def header(i):
    stamp = T["builtin_interfaces/msg/Time"](sec=START_S + (i * PERIOD_NS) // 10**9, nanosec=(i * PERIOD_NS) % 10**9)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=FRAME_ID)


def image(i, array, encoding, bytes_per_pixel):
    height, width = array.shape[:2]
    return T["sensor_msgs/msg/Image"](
        header=header(i), height=height, width=width, encoding=encoding, is_bigendian=0,
        step=width * bytes_per_pixel, data=np.ascontiguousarray(array).view(np.uint8).reshape(-1),
    )


def write(folder, bag):
    cam = np.load(folder / "camera.npz")
    colors = sorted(folder.glob("color_*.png"))
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {topic: writer.add_connection(topic, kind, typestore=TS) for topic, kind in
                 [(COLOR, "sensor_msgs/msg/Image"), (DEPTH, "sensor_msgs/msg/Image"), (INFO, "sensor_msgs/msg/CameraInfo")]}
        for i, color_path in enumerate(colors):
            t = START_S * 10**9 + i * PERIOD_NS
            info = T["sensor_msgs/msg/CameraInfo"](
                header=header(i), height=int(cam["height"]), width=int(cam["width"]), distortion_model="plumb_bob",
                d=cam["d"], k=cam["k"], r=cam["r"], p=cam["p"], binning_x=0, binning_y=0,
                roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
            )
            rgb = np.asarray(Image.open(color_path).convert("RGB"))
            mm = np.asarray(Image.open(folder / color_path.name.replace("color_", "depth_"))).astype("<u2")
            writer.write(conns[INFO], t, TS.serialize_cdr(info, "sensor_msgs/msg/CameraInfo"))
            writer.write(conns[COLOR], t, TS.serialize_cdr(image(i, rgb, "rgb8", 3), "sensor_msgs/msg/Image"))
            writer.write(conns[DEPTH], t, TS.serialize_cdr(image(i, mm, "16UC1", 2), "sensor_msgs/msg/Image"))
    print(f"wrote {len(colors)} frames to {bag}")


def payloads(bag):
    with Reader(bag) as reader:
        return [(conn.topic, t, bytes(raw)) for conn, t, raw in reader.messages()]


def compare(a, b):
    left, right = payloads(a), payloads(b)
    same = len(left) == len(right) and all(x == y for x, y in zip(left, right))
    print(f"{len(left)} and {len(right)} messages: {'identical' if same else 'DIFFERENT'}")
    sys.exit(0 if same else 1)


def compress(bag, out):
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer as McapWriter

    out.mkdir(parents=True, exist_ok=True)
    (out / "metadata.yaml").write_text((bag / "metadata.yaml").read_text())
    for src in bag.glob("*.mcap"):
        with open(src, "rb") as f, open(out / src.name, "wb") as g:
            reader = make_reader(f)
            writer = McapWriter(g, compression=CompressionType.ZSTD)
            writer.start(profile=reader.get_header().profile, library="mcap python, zstd chunks")
            summary = reader.get_summary()
            schemas = {sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in summary.schemas.items()}
            channels = {
                cid: writer.register_channel(c.topic, c.message_encoding, schemas.get(c.schema_id, 0), c.metadata)
                for cid, c in summary.channels.items()
            }
            for _, channel, message in reader.iter_messages():
                writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time, message.sequence)
            writer.finish()
    print(f"wrote {out} with zstd chunks")


if __name__ == "__main__":
    verbs = {"export": export, "write": write, "compare": compare, "compress": compress}
    if len(sys.argv) != 4 or sys.argv[1] not in verbs:
        sys.exit(__doc__)
    verbs[sys.argv[1]](Path(sys.argv[2]), Path(sys.argv[3]))
