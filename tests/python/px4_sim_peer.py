#!/usr/bin/env python3
"""Play PX4 SITL's side of the simulator MAVLink API against `landsim serve --px4`, as
src/modules/simulation/simulator_mavlink/SimulatorMavlink.cpp does it: connect over TCP,
send a HEARTBEAT and MAV_CMD_SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION (5000 us), read
HIL_SENSOR / HIL_GPS / DISTANCE_SENSOR / HIL_STATE_QUATERNION with pymavlink, then answer
each HIL_SENSOR with one HIL_ACTUATOR_CONTROLS (mode CUSTOM | ARMED, flags LOCKSTEP).

Usage: px4_sim_peer.py PORT ACCEL_NOISE GYRO_NOISE
Steps: handshake; boot (sensors before any actuator message, at rest: accel -9.81 on body
z, gyro ~ 0, field of the dipole model, barometer fields flagged); lockstep (each actuator
message advances time_usec by exactly 2500 us); GPS at 10 Hz, distance at 20 Hz, ground
truth at the interval asked for; garbage bytes and a NaN control (counted, session goes
on); equal controls (a level climb); then silence until landsim's peer timeout. Prints one
JSON line of what it saw; exits non-zero with a message on the first failing check.
"""

import json
import math
import os
import socket
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink2  # noqa: E402

G = 9.80665
ACCEL = 0b111
GYRO = 0b111000
MAG = 0b111000000
BARO = 0b1101000000000


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


class Px4:
    def __init__(self, port):
        deadline = time.time() + 10
        while True:
            try:
                self.sock = socket.create_connection(("127.0.0.1", port), timeout=5)
                break
            except OSError:
                if time.time() > deadline:
                    fail("cannot connect")
                time.sleep(0.05)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        self.mav.robust_parsing = True
        self.queue = []

    def send(self, msg):
        self.sock.sendall(msg.pack(self.mav))

    def recv(self, type_, timeout=5.0, required=True):
        deadline = time.time() + timeout
        while True:
            while self.queue:
                m = self.queue.pop(0)
                if m.get_type() == type_:
                    return m
                self.other(m)
            left = deadline - time.time()
            if left <= 0:
                if not required:
                    return None
                fail(f"timed out waiting for {type_}")
            self.sock.settimeout(left)
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            if not data:
                fail("landsim closed the link")
            for m in self.mav.parse_buffer(data) or []:
                if m.get_type() == "BAD_DATA":
                    fail(f"bad data from landsim: {m}")
                self.queue.append(m)

    def other(self, m):
        counts = self.__dict__.setdefault("counts", {})
        counts[m.get_type()] = counts.get(m.get_type(), 0) + 1
        if m.get_type() == "HIL_STATE_QUATERNION":
            self.state = m

    def actuators(self, t_usec, controls, armed=True):
        mode = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if armed:
            mode |= mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
        c = (list(controls) + [0.0] * 16)[:16]
        self.send(mavlink2.MAVLink_hil_actuator_controls_message(t_usec, c, mode, 1))


def main():
    port, accel_noise, gyro_noise = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    px4 = Px4(port)
    seen = {}
    px4.send(mavlink2.MAVLink_heartbeat_message(0, 12, 0, 0, 0, 3))
    px4.send(mavlink2.MAVLink_command_long_message(
        0, 0, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 115, 5000, 0, 0, 0, 0, 0))

    # Boot: sensors flow before any actuator message (the first 0.2 s, the plant settling
    # onto its gear, not judged).
    for _ in range(80):
        px4.recv("HIL_SENSOR")
    boot = [px4.recv("HIL_SENSOR") for _ in range(40)]
    az = [m.zacc for m in boot]
    mean_az = sum(az) / len(az)
    if abs(mean_az + G) > 0.05:
        fail(f"at rest the mean accel z is {mean_az}")
    gyro_max = max(max(abs(m.xgyro), abs(m.ygyro), abs(m.zgyro)) for m in boot)
    if gyro_max > 6 * gyro_noise + 0.01:
        fail(f"gyro at rest up to {gyro_max}")
    for m in boot:
        if m.fields_updated & (ACCEL | GYRO | MAG) != ACCEL | GYRO | MAG:
            fail(f"fields_updated {m.fields_updated:#x} lacks accel/gyro/mag")
    with_baro = [m for m in boot if m.fields_updated & BARO == BARO]
    if not with_baro:
        fail("no barometer reading in 40 samples (50 Hz expected)")
    b = with_baro[-1]
    if not (900 < b.abs_pressure < 1020) or abs(b.pressure_alt - 584) > 5:
        fail(f"barometer {b.abs_pressure} hPa at {b.pressure_alt} m")
    mag = math.sqrt(boot[-1].xmag ** 2 + boot[-1].ymag ** 2 + boot[-1].zmag ** 2)
    if abs(mag - 0.456) > 0.01 or boot[-1].zmag >= 0:
        fail(f"magnetometer {mag} G, z {boot[-1].zmag} (dipole at Canberra: 0.456 G, up)")
    seen["rest_mean_accel_z"] = mean_az
    seen["mag_gauss"] = mag

    # Lockstep: from the first actuator message on, each advances the world exactly one
    # 2.5 ms step, and nothing moves without one.
    px4.actuators(boot[-1].time_usec, [0.0] * 4, armed=False)
    last = None
    while True:  # what the boot phase sent ahead, then the answer to the first message
        m = px4.recv("HIL_SENSOR", timeout=0.3, required=False)
        if m is None:
            break
        last = m.time_usec
    if last is None:
        fail("no answer to the first HIL_ACTUATOR_CONTROLS")
    px4.counts = {}
    for i in range(400):
        px4.actuators(last, [0.0] * 4, armed=False)
        m = px4.recv("HIL_SENSOR")
        if m.time_usec - last != 2500:
            fail(f"lockstep step {m.time_usec - last} us, expected 2500")
        last = m.time_usec
    counts = dict(px4.counts)
    seen["gps_per_s"] = counts.get("HIL_GPS", 0)
    seen["distance_per_s"] = counts.get("DISTANCE_SENSOR", 0)
    seen["state_per_s"] = counts.get("HIL_STATE_QUATERNION", 0)
    if not (9 <= seen["gps_per_s"] <= 11 and 19 <= seen["distance_per_s"] <= 21):
        fail(f"rates per simulated second: {counts}")
    if not (195 <= seen["state_per_s"] <= 205):
        fail(f"HIL_STATE_QUATERNION at 5000 us: {seen['state_per_s']} per s")

    # Garbage bytes and a NaN control: counted by landsim, the session goes on.
    px4.sock.sendall(b"\x00not mavlink at all\x01" * 64)
    time.sleep(0.2)
    px4.actuators(last, [float("nan"), 0.0, 0.0, 0.0], armed=False)
    m = px4.recv("HIL_SENSOR")
    last = m.time_usec

    # Equal controls, armed: a level climb.
    z0 = px4.state.alt
    tilt = 0.0
    for i in range(400):
        px4.actuators(last, [0.9] * 4)
        m = px4.recv("HIL_SENSOR")
        last = m.time_usec
        q = px4.state.attitude_quaternion
        w, x, y, z = q
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        tilt = max(tilt, abs(roll), abs(pitch))
    climbed = (px4.state.alt - z0) / 1000.0
    if climbed < 0.3:
        fail(f"equal controls climbed {climbed} m")
    if px4.state.vz > -30:
        fail(f"climbing, vz {px4.state.vz} cm/s")
    if math.degrees(tilt) > 1.0:
        fail(f"equal controls tilted {math.degrees(tilt)} deg")
    if m.zacc > -G - 0.5:
        fail(f"climbing, accel z {m.zacc}")
    seen["climb_m"] = climbed
    seen["last_time_usec"] = last
    print(json.dumps(seen))
    sys.stdout.flush()
    # Silence, the link open: landsim waits, then ends the run after its peer timeout.
    px4.sock.settimeout(10)
    try:
        while px4.sock.recv(65536):
            pass
    except OSError:
        pass


if __name__ == "__main__":
    main()
