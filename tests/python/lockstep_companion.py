#!/usr/bin/env python3
"""A tiny external companion for `landsim serve --camera zenoh --lockstep`.

Mode `ack`: connects its MAVLink link, registers, and for every frame reads its link up to
the SYSTEM_TIME barrier (checking that time_boot_ms is the frame's delivery time), sends
GUIDED / arm / take-off commands at fixed delivery_seq numbers (so the flight depends on
when the world processes them), and acks with its MAVLink count. It exits 0 once no frame
came for --idle seconds (the world ended).
Mode `silent`: registers and never acks (the world must time out and go on).

Usage: lockstep_companion.py ENDPOINT MAVLINK --mode ack|silent [--name N] [--idle S]
"""

import argparse
import sys
import time

from pymavlink import mavutil

from landsim_client import Camera

# Frames at which to send GUIDED, arm and take-off (again: until the position estimate is
# good the vehicle refuses, as ArduCopter does).
COMMAND_FRAMES = range(45, 121, 15)


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def read_to_barrier(master, delivery_ms, timeout_s=10.0):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        m = master.recv_match(blocking=True, timeout=0.2)
        if m is not None and m.get_type() == "SYSTEM_TIME" and m.time_boot_ms >= delivery_ms:
            if m.time_boot_ms != delivery_ms:
                fail(f"SYSTEM_TIME {m.time_boot_ms} ms, frame delivered at {delivery_ms} ms")
            return
    fail(f"no SYSTEM_TIME barrier for {delivery_ms} ms")


def send(master, what):
    mav = master.mav
    if what == "guided":
        mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0)
    elif what == "arm":
        mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    elif what == "takeoff":
        mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 2.0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("endpoint")
    ap.add_argument("mavlink")
    ap.add_argument("--mode", choices=["ack", "silent"], default="ack")
    ap.add_argument("--name", default="tiny")
    ap.add_argument("--idle", type=float, default=3.0)
    args = ap.parse_args()

    master = mavutil.mavlink_connection(args.mavlink, source_system=245, source_component=191)
    with Camera(args.endpoint, name=args.name) as cam:
        cam.register()
        if args.mode == "silent":
            time.sleep(120)
            return
        frames = 0
        while True:
            frame = cam.next(timeout=args.idle)
            if frame is None:
                break
            read_to_barrier(master, round(frame.delivery_time_s * 1e6) // 1000)
            if frame.delivery_seq in COMMAND_FRAMES:
                for what in ("guided", "arm", "takeoff"):
                    send(master, what)
            cam.ack(frame, mavlink=master)
            frames += 1
        print(f"acked {frames} frames, sent {master.mav.total_packets_sent} MAVLink messages")
        if frames == 0:
            fail("no frame")


if __name__ == "__main__":
    main()
