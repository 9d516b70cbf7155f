#!/usr/bin/env python3
"""Read a run's replay with the Python `mcap` package and check what Foxglove will show.

Usage: check_mcap.py RUN_FOLDER   (the folder of `landsim run --mcap`: run.mcap, result.json,
trajectory.csv). Checks: every topic with its foxglove schema and JSON encoding; one scene
and one track; a `world -> base_link` transform per trajectory row; depth images (16UC1) with
a camera transform each; masks (mono8) only beside a depth frame (same shutter timestamp,
same log time, same size) and, when a companion ran (result.json has its landing disc), one
for every depth frame; one log per event and per check of result.json; log times never
decreasing on a topic and equal to the messages' own timestamps. The chunks may be
compressed (zstd, lz4: the `zstandard` and `lz4` packages the mcap package reads them with).
Prints one line of counts; exit 0 when everything holds, 1 with the reason.
"""

import base64
import json
import os
import sys

from mcap.reader import make_reader

SCHEMAS = {
    "/scene": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/track": "foxglove.PosesInFrame",
    "/camera/depth": "foxglove.RawImage",
    "/camera/mask": "foxglove.RawImage",
    "/events": "foxglove.Log",
    "/checks": "foxglove.Log",
}


def fail(why):
    print(f"FAIL: {why}", file=sys.stderr)
    sys.exit(1)


def main():
    folder = sys.argv[1]
    with open(os.path.join(folder, "result.json")) as f:
        result = json.load(f)
    with open(os.path.join(folder, "trajectory.csv")) as f:
        rows = sum(1 for _ in f) - 1
    counts = {t: 0 for t in SCHEMAS}
    last = {}
    body_tf = camera_tf = 0
    # shutter timestamp -> (log time, width, height) of each depth frame and each mask
    frames = {"/camera/depth": {}, "/camera/mask": {}}
    compression = set()
    with open(os.path.join(folder, "run.mcap"), "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        compression = {c.compression for c in summary.chunk_indexes}
        if set(topics) != set(SCHEMAS):
            fail(f"topics {sorted(topics)}, expected {sorted(SCHEMAS)}")
        for topic, channel in topics.items():
            schema = summary.schemas[channel.schema_id]
            if schema.name != SCHEMAS[topic] or schema.encoding != "jsonschema":
                fail(f"{topic}: schema {schema.name} ({schema.encoding})")
            if channel.message_encoding != "json":
                fail(f"{topic}: message encoding {channel.message_encoding}")
        for _, channel, message in reader.iter_messages(log_time_order=False):
            topic = channel.topic
            counts[topic] += 1
            if message.log_time < last.get(topic, 0):
                fail(f"{topic}: log time {message.log_time} after {last[topic]}")
            last[topic] = message.log_time
            body = json.loads(message.data)
            if topic == "/tf":
                if body["parent_frame_id"] != "world":
                    fail(f"/tf parent {body['parent_frame_id']}")
                if body["child_frame_id"] == "base_link":
                    body_tf += 1
                    stamp = body["timestamp"]
                    if stamp["sec"] * 10**9 + stamp["nsec"] != message.log_time:
                        fail(f"/tf timestamp {stamp} != log time {message.log_time}")
                elif body["child_frame_id"] == "camera":
                    camera_tf += 1
            elif topic.startswith("/camera/"):
                data = base64.b64decode(body["data"])
                want = {"/camera/depth": ("16UC1", 2), "/camera/mask": ("mono8", 1)}[topic]
                if body["encoding"] != want[0] or body["step"] != body["width"] * want[1]:
                    fail(f"{topic}: {body['encoding']} step {body['step']}")
                if len(data) != body["step"] * body["height"]:
                    fail(f"{topic}: {len(data)} bytes for {body['width']}x{body['height']}")
                stamp = body["timestamp"]
                shutter = stamp["sec"] * 10**9 + stamp["nsec"]
                if shutter > message.log_time:
                    fail(f"{topic}: shutter {shutter} after its delivery {message.log_time}")
                if shutter in frames[topic]:
                    fail(f"{topic}: two images of the shutter time {shutter}")
                frames[topic][shutter] = (message.log_time, body["width"], body["height"])
            elif topic == "/scene":
                if len(body["entities"]) < 1:
                    fail("/scene has no entities")
    expected = {"/scene": 1, "/track": 1, "/events": len(result["events"]),
                "/checks": len(result["checks"])}
    for topic, n in expected.items():
        if counts[topic] != n:
            fail(f"{topic}: {counts[topic]} messages, expected {n}")
    if body_tf != rows:
        fail(f"{body_tf} base_link transforms for {rows} trajectory rows")
    if camera_tf != counts["/camera/depth"]:
        fail(f"{camera_tf} camera transforms for {counts['/camera/depth']} depth frames")
    depth, masks = frames["/camera/depth"], frames["/camera/mask"]
    for shutter, seen in masks.items():
        if depth.get(shutter) != seen:
            fail(f"mask of shutter {shutter} ({seen}) has no depth frame beside it")
    companion = result.get("landing_disc_radius_m") is not None
    if companion and len(masks) != len(depth):
        fail(f"a companion ran, but {len(masks)} masks for {len(depth)} depth frames")
    print(" ".join(f"{t}={n}" for t, n in counts.items()),
          "chunks=" + ",".join(sorted(c or "none" for c in compression)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
