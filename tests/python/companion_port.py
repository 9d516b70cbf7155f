#!/usr/bin/env python3
"""Stand in for ArduPilot SITL twice over: its JSON physics side (idle servo packets, so the
world steps) and its MAVLink port (a pymavlink tcpin listener sending HEARTBEATs), and wait
until landsim's built-in companion, connected with --companion-mavlink, asks that port for
its telemetry streams (COMMAND_LONG MAV_CMD_SET_MESSAGE_INTERVAL from system 1, component
191).

Usage: companion_port.py JSON_PORT MAVLINK_PORT
Prints one JSON line; exits non-zero with a message if that does not happen within 30 s.
"""

import json
import os
import socket
import struct
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    json_port, mav_port = int(sys.argv[1]), int(sys.argv[2])
    port = mavutil.mavlink_connection(f"tcpin:127.0.0.1:{mav_port}", source_system=1,
                                      source_component=1, dialect="ardupilotmega")
    physics = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    physics.settimeout(5)
    deadline = time.time() + 30
    count = 0
    while time.time() < deadline:
        physics.sendto(struct.pack("<HHI16H", 18458, 1200, count, *([1000] * 16)),
                       ("127.0.0.1", json_port))
        physics.recvfrom(65536)
        count += 1
        if count % 120 == 0:
            try:
                port.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_QUADROTOR,
                                        mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 3)
            except OSError:
                pass  # not connected yet
            time.sleep(0.01)
        m = port.recv_match(type="COMMAND_LONG", blocking=False)
        if m is not None:
            if m.command != mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
                fail(f"unexpected command {m.command}")
            src = (m.get_srcSystem(), m.get_srcComponent())
            if src != (1, 191):
                fail(f"the request came from {src}, not the companion (1, 191)")
            print(json.dumps({"frames": count, "message_id": m.param1}))
            return
    fail("the companion never asked the firmware's port for its streams")


if __name__ == "__main__":
    main()
