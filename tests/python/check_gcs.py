#!/usr/bin/env python3
"""What ground stations ask of a served vehicle on connect, checked with pymavlink:
the GEOFENCE bits as ArduCopter sets them with no fence, home and the EKF origin before
arming, the parameter download in under 3 s, the requestable messages, TIMESYNC, the MAVFTP
NAK, the mission protocol (upload, download equal to the upload, fence and rally as empty
lists, clear) and its refusals (unsupported command and frame, NaN, too many items).

Usage: check_gcs.py CONNECTION
"""

import math
import sys
import time

from pymavlink import mavutil

M = mavutil.mavlink
STEP_TIMEOUT_S = 15.0


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def wait(master, types, pred=lambda m: True, timeout=STEP_TIMEOUT_S, what=None):
    deadline = time.time() + timeout
    while time.time() < deadline:
        m = master.recv_match(type=types, blocking=True, timeout=0.5)
        if m is not None and m.get_srcSystem() == master.target_system and pred(m):
            return m
    fail(f"timed out waiting for {what or types}")


def ack_of(master, command):
    return wait(master, "COMMAND_ACK", lambda a: a.command == command, what=f"COMMAND_ACK {command}")


def main():
    master = mavutil.mavlink_connection(sys.argv[1], source_system=255, source_component=190)
    if master.wait_heartbeat(timeout=STEP_TIMEOUT_S) is None:
        fail("no HEARTBEAT")
    ts, tc = master.target_system, master.target_component

    # GEOFENCE: not present, not enabled, healthy (MAVProxy: no "fence breach")
    s = wait(master, "SYS_STATUS")
    bit = M.MAV_SYS_STATUS_GEOFENCE
    if s.onboard_control_sensors_present & bit or s.onboard_control_sensors_enabled & bit:
        fail("GEOFENCE present/enabled with no fence")
    if not s.onboard_control_sensors_health & bit:
        fail("GEOFENCE health bit clear: ground stations report a breach")
    print("geofence bits as ArduCopter without a fence")

    # parameters: the whole list in under 3 s
    t0 = time.time()
    master.mav.param_request_list_send(ts, tc)
    seen, total = set(), None
    while total is None or len(seen) < total:
        m = wait(master, "PARAM_VALUE", what="PARAM_VALUE")
        total = m.param_count
        seen.add(m.param_index)
    took = time.time() - t0
    print(f"{total} parameters in {took:.2f} s")
    if took > 3.0:
        fail(f"parameter download took {took:.2f} s")

    # home and origin before arming (once the position estimate is good)
    deadline = time.time() + STEP_TIMEOUT_S
    while True:
        master.mav.command_long_send(ts, tc, M.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0)
        a = ack_of(master, M.MAV_CMD_GET_HOME_POSITION)
        if a.result == M.MAV_RESULT_ACCEPTED:
            break
        if time.time() > deadline:
            fail("GET_HOME_POSITION never accepted before arming")
        time.sleep(0.3)
    home = wait(master, "HOME_POSITION")
    print(f"home before arming: {home.latitude / 1e7:.7f}, {home.longitude / 1e7:.7f}")

    for name in ["GPS_GLOBAL_ORIGIN", "DISTANCE_SENSOR", "RC_CHANNELS", "SYSTEM_TIME",
                 "EKF_STATUS_REPORT", "SERVO_OUTPUT_RAW", "NAV_CONTROLLER_OUTPUT",
                 "MISSION_CURRENT", "AUTOPILOT_VERSION"]:
        msg_id = getattr(M, f"MAVLINK_MSG_ID_{name}")
        master.mav.command_long_send(ts, tc, M.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, 0, 0, 0, 0, 0, 0)
        a = ack_of(master, M.MAV_CMD_REQUEST_MESSAGE)
        if a.result != M.MAV_RESULT_ACCEPTED:
            fail(f"REQUEST_MESSAGE {name}: result {a.result}")
        m = wait(master, name, what=name)
        if name == "RC_CHANNELS" and (m.chan3_raw != 1000 or m.chan1_raw != 1500):
            fail(f"RC inputs are not SITL's (throttle low, sticks centred): {m}")
        if name == "AUTOPILOT_VERSION" and not m.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_INT:
            fail("AUTOPILOT_VERSION lacks MISSION_INT")
    print("requestable messages answered")

    # TIMESYNC
    master.mav.timesync_send(0, 123456789)
    t = wait(master, "TIMESYNC", lambda m: m.ts1 == 123456789, what="TIMESYNC reply")
    if t.tc1 <= 0:
        fail("TIMESYNC reply without our time")
    # MAVFTP: an open of @PARAM/param.pck is answered at once with a NAK
    payload = bytearray(251)
    payload[3] = 4  # OpenFileRO
    name = b"@PARAM/param.pck"
    payload[4] = len(name)
    payload[12:12 + len(name)] = name
    t0 = time.time()
    master.mav.file_transfer_protocol_send(0, ts, tc, payload)
    f = wait(master, "FILE_TRANSFER_PROTOCOL", what="MAVFTP answer")
    if f.payload[3] != 129:
        fail(f"MAVFTP answer opcode {f.payload[3]}, expected NAK (129)")
    print(f"MAVFTP NAK after {time.time() - t0:.2f} s")

    # mission upload / download
    lat, lon = home.latitude, home.longitude
    items = [
        (M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, lat, lon, home.altitude / 1000.0),
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 3.0),
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, 1.0, 0.5, 0, lat + 300, lon, 3.0),
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_DO_CHANGE_SPEED, 0, 2.0, -1, 0, 0, 0),
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_LOITER_TIME, 2.0, 0, 0, lat + 300, lon + 300, 4.0),
        (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0),
    ]

    def upload(items):
        master.mav.mission_count_send(ts, tc, len(items), M.MAV_MISSION_TYPE_MISSION)
        while True:
            m = wait(master, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], what="upload")
            if m.get_type() == "MISSION_ACK":
                return m.type
            frame, cmd, p1, p2, p3, x, y, z = items[m.seq]
            master.mav.mission_item_int_send(ts, tc, m.seq, frame, cmd, 0, 1, p1, p2, p3, 0,
                                             int(x), int(y), z, M.MAV_MISSION_TYPE_MISSION)

    r = upload(items)
    if r != M.MAV_MISSION_ACCEPTED:
        fail(f"upload refused: {r}")
    master.mav.mission_request_list_send(ts, tc, M.MAV_MISSION_TYPE_MISSION)
    c = wait(master, "MISSION_COUNT")
    if c.count != len(items):
        fail(f"download count {c.count}, uploaded {len(items)}")
    for seq in range(1, c.count):
        master.mav.mission_request_int_send(ts, tc, seq, M.MAV_MISSION_TYPE_MISSION)
        i = wait(master, "MISSION_ITEM_INT", lambda m: m.seq == seq)
        got = (i.frame, i.command, i.param1, i.param2, i.param3, i.x, i.y, i.z)
        if got != items[seq]:
            fail(f"item {seq} downloaded as {got}, uploaded {items[seq]}")
    master.mav.mission_ack_send(ts, tc, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION)
    print("download equals upload")

    for t in (M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY):
        master.mav.mission_request_list_send(ts, tc, t)
        c = wait(master, "MISSION_COUNT", lambda m: m.mission_type == t)
        if c.count != 0:
            fail(f"mission_type {t}: {c.count} items, expected an empty list")
    print("fence and rally: empty lists")

    # refusals: each leaves the stored mission as it was
    refusals = [
        ("unsupported command", (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_DO_SET_SERVO, 0, 0, 0, 0, 0, 0),
         M.MAV_MISSION_UNSUPPORTED),
        ("unsupported frame", (M.MAV_FRAME_LOCAL_NED, M.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0, 3.0),
         M.MAV_MISSION_UNSUPPORTED_FRAME),
        ("NaN altitude", (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, lat, lon, math.nan),
         M.MAV_MISSION_INVALID_PARAM7),
    ]
    for what, bad, expect in refusals:
        r = upload([items[0], bad])
        if r != expect:
            fail(f"{what}: MISSION_ACK {r}, expected {expect}")
    master.mav.mission_count_send(ts, tc, 60000, M.MAV_MISSION_TYPE_MISSION)
    a = wait(master, "MISSION_ACK")
    if a.type != M.MAV_MISSION_NO_SPACE:
        fail(f"60000 items: MISSION_ACK {a.type}, expected NO_SPACE")
    master.mav.mission_request_list_send(ts, tc, M.MAV_MISSION_TYPE_MISSION)
    c = wait(master, "MISSION_COUNT", lambda m: m.mission_type == 0)
    if c.count != len(items):
        fail("a refused upload changed the stored mission")
    print("refusals: UNSUPPORTED, UNSUPPORTED_FRAME, INVALID_PARAM7, NO_SPACE")

    master.mav.mission_clear_all_send(ts, tc, M.MAV_MISSION_TYPE_MISSION)
    a = wait(master, "MISSION_ACK")
    if a.type != M.MAV_MISSION_ACCEPTED:
        fail(f"clear refused: {a.type}")
    print("all checks passed")


if __name__ == "__main__":
    main()
