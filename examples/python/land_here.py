#!/usr/bin/env python3
"""A companion of your own in landsim's loop: take off, look down, land if the area is clear.

GUIDED, arm, take off to 2 m, then judge the depth frames below: the points of the central
part of the image must lie on one level plane (a least-squares fit, numpy) for a few frames
in a row; then LAND and exit 0 once the vehicle is disarmed. An area that stays unclear for
10 s of world time is reported and the script exits 1 (the vehicle keeps hovering).

It is a lockstep companion (`landsim serve --lockstep`, docs/COMPANION.md): it sends MAVLink
only between receiving a frame and acking it, reads MAVLink up to the frame's SYSTEM_TIME
barrier before deciding, and its clock is world time (frame times), never the wall clock.
Only pymavlink and landsim_client (`pip install ./python`) are used.

    landsim serve scenarios/scenes/ground_only.toml --lockstep --camera zenoh &
    python3 examples/python/land_here.py --mavlink tcpout:127.0.0.1:5760 --camera zenoh

or as a suite's companion:

    landsim suite DIR --companion 'python3 examples/python/land_here.py --mavlink {mavlink} --camera {camera}'
"""

import argparse
import os
import sys
import time

os.environ.setdefault("MAVLINK20", "1")

import numpy as np  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from landsim_client import Camera  # noqa: E402

GUIDED, LAND = 4, 9            # ArduCopter custom modes
TAKEOFF_M = 2.0
RETRY_S = 1.0                  # re-send an unanswered command after this much world time
CLEAR_FRAMES = 5               # level, flat frames in a row before landing
GIVE_UP_S = 10.0               # world seconds of looking before giving up
MAX_RMS_M = 0.04               # plane fit residual
MAX_OUTLIERS = 0.02            # share of points more than OUTLIER_M off the plane
OUTLIER_M = 0.10
MAX_TILT_DEG = 10.0
MIN_VALID = 0.6                # share of pixels with a reading


def area_is_clear(frame):
    """The central third of the image is one level plane: (clear, why)."""
    d = frame.depth
    h, w = d.shape
    fx, fy, cx, cy = frame.intrinsics
    v, u = np.mgrid[h // 3:2 * h // 3:4, w // 3:2 * w // 3:4]
    z = d[v, u].astype(np.float64) * frame.depth_unit_m
    valid = z > 0
    if valid.mean() < MIN_VALID:
        return False, f"only {valid.mean():.0%} of the pixels have a depth"
    z, u, v = z[valid], u[valid], v[valid]
    x = (u - cx) * z / fx
    y = (v - cy) * z / fy
    a = np.column_stack([x, y, np.ones_like(x)])
    coef, *_ = np.linalg.lstsq(a, z, rcond=None)
    res = z - a @ coef
    rms = float(np.sqrt(np.mean(res ** 2)))
    outliers = float(np.mean(np.abs(res) > OUTLIER_M))
    tilt = float(np.degrees(np.arctan(np.hypot(coef[0], coef[1]))))
    ok = rms <= MAX_RMS_M and outliers <= MAX_OUTLIERS and tilt <= MAX_TILT_DEG
    return ok, f"plane rms {rms * 100:.1f} cm, {outliers:.1%} off it, tilt {tilt:.1f} deg"


class Vehicle:
    """What the companion knows from MAVLink."""

    def __init__(self, master):
        self.master = master
        self.armed = False
        self.mode = None
        self.alt_m = 0.0
        self.heard = False
        self.barrier_ms = -1

    def read_to(self, barrier_ms, timeout_s):
        """Reads MAVLink until the SYSTEM_TIME barrier of `barrier_ms` (world time)."""
        deadline = time.monotonic() + timeout_s
        while self.barrier_ms < barrier_ms:
            m = self.master.recv_msg()
            if m is None:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no SYSTEM_TIME barrier for {barrier_ms} ms")
                time.sleep(0.0002)
                continue
            self.note(m)

    def read_waiting(self):
        """Reads what has arrived, without waiting (the world's last word when it ends is the
        disarmed HEARTBEAT; then the link closes, which reads as nothing more)."""
        try:
            while (m := self.master.recv_msg()) is not None:
                self.note(m)
        except (OSError, EOFError):
            pass

    def note(self, m):
        """Takes in one message (a SYSTEM_TIME barrier read early is not waited for again)."""
        t = m.get_type()
        if t == "HEARTBEAT" and m.get_srcSystem() == 1 and m.get_srcComponent() == 1:
            self.heard = True
            self.armed = bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            self.mode = m.custom_mode
        elif t == "GLOBAL_POSITION_INT":
            self.alt_m = m.relative_alt / 1000.0
        elif t == "SYSTEM_TIME":
            self.barrier_ms = max(self.barrier_ms, m.time_boot_ms)

    def command(self, cmd, *params):
        p = list(params) + [0.0] * (7 - len(params))
        self.master.mav.command_long_send(1, 1, cmd, 0, *p)


def next_frame(cam, vehicle, timeout_s):
    """The next frame, or None after `timeout_s` of wall time or once the vehicle has said it
    is disarmed; between short waits, what the vehicle has sent is read."""
    deadline = time.monotonic() + timeout_s
    while True:
        frame = cam.next(timeout=min(0.1, max(0.0, deadline - time.monotonic())))
        if frame is not None or time.monotonic() >= deadline:
            return frame
        vehicle.read_waiting()
        if vehicle.heard and not vehicle.armed and vehicle.mode == LAND:
            return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mavlink", default="tcpout:127.0.0.1:5760",
                    help="tcpout:HOST:PORT (landsim's form) or a pymavlink connection string")
    ap.add_argument("--camera", default="zenoh", help="zenoh or zenoh:tcp/HOST:PORT")
    ap.add_argument("--vehicle", default="1")
    ap.add_argument("--name", default="land_here")
    ap.add_argument("--timeout", type=float, default=10.0, help="wall seconds of any wait")
    args = ap.parse_args()

    endpoint = args.camera.split(":", 1)[1] if ":" in args.camera else "tcp/127.0.0.1:7447"
    address = args.mavlink.replace("tcpout:", "tcp:", 1)
    # The onboard computer's ids: system 1, MAV_COMP_ID_ONBOARD_COMPUTER.
    master = mavutil.mavlink_connection(address, source_system=1, source_component=191)
    with Camera(endpoint, vehicle=args.vehicle, name=args.name) as cam:
        cam.register()  # after the MAVLink connection: the world now waits for our acks
        vehicle = Vehicle(master)
        state, since, last_sent, clear = "guided", 0.0, -1e9, 0
        while True:
            frame = next_frame(cam, vehicle, args.timeout)
            if frame is None:
                if state == "land" and not vehicle.armed:
                    print("landed and disarmed (the world has ended)")
                    return 0
                print(f"no frame for {args.timeout} s; state {state}", file=sys.stderr)
                return 1
            vehicle.read_to(int(frame.delivery_time_s * 1000), args.timeout)
            now = frame.delivery_time_s            # world time
            due = now - last_sent >= RETRY_S
            if state == "guided" and vehicle.heard:
                if vehicle.mode == GUIDED:
                    state = "arm"
                elif due:
                    vehicle.command(mavutil.mavlink.MAV_CMD_DO_SET_MODE,
                                    mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED)
                    last_sent = now
            elif state == "arm":
                if vehicle.armed:
                    state, last_sent = "takeoff", -1e9
                    print(f"{now:7.2f} s armed")
                elif due:
                    vehicle.command(mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
                    last_sent = now
            elif state == "takeoff":
                if vehicle.alt_m >= TAKEOFF_M - 0.1:
                    state, since = "look", now
                    print(f"{now:7.2f} s at {vehicle.alt_m:.2f} m, looking down")
                elif vehicle.alt_m < 0.3 and due:
                    vehicle.command(mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, TAKEOFF_M)
                    last_sent = now
            elif state == "look" and not frame.stale:
                ok, why = area_is_clear(frame)
                clear = clear + 1 if ok else 0
                if clear >= CLEAR_FRAMES:
                    print(f"{now:7.2f} s clear below ({why}): LAND")
                    vehicle.command(mavutil.mavlink.MAV_CMD_DO_SET_MODE,
                                    mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, LAND)
                    state, last_sent = "land", now
                elif now - since > GIVE_UP_S:
                    print(f"{now:7.2f} s the area below is not clear ({why})")
                    cam.ack(frame, mavlink=master)
                    return 1
            elif state == "land":
                if not vehicle.armed:
                    print(f"{now:7.2f} s landed and disarmed")
                    cam.ack(frame, mavlink=master)
                    return 0
                if vehicle.mode != LAND and due:
                    vehicle.command(mavutil.mavlink.MAV_CMD_DO_SET_MODE,
                                    mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, LAND)
                    last_sent = now
            cam.ack(frame, mavlink=master)


if __name__ == "__main__":
    sys.exit(main())
