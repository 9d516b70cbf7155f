#!/usr/bin/env python3
"""Read a .tlog with pymavlink's mavlogdump and check it holds the flight.

Usage: check_tlog.py FILE.tlog   Exit 0 when mavlogdump reads it and the expected message
types are in it.
"""

import subprocess
import sys


def main():
    path = sys.argv[1]
    out = subprocess.run(
        [sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types",
         "HEARTBEAT,GLOBAL_POSITION_INT,COMMAND_ACK,EXTENDED_SYS_STATE,COMMAND_LONG", path],
        capture_output=True, text=True, timeout=60)
    if out.returncode != 0:
        print(f"FAIL: mavlogdump exit {out.returncode}: {out.stderr[-2000:]}", file=sys.stderr)
        return 1
    lines = out.stdout.splitlines()
    for needed in ["HEARTBEAT", "GLOBAL_POSITION_INT", "COMMAND_ACK", "EXTENDED_SYS_STATE",
                   "COMMAND_LONG"]:
        if not any(needed + " {" in l for l in lines):
            print(f"FAIL: no {needed} in {path} ({len(lines)} lines)", file=sys.stderr)
            return 1
    print(f"mavlogdump read {len(lines)} messages from {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
