#!/usr/bin/env python3
"""Fly a served vehicle as a ground-station script would: GUIDED, arm, take off to 2 m,
LAND, and wait until it reports ON_GROUND and disarmed.

Usage: fly_guided.py CONNECTION [--timeout S]   (e.g. tcp:127.0.0.1:5760)
Exit 0 on success; non-zero with a message on the first step that fails or times out.
Every wait is bounded in wall-clock seconds.
"""

import argparse
import sys
import time

from pymavlink import mavutil

STEP_TIMEOUT_S = 20.0


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def wait_for(master, what, predicate, timeout=STEP_TIMEOUT_S, types=None):
    deadline = time.time() + timeout
    while time.time() < deadline:
        m = master.recv_match(type=types, blocking=True, timeout=0.5)
        if m is not None and predicate(m):
            return m
    fail(f"timed out waiting for {what}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("connection")
    ap.add_argument("--altitude", type=float, default=2.0)
    args = ap.parse_args()

    master = mavutil.mavlink_connection(args.connection, source_system=255, source_component=190)
    if master.wait_heartbeat(timeout=STEP_TIMEOUT_S) is None:
        fail("no HEARTBEAT")
    print(f"heartbeat from system {master.target_system} component {master.target_component}")
    if master.mav_type != mavutil.mavlink.MAV_TYPE_QUADROTOR:
        fail(f"vehicle type {master.mav_type}, expected QUADROTOR")

    # GUIDED needs a position estimate: retry until the heartbeat shows it (ArduCopter
    # answers TEMPORARILY_REJECTED meanwhile)
    deadline = time.time() + STEP_TIMEOUT_S
    while True:
        master.set_mode("GUIDED")
        hb = master.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
        if hb is not None and hb.get_srcSystem() == master.target_system and hb.custom_mode == 4:
            break
        if time.time() > deadline:
            fail("GUIDED never shown in HEARTBEAT")
    print("GUIDED")

    # pre-arm: wait until SYS_STATUS says the pre-arm checks pass (as MAVSDK's "armable")
    prearm = mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK
    wait_for(master, "pre-arm checks passing",
             lambda m: m.onboard_control_sensors_health & prearm, types="SYS_STATUS")

    master.arducopter_arm()
    deadline = time.time() + STEP_TIMEOUT_S
    while not master.motors_armed():
        if time.time() > deadline:
            fail("not armed")
        master.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
    print("armed")

    master.mav.command_long_send(master.target_system, master.target_component,
                                 mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0,
                                 0, 0, 0, 0, 0, 0, args.altitude)
    ack = wait_for(master, "NAV_TAKEOFF ACK",
                   lambda m: m.command == mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, types="COMMAND_ACK")
    if ack.result != mavutil.mavlink.MAV_RESULT_ACCEPTED:
        fail(f"takeoff refused: result {ack.result}")
    g = wait_for(master, f"relative altitude {args.altitude - 0.2:.1f} m",
                 lambda m: m.relative_alt >= (args.altitude - 0.2) * 1000.0,
                 types="GLOBAL_POSITION_INT")
    print(f"reached {g.relative_alt / 1000.0:.2f} m at lat {g.lat / 1e7:.7f} lon {g.lon / 1e7:.7f}")

    master.set_mode("LAND")
    wait_for(master, "EXTENDED_SYS_STATE ON_GROUND",
             lambda m: m.landed_state == mavutil.mavlink.MAV_LANDED_STATE_ON_GROUND,
             timeout=40.0, types="EXTENDED_SYS_STATE")
    wait_for(master, "disarmed HEARTBEAT",
             lambda m: m.get_srcSystem() == master.target_system
             and not (m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED),
             types="HEARTBEAT")
    print("landed and disarmed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
