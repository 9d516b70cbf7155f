"""Depth frames from landsim's simulated Kinect over Zenoh, and the lockstep ack.

    from landsim_client import Camera

    with Camera("tcp/127.0.0.1:7447", vehicle="1", name="mine") as cam:
        cam.register()                      # lockstep: the world now waits for our acks
        for frame in cam:
            z_m = frame.depth * frame.depth_unit_m
            ...                             # decide, send MAVLink
            cam.ack(frame, mavlink=master)  # master: a pymavlink connection (or None)

The format is docs/CAMERA.md of landsim; this module and landsim's
`scenarios::camera_link::wire` are its two implementations.
"""

from __future__ import annotations

import json
import queue
import struct
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
import zenoh

__all__ = [
    "Camera",
    "Frame",
    "FormatError",
    "decode_depth",
    "encode_ack",
    "DEFAULT_ENDPOINT",
]

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
DEPTH_MAGIC = b"LSDP"
ACK_MAGIC = b"LSAK"
VERSION = 1
#: magic, version, header_len, delivery_seq, frame_index, capture_us, delivery_us,
#: width, height, fx, fy, cx, cy, depth_unit_m, flags
_HEADER = struct.Struct("<4sHHQQQQIIddddfI")
HEADER_LEN = _HEADER.size  # 88
#: magic, version, reserved, delivery_seq, system, component, reserved, mavlink_sent
_ACK = struct.Struct("<4sHHQBB6xQ")
ACK_LEN = _ACK.size  # 32
FLAG_STALE = 1
MAX_SIDE_PX = 8192


class FormatError(ValueError):
    """A payload outside the camera link's format."""


@dataclass
class Frame:
    """One delivered depth frame."""

    depth: np.ndarray
    """Depth counts, uint16 (height, width), row-major; 0 = no reading (a read-only view
    of the payload: `.copy()` it to write)."""
    intrinsics: Tuple[float, float, float, float]
    """(fx, fy, cx, cy), pixels."""
    index: int
    """Capture index of the image content (a stale repeat repeats an older one)."""
    delivery_seq: int
    """One per publication; acks name it."""
    capture_time_s: float
    """World time of the shutter."""
    delivery_time_s: float
    """World time of the publication."""
    stale: bool
    """The image repeats an earlier frame."""
    depth_unit_m: float = 0.001
    """Metres per depth count."""


def decode_depth(payload: bytes) -> Frame:
    """Decodes a `landsim/<vehicle>/camera/depth` payload (raises FormatError)."""
    if len(payload) < HEADER_LEN:
        raise FormatError(f"depth sample: {len(payload)} bytes, expected at least {HEADER_LEN}")
    (magic, version, header_len, seq, index, capture_us, delivery_us, width, height,
     fx, fy, cx, cy, unit, flags) = _HEADER.unpack_from(payload)
    if magic != DEPTH_MAGIC:
        raise FormatError(f"depth sample: magic {magic!r}, expected {DEPTH_MAGIC!r}")
    if version != VERSION:
        raise FormatError(f"depth sample: version {version}, expected {VERSION}")
    if header_len < HEADER_LEN:
        raise FormatError(f"depth sample: header_len {header_len}, expected >= {HEADER_LEN}")
    if not (1 <= width <= MAX_SIDE_PX and 1 <= height <= MAX_SIDE_PX):
        raise FormatError(f"depth sample: {width}x{height} pixels, expected 1..{MAX_SIDE_PX} a side")
    expected = header_len + 2 * width * height
    if len(payload) != expected:
        raise FormatError(
            f"depth sample: {len(payload)} bytes, expected {expected} "
            f"(header {header_len} + 2 x {width} x {height})")
    depth = np.frombuffer(payload, dtype="<u2", offset=header_len).reshape(height, width)
    return Frame(
        depth=depth.astype(np.uint16, copy=False),
        intrinsics=(fx, fy, cx, cy),
        index=index,
        delivery_seq=seq,
        capture_time_s=capture_us / 1e6,
        delivery_time_s=delivery_us / 1e6,
        stale=bool(flags & FLAG_STALE),
        depth_unit_m=float(unit),
    )


def encode_ack(delivery_seq: int, system: int = 0, component: int = 0, sent: int = 0) -> bytes:
    """The `landsim/<vehicle>/camera/ack/<name>` payload."""
    return _ACK.pack(ACK_MAGIC, VERSION, 0, delivery_seq, system, component, sent)


def _check_name(what: str, name: str) -> str:
    ok = 1 <= len(name) <= 64 and all(c.isascii() and (c.isalnum() or c in "_-.") for c in name)
    if not ok:
        raise ValueError(f"{what} {name!r}: expected 1-64 characters of letters, digits, '_', '-' or '.'")
    return name


class Camera:
    """A companion's end of the camera link: frames in, acks out.

    `endpoint` is where landsim listens (`landsim serve --camera zenoh:ENDPOINT`), `vehicle`
    its `--vehicle` (default "1"), `name` this companion's name in its token and ack keys
    (default `py<process id>`). The subscription is made here, before `register()`, so a
    registered companion misses no frame. `queue_size` frames are kept for a slow reader
    (older ones are dropped; in lockstep only one is ever outstanding).
    """

    def __init__(self, endpoint: str = DEFAULT_ENDPOINT, vehicle: str = "1",
                 name: Optional[str] = None, queue_size: int = 8):
        import os

        self.vehicle = _check_name("vehicle", str(vehicle))
        self.name = _check_name("name", name if name is not None else f"py{os.getpid()}")
        self._frames: "queue.Queue[bytes]" = queue.Queue(maxsize=max(1, queue_size))
        self._info = None
        self._token = None
        conf = zenoh.Config()
        conf.insert_json5("mode", '"peer"')
        conf.insert_json5("scouting/multicast/enabled", "false")
        conf.insert_json5("scouting/gossip/enabled", "false")
        conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
        conf.insert_json5("listen/endpoints", "[]")
        self._session = zenoh.open(conf)
        base = f"landsim/{self.vehicle}"
        self._subs = [
            self._session.declare_subscriber(f"{base}/camera/depth", self._on_depth),
            self._session.declare_subscriber(f"{base}/camera/camera_info", self._on_info),
        ]
        self._ack_pub = self._session.declare_publisher(
            f"{base}/camera/ack/{self.name}",
            congestion_control=zenoh.CongestionControl.BLOCK)
        self._token_key = f"{base}/companion/{self.name}"

    def _on_depth(self, sample) -> None:
        payload = sample.payload.to_bytes()
        while True:
            try:
                self._frames.put_nowait(payload)
                return
            except queue.Full:
                try:
                    self._frames.get_nowait()
                except queue.Empty:
                    pass

    def _on_info(self, sample) -> None:
        try:
            self._info = json.loads(sample.payload.to_bytes())
        except ValueError:
            pass

    @property
    def camera_info(self) -> Optional[dict]:
        """The latest camera_info (a dict), once one arrived."""
        return self._info

    def register(self) -> None:
        """Declares this companion's liveliness token (lockstep: the world waits for its
        acks from now on). Call it once the MAVLink connection is up."""
        if self._token is None:
            self._token = self._session.liveliness().declare_token(self._token_key)

    def next(self, timeout: Optional[float] = None) -> Optional[Frame]:
        """The next frame, or None after `timeout` seconds (None: wait for ever)."""
        try:
            payload = self._frames.get(timeout=timeout)
        except queue.Empty:
            return None
        return decode_depth(payload)

    def __iter__(self):
        return self

    def __next__(self) -> Frame:
        frame = self.next()
        if frame is None:
            raise StopIteration
        return frame

    def ack(self, frame: Frame, mavlink=None) -> None:
        """Acknowledges `frame`. `mavlink` is the pymavlink connection this companion flies
        with (its srcSystem, srcComponent and total_packets_sent go into the ack), or None."""
        system = component = sent = 0
        if mavlink is not None:
            mav = mavlink.mav
            system, component, sent = mav.srcSystem, mav.srcComponent, mav.total_packets_sent
        self._ack_pub.put(encode_ack(frame.delivery_seq, system, component, sent))

    def close(self) -> None:
        """Drops the token and closes the session."""
        if self._session is not None:
            if self._token is not None:
                self._token.undeclare()
                self._token = None
            self._session.close()
            self._session = None

    def __enter__(self) -> "Camera":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
