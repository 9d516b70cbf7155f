#!/usr/bin/env python3
"""Play ArduPilot SITL's side of the JSON physics backend against `landsim serve
--ardupilot-json`, byte for byte as libraries/SITL/SIM_JSON.cpp does it: servo packets
packed with `struct` ('<HHI16H', magic 18458; '<HHI32H', magic 29569) sent over UDP, and
each answer parsed the way SIM_JSON's parser does (strstr for the section and key, then
strtod / sscanf("[%f, %f, %f]")), not with a JSON library.

Usage: ardupilot_json_peer.py PORT ACCEL_NOISE GYRO_NOISE
Steps: handshake; at rest (accel -9.81 on body z, gyro ~ 0, within the noise); a repeated
frame (answered again, world not stepped); a skipped frame (stepped once); a wrong magic
and a malformed datagram (no answer, the session goes on); the 32-channel form; a PWM out
of range (answered); equal motor commands (a level climb); then silence, so the world waits
until landsim's peer timeout ends the run. Prints one JSON line of what it saw; exits
non-zero with a message on the first check that fails. Every wait is bounded.
"""

import json
import math
import re
import socket
import struct
import sys

G = 9.80665


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


# SIM_JSON.cpp's keytable: (section, key, type); the required ones must be found.
KEYTABLE = [
    ("", "timestamp", "double", True),
    ("imu", "gyro", "vector3", True),
    ("imu", "accel_body", "vector3", True),
    ("", "position", "vector3", True),
    ("", "quaternion", "quaternion", False),
    ("", "velocity", "vector3", True),
    ("", "rng_1", "float", False),
]

FLOAT = r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"


def parse_like_sim_json(line):
    """What SIM_JSON::parse_sensors reads from one nul-terminated line."""
    out = {}
    for section, key, kind, required in KEYTABLE:
        p = line.find(section)
        if p < 0:
            if required:
                fail(f"section {section!r} missing in {line!r}")
            continue
        p += len(section) + 1
        q = line.find(key, p)
        if q < 0:
            if required:
                fail(f"key {section}/{key} missing in {line!r}")
            continue
        rest = line[q + len(key) + 2:]  # skip the key's closing quote and the colon
        if kind in ("double", "float"):
            m = re.match(FLOAT, rest)
            if not m:
                fail(f"{key}: strtod reads nothing from {rest[:30]!r}")
            out[key] = float(m.group(1))
        else:
            n = 4 if kind == "quaternion" else 3
            pat = r"\[" + r"\s*,".join([FLOAT] * n) + r"\s*\]"
            m = re.match(pat, rest)
            if not m:
                fail(f"{key}: sscanf('[%f, %f, %f]') fails on {rest[:60]!r}")
            out[key] = [float(x) for x in m.groups()]
    return out


class Peer:
    def __init__(self, port):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.addr = ("127.0.0.1", port)
        self.buffer = b""

    def send(self, count, pwm, rate=1200, channels=16, magic=None):
        if magic is None:
            magic = 18458 if channels == 16 else 29569
        pwm = (list(pwm) + [0] * channels)[:channels]
        self.sock.sendto(struct.pack(f"<HHI{channels}H", magic, rate, count, *pwm), self.addr)

    def send_raw(self, data):
        self.sock.sendto(data, self.addr)

    def receive(self, timeout=5.0):
        """One answer, framed as SIM_JSON::recv_fdm frames it: the text between the last
        two newlines. None on timeout."""
        self.sock.settimeout(timeout)
        try:
            data, _ = self.sock.recvfrom(65536)
        except socket.timeout:
            return None
        if not (data.startswith(b"\n") and data.endswith(b"\n")):
            fail(f"an answer must be preceded and terminated by a newline: {data[:40]!r}...")
        text = data.decode("ascii")
        lines = text.split("\n")
        line = lines[-2]
        json.loads(line)  # also plain JSON
        return text, parse_like_sim_json(line)

    def step(self, count, pwm, **kw):
        self.send(count, pwm, **kw)
        got = self.receive()
        if got is None:
            fail(f"no answer to frame {count}")
        return got


def main():
    port, accel_noise, gyro_noise = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    peer = Peer(port)
    seen = {}
    idle = [1000] * 4

    # Handshake: the first frame is answered with the state after one 1/1200 s step.
    text, s = peer.step(0, idle)
    if not (0 < s["timestamp"] <= 0.01):
        fail(f"first timestamp {s['timestamp']}")
    if "quaternion" not in s:
        fail("no attitude in the answer")
    count = 1

    # The plant starts with its gear just clear of the ground and settles onto it in the
    # first tenth of a second; then 400 frames at rest.
    for _ in range(240):
        peer.step(count, idle)
        count += 1
    az, gyro_max = [], 0.0
    for _ in range(400):
        _, s = peer.step(count, idle)
        count += 1
        az.append(s["accel_body"][2])
        gyro_max = max(gyro_max, max(abs(g) for g in s["gyro"]))
    mean_az = sum(az) / len(az)
    sd_az = math.sqrt(sum((a - mean_az) ** 2 for a in az) / len(az))
    if abs(mean_az + G) > 0.05:
        fail(f"at rest the mean accel z is {mean_az}, expected -9.81")
    if accel_noise > 0 and not (0.5 * accel_noise < sd_az < 2.0 * accel_noise):
        fail(f"accel z spread {sd_az} does not match the configured noise {accel_noise}")
    if gyro_max > 6 * gyro_noise + 0.01:
        fail(f"gyro at rest up to {gyro_max}")
    seen["rest_mean_accel_z"] = mean_az
    seen["rest_sd_accel_z"] = sd_az
    seen["rest_gyro_max"] = gyro_max
    rest_z = s["position"][2]

    # A repeated frame: the same answer again, the world not stepped.
    last_text, last = text, s
    peer.send(count - 1, idle)
    again = peer.receive()
    if again is None:
        fail("a repeated frame was not answered")
    if again[1]["timestamp"] != s["timestamp"]:
        fail(f"a repeated frame stepped the world: {s['timestamp']} -> {again[1]['timestamp']}")
    seen["repeat_same_timestamp"] = True

    # A skipped frame: two counts missing, stepped once.
    count += 2
    _, s2 = peer.step(count, idle)
    count += 1
    dt = s2["timestamp"] - s["timestamp"]
    if abs(dt - 1 / 1200) > 1e-9:
        fail(f"a gap stepped {dt} s instead of one frame")
    seen["gap_step_s"] = dt

    # A wrong magic and a malformed datagram: ignored, no answer; the session goes on.
    peer.send(count, idle, magic=1234)
    if peer.receive(timeout=0.3) is not None:
        fail("a wrong magic was answered")
    peer.send_raw(b"\x1a\x48garbage!")
    if peer.receive(timeout=0.3) is not None:
        fail("a malformed datagram was answered")
    _, s = peer.step(count, idle)
    count += 1

    # The 32-channel form, at 400 Hz: 1/400 s per frame.
    t0 = s["timestamp"]
    _, s = peer.step(count, idle, rate=400, channels=32)
    count += 1
    if abs(s["timestamp"] - t0 - 3 / 1200) > 1e-9:
        fail(f"a 400 Hz frame stepped {s['timestamp'] - t0} s")

    # PWM out of range (below 800 us): clamped to stopped, counted, still answered.
    _, s = peer.step(count, [700, 1000, 1000, 1000])
    count += 1
    _, s = peer.step(count, idle)
    count += 1

    # Equal motor commands: a level climb.
    z0 = s["position"][2]
    climb_accel = []
    tilt_max = 0.0
    for _ in range(1200):
        _, s = peer.step(count, [1900] * 4)
        count += 1
        w, x, y, z = s["quaternion"]
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        tilt_max = max(tilt_max, abs(roll), abs(pitch))
        climb_accel.append(s["accel_body"][2])
    climbed = z0 - s["position"][2]
    if climbed < 0.5:
        fail(f"equal commands climbed only {climbed} m")
    if s["velocity"][2] > -0.5:
        fail(f"equal commands: down velocity {s['velocity'][2]}")
    if math.degrees(tilt_max) > 1.0:
        fail(f"equal commands tilted the vehicle {math.degrees(tilt_max)} deg")
    if sum(climb_accel[-100:]) / 100 > -G - 0.5:
        fail("climbing, the accelerometer should read more than 1 g up")
    seen["climb_m"] = climbed
    seen["climb_tilt_deg"] = math.degrees(tilt_max)
    seen["rest_z_ned"] = rest_z

    # Silence: the world waits; landsim ends the run after its peer timeout.
    seen["last_timestamp"] = s["timestamp"]
    seen["frames_sent"] = count
    print(json.dumps(seen))


if __name__ == "__main__":
    main()
