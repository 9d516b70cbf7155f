#!/usr/bin/env python3
"""Fly a served vehicle with MAVProxy, non-interactively, as a SITL user would: let it
connect and download the parameters, `wp load` a QGC WPL 110 file, `wp list`, `fence list`,
`rally list`, `mode auto`, `arm throttle`, and wait until the vehicle has flown the mission
and disarmed after landing. Fails on "fence breach", on a parameter download slower than
3 s, and on any step that times out.

Usage: mavproxy_mission.py PORT WAYPOINTS_FILE
"""

import os
import queue
import subprocess
import sys
import tempfile
import threading
import time

STEP_TIMEOUT_S = 30.0


def main():
    port, wpl = sys.argv[1], sys.argv[2]
    workdir = tempfile.mkdtemp(prefix="mavproxy-")
    proc = subprocess.Popen(
        ["mavproxy.py", f"--master=tcp:127.0.0.1:{port}",
         f"--state-basedir={workdir}", "--default-modules=wp,fence,rally,param,mode,arm,cmdlong,ftp,misc"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, bufsize=1, cwd=workdir,
    )
    lines = queue.Queue()
    seen = []

    def reader():
        for line in proc.stdout:
            line = line.rstrip()
            seen.append(line)
            print(f"mavproxy| {line}", flush=True)
            lines.put((time.time(), line))

    threading.Thread(target=reader, daemon=True).start()

    def fail(msg):
        proc.kill()
        print(f"FAIL: {msg}", file=sys.stderr)
        sys.exit(1)

    def wait_line(what, pred, timeout=STEP_TIMEOUT_S):
        deadline = time.time() + timeout
        while time.time() < deadline:
            try:
                t, line = lines.get(timeout=0.2)
            except queue.Empty:
                if proc.poll() is not None:
                    fail(f"mavproxy exited ({proc.returncode}) while waiting for {what}")
                continue
            if "fence breach" in line.lower():
                fail(f"MAVProxy reported a fence breach: {line}")
            if pred(line):
                return t, line
        fail(f"timed out waiting for {what}")

    def send(cmd):
        print(f"mavproxy< {cmd}", flush=True)
        proc.stdin.write(cmd + "\n")
        proc.stdin.flush()

    t_online, _ = wait_line("the vehicle online", lambda l: "online system" in l.lower())
    t_params, line = wait_line("the parameter download", lambda l: "Received" in l and "parameters" in l)
    took = t_params - t_online
    print(f"parameters downloaded {took:.2f} s after the vehicle came online: {line}")
    if took > 3.0:
        fail(f"parameter download took {took:.2f} s (> 3 s)")

    send(f"wp load {os.path.abspath(wpl)}")
    wait_line("the upload to finish", lambda l: "Sent all" in l or "Flight plan received" in l)
    send("wp list")
    wait_line("wp list", lambda l: "Saved" in l and "waypoints" in l or "Requesting" in l and "waypoints" in l)
    send("fence list")
    send("rally list")
    # the flight
    deadline = time.time() + STEP_TIMEOUT_S
    send("mode auto")
    wait_line("AUTO", lambda l: "Mode AUTO" in l or l.startswith("AUTO>") or "AUTO>" in l)
    send("arm throttle")
    wait_line("armed", lambda l: "Arming motors" in l or "ARMED" in l)
    wait_line("the landing and disarm", lambda l: "Disarming motors" in l, timeout=120.0)
    proc.terminate()
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
    for l in seen:
        if "fence breach" in l.lower():
            fail(f"MAVProxy reported a fence breach: {l}")
    print("flew the mission and disarmed")


if __name__ == "__main__":
    main()
