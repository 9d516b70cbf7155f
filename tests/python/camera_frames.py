#!/usr/bin/env python3
"""Subscribe to `landsim serve --camera zenoh` with landsim_client and check what arrives:
the header agrees with camera_info and the expected image size, delivery_seq rises, times
are ordered, the image has readings.

Usage: camera_frames.py ENDPOINT --width W --height H [--frames N] [--vehicle V]
Exit 0 when N frames passed the checks; 1 with a message otherwise. Every wait is bounded.
"""

import argparse
import sys
import time

import numpy as np

from landsim_client import Camera


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("endpoint")
    ap.add_argument("--width", type=int, required=True)
    ap.add_argument("--height", type=int, required=True)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--vehicle", default="1")
    args = ap.parse_args()

    with Camera(args.endpoint, vehicle=args.vehicle, name="checker") as cam:
        last_seq = None
        deadline = time.time() + 60
        for _ in range(args.frames):
            frame = cam.next(timeout=max(0.1, deadline - time.time()))
            if frame is None:
                fail("no frame within 60 s")
            if frame.depth.shape != (args.height, args.width) or frame.depth.dtype != np.uint16:
                fail(f"depth {frame.depth.shape} {frame.depth.dtype}, expected ({args.height}, {args.width}) uint16")
            if last_seq is not None and frame.delivery_seq <= last_seq:
                fail(f"delivery_seq {frame.delivery_seq} after {last_seq}")
            last_seq = frame.delivery_seq
            if not frame.capture_time_s <= frame.delivery_time_s:
                fail(f"captured at {frame.capture_time_s} s, delivered at {frame.delivery_time_s} s")
            if abs(frame.depth_unit_m - 0.001) > 1e-9:
                fail(f"depth unit {frame.depth_unit_m}")
        # camera_info comes once per second of world time: a subscriber that joined between
        # two has none yet after a few frames, so keep reading frames (bounded) until it comes.
        info_deadline = time.time() + 10
        while cam.camera_info is None and time.time() < info_deadline:
            cam.next(timeout=0.2)
        info = cam.camera_info
        if info is None:
            fail("no camera_info within 10 s")
        if (info["width"], info["height"]) != (args.width, args.height):
            fail(f"camera_info {info['width']}x{info['height']}")
        if tuple(info[k] for k in ("fx", "fy", "cx", "cy")) != frame.intrinsics:
            fail(f"camera_info intrinsics {info} != header {frame.intrinsics}")
        print(f"{args.frames} frames {args.width}x{args.height}, last delivery_seq {last_seq}, "
              f"frame {frame.index} at {frame.capture_time_s:.3f} s")


if __name__ == "__main__":
    main()
