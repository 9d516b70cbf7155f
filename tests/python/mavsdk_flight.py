#!/usr/bin/env python3
"""Fly a served vehicle with MAVSDK (the `mavsdk` package, the native C++ core), as a new
user would: wait until the vehicle is armable, arm without choosing a mode first (it
starts in STABILIZE with the throttle low, as SITL), take off, land, wait for the disarm.
With --mission: upload a take-off + 3-waypoint + land mission with mission_raw, read it
back, start it and wait until the vehicle has landed and disarmed (the caller checks in
the server's result.json that it touched down at the last waypoint, 4 m east of home).

Usage: mavsdk_flight.py PORT [--mission]
Exit 0 on success; non-zero with a message on the first step that fails or times out.
Every wait is bounded in wall-clock seconds.
"""

import argparse
import asyncio
import math
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync, MissionItem
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

STEP_TIMEOUT_S = 30.0
# MAV_FRAME / MAV_CMD numbers
GLOBAL_INT, GLOBAL_RELATIVE_ALT_INT = 5, 6
NAV_WAYPOINT, NAV_LAND, NAV_TAKEOFF = 16, 21, 22


def fail(msg):
    print(f"FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


async def wait_for(what, probe, timeout=STEP_TIMEOUT_S):
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = await probe()
        if value:
            return value
        await asyncio.sleep(0.1)
    fail(f"timed out waiting for {what}")


async def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("port", type=int)
    ap.add_argument("--mission", action="store_true")
    args = ap.parse_args()

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(f"tcpout://127.0.0.1:{args.port}")
        system = await mavsdk.first_autopilot(timeout_s=STEP_TIMEOUT_S)
        if system is None:
            fail("no autopilot found")
        action = ActionAsync(system)
        telemetry = TelemetryAsync(system)

        async def armable():
            try:
                h = await telemetry.health()
            except Exception:
                return False
            return h.is_armable and h.is_home_position_ok and h.is_global_position_ok

        await wait_for("is_armable (pre-arm bit, home, global position)", armable)
        print("armable")
        home = await telemetry.position()

        if args.mission:
            await fly_mission(system, action, telemetry, home)
        else:
            await action.arm()
            print("armed (no mode chosen)")
            await action.set_takeoff_altitude(3.0)
            await action.takeoff()

            async def up():
                return (await telemetry.position()).relative_altitude_m > 2.5

            await wait_for("3 m after takeoff", up)
            print("at 3 m")
            await action.land()
        await wait_for("disarm after landing", _disarmed(telemetry), timeout=60.0)
        print("landed and disarmed")


def _disarmed(telemetry):
    async def probe():
        return not await telemetry.armed()

    return probe


async def fly_mission(system, action, telemetry, home):
    mission = MissionRawAsync(system)
    lat0, lon0 = home.latitude_deg, home.longitude_deg
    d = 4.0 / 6378137.0 * 180.0 / math.pi  # 4 m in degrees of latitude
    dlon = d / math.cos(math.radians(lat0))
    points = [(lat0 + d, lon0), (lat0 + d, lon0 + dlon), (lat0, lon0 + dlon)]

    def item(seq, frame, command, lat, lon, alt, p1=0.0, p2=0.0):
        return MissionItem(
            seq=seq, frame=frame, command=command, current=int(seq == 1), autocontinue=1,
            param1=p1, param2=p2, param3=0.0, param4=0.0,
            x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=alt, mission_type=0,
        )

    items = [item(0, GLOBAL_INT, NAV_WAYPOINT, lat0, lon0, home.absolute_altitude_m),
             item(1, GLOBAL_RELATIVE_ALT_INT, NAV_TAKEOFF, 0, 0, 3.0)]
    for i, (la, lo) in enumerate(points):
        last_one = i == len(points) - 1
        # the last: reached within 0.5 m and held 1 s, so the landing starts above it
        items.append(item(2 + i, GLOBAL_RELATIVE_ALT_INT, NAV_WAYPOINT, la, lo, 3.0,
                          p1=1.0 if last_one else 0.0, p2=0.5 if last_one else 0.0))
    items.append(item(5, GLOBAL_RELATIVE_ALT_INT, NAV_LAND, 0, 0, 0.0))
    await mission.upload_mission(items)
    print(f"uploaded {len(items)} items")
    back = await mission.download_mission()
    got = [(i.command, i.frame, i.x, i.y, round(i.z, 3)) for i in back[1:]]
    want = [(i.command, i.frame, i.x, i.y, round(i.z, 3)) for i in items[1:]]
    if got != want:
        fail(f"downloaded mission differs:\n{got}\n{want}")
    print("downloaded the same mission")
    await action.arm()
    print("armed")
    await mission.start_mission()
    print("mission started")

    async def armed():
        return await telemetry.armed()

    await wait_for("telemetry showing armed", armed)

    async def disarmed():
        return not await telemetry.armed()

    await wait_for("landing and disarm", disarmed, timeout=90.0)
    # where it landed is checked by the caller in the server's result.json (touchdown):
    # this binding's position getter is not refreshed after the disarm
    print("mission flown, landed and disarmed")


if __name__ == "__main__":
    asyncio.run(main())
