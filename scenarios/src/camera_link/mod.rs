//! The camera link: depth frames, camera info and truth out over Zenoh to companions outside
//! the process, and the lockstep acks back (`landsim serve --camera zenoh`).
//!
//! [`wire`] is the format (no I/O); `docs/CAMERA.md` describes it byte by byte. This module
//! holds both ends over the `zenoh` crate (blocking, through [`zenoh::Wait`]): the world's
//! [`CameraServer`], which listens, and a companion's [`CameraClient`], which connects.
//! Sessions are peers with multicast scouting off and explicit TCP endpoints, so nothing
//! leaves the address given (127.0.0.1 by default).

pub mod wire;

use sim::kinect::{Kinect, KinectConfig};
use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::time::{Duration, Instant};
use wire::{Ack, CameraInfo, DepthHeader, Keys, TruthPose, WireError};
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Sample, SampleKind};
use zenoh::Wait;

/// The endpoint `--camera zenoh` uses when none is given.
pub const DEFAULT_ENDPOINT: &str = "tcp/127.0.0.1:7447";

/// Why the camera link failed.
#[derive(Debug, thiserror::Error)]
pub enum CameraLinkError {
    /// The `--camera` value is not `zenoh` or `zenoh:tcp/HOST:PORT`.
    #[error("camera link {given:?}: {reason}")]
    Spec {
        /// The text given.
        given: String,
        /// What was expected.
        reason: String,
    },
    /// The Zenoh session could not be opened (an endpoint that cannot be bound or reached).
    #[error("camera link {endpoint}: {message}")]
    Open {
        /// The endpoint.
        endpoint: String,
        /// Zenoh's message.
        message: String,
    },
    /// A declaration, publication or reception failed.
    #[error("camera link: {what}: {message}")]
    Zenoh {
        /// What was being done.
        what: &'static str,
        /// Zenoh's message.
        message: String,
    },
    /// A payload or name outside the wire format.
    #[error(transparent)]
    Wire(#[from] WireError),
}

fn zenoh_err(what: &'static str) -> impl FnOnce(zenoh::Error) -> CameraLinkError {
    move |e| CameraLinkError::Zenoh {
        what,
        message: e.to_string(),
    }
}

/// A checked Zenoh TCP endpoint, `tcp/HOST:PORT` with HOST an IP address (`[…]` for IPv6).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    address: SocketAddr,
}

impl Endpoint {
    /// Parses `tcp/HOST:PORT`.
    pub fn parse(text: &str) -> Result<Endpoint, CameraLinkError> {
        let bad = |reason: &str| CameraLinkError::Spec {
            given: text.to_string(),
            reason: reason.to_string(),
        };
        let rest = text.strip_prefix("tcp/").ok_or_else(|| {
            bad("expected a Zenoh TCP endpoint tcp/HOST:PORT, e.g. tcp/127.0.0.1:7447")
        })?;
        let address: SocketAddr = rest.parse().map_err(|_| {
            bad("expected tcp/HOST:PORT with HOST an IP address ([…] for IPv6) and PORT 1–65535")
        })?;
        if address.port() == 0 {
            return Err(bad(
                "expected a port 1–65535 (a companion must know the port)",
            ));
        }
        Ok(Endpoint { address })
    }

    /// The socket address.
    pub fn address(&self) -> SocketAddr {
        self.address
    }
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "tcp/{}", self.address)
    }
}

/// Parses a `--camera` value: `zenoh` (the [`DEFAULT_ENDPOINT`]) or `zenoh:ENDPOINT`.
pub fn parse_camera_spec(text: &str) -> Result<Endpoint, CameraLinkError> {
    match text.split_once(':') {
        None if text == "zenoh" => Endpoint::parse(DEFAULT_ENDPOINT),
        Some(("zenoh", endpoint)) => Endpoint::parse(endpoint),
        _ => Err(CameraLinkError::Spec {
            given: text.to_string(),
            reason: "expected zenoh or zenoh:tcp/HOST:PORT".to_string(),
        }),
    }
}

/// A peer session with multicast scouting off, listening on or connecting to `endpoint`.
fn open_session(endpoint: &Endpoint, listen: bool) -> Result<zenoh::Session, CameraLinkError> {
    let open_err = |e: zenoh::Error| CameraLinkError::Open {
        endpoint: endpoint.to_string(),
        // Zenoh appends the source location of each cause; the first cause is the message.
        message: e
            .to_string()
            .split(" at /")
            .next()
            .unwrap_or_default()
            .to_string(),
    };
    let list = format!("[\"{endpoint}\"]");
    let mut config = zenoh::Config::default();
    let (used, unused) = if listen {
        ("listen", "connect")
    } else {
        ("connect", "listen")
    };
    for (key, value) in [
        ("mode", "\"peer\""),
        ("scouting/multicast/enabled", "false"),
        (&format!("{used}/endpoints"), list.as_str()),
        (&format!("{unused}/endpoints"), "[]"),
        // Fail now, not later, when the endpoint cannot be bound or reached.
        (&format!("{used}/exit_on_failure"), "true"),
        ("connect/timeout_ms", "2000"),
    ] {
        config.insert_json5(key, value).map_err(open_err)?;
    }
    zenoh::open(config).wait().map_err(open_err)
}

/// What [`CameraServer::publish`] sends for one delivered frame.
#[derive(Debug, Clone, Copy)]
pub struct Delivery<'a> {
    /// The sample's header.
    pub header: DepthHeader,
    /// The image.
    pub depth: &'a [u16],
    /// Truth at the shutter.
    pub truth: &'a TruthPose,
}

/// The world's end: publishes frames, camera info and truth; tracks the companions'
/// liveliness tokens and receives their acks.
pub struct CameraServer {
    keys: Keys,
    endpoint: Endpoint,
    depth: Publisher<'static>,
    info: Publisher<'static>,
    truth: Publisher<'static>,
    acks: Subscriber<FifoChannelHandler<Sample>>,
    tokens: Subscriber<FifoChannelHandler<Sample>>,
    alive: BTreeSet<String>,
    buffer: Vec<u8>,
    // Declared last, dropped last.
    _session: zenoh::Session,
}

impl std::fmt::Debug for CameraServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraServer")
            .field("endpoint", &self.endpoint.to_string())
            .field("vehicle", &self.keys.vehicle())
            .finish_non_exhaustive()
    }
}

impl CameraServer {
    /// Listens on `endpoint` for vehicle `vehicle`. `lockstep` publishes frames reliably
    /// (the world blocks rather than drop a frame a companion must ack); otherwise a slow
    /// subscriber loses frames and never holds up the world.
    pub fn open(
        endpoint: &Endpoint,
        vehicle: &str,
        lockstep: bool,
    ) -> Result<CameraServer, CameraLinkError> {
        let keys = Keys::new(vehicle)?;
        let session = open_session(endpoint, true)?;
        let congestion = if lockstep {
            CongestionControl::Block
        } else {
            CongestionControl::Drop
        };
        let declare = |key: String| {
            session
                .declare_publisher(key)
                .congestion_control(congestion)
                .wait()
                .map_err(zenoh_err("declaring a publisher"))
        };
        let depth = declare(keys.depth())?;
        let info = session
            .declare_publisher(keys.camera_info())
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(zenoh_err("declaring a publisher"))?;
        let truth = declare(keys.truth_pose())?;
        let acks = session
            .declare_subscriber(keys.acks())
            .wait()
            .map_err(zenoh_err("subscribing to acks"))?;
        let tokens = session
            .liveliness()
            .declare_subscriber(keys.companions())
            .history(true)
            .wait()
            .map_err(zenoh_err("subscribing to companion tokens"))?;
        Ok(CameraServer {
            keys,
            endpoint: endpoint.clone(),
            depth,
            info,
            truth,
            acks,
            tokens,
            alive: BTreeSet::new(),
            buffer: Vec::new(),
            _session: session,
        })
    }

    /// The endpoint listened on.
    pub fn endpoint(&self) -> &Endpoint {
        &self.endpoint
    }

    /// The keys in use.
    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// Publishes `camera_info`.
    pub fn publish_info(&self, info: &CameraInfo) -> Result<(), CameraLinkError> {
        self.info
            .put(info.to_json())
            .wait()
            .map_err(zenoh_err("publishing camera_info"))
    }

    /// Publishes one delivered frame: its truth, then the depth sample.
    pub fn publish(&mut self, delivery: &Delivery<'_>) -> Result<(), CameraLinkError> {
        wire::encode_depth_into(&delivery.header, delivery.depth, &mut self.buffer)?;
        self.truth
            .put(delivery.truth.to_json())
            .wait()
            .map_err(zenoh_err("publishing truth"))?;
        self.depth
            .put(self.buffer.as_slice())
            .wait()
            .map_err(zenoh_err("publishing a depth frame"))
    }

    /// Takes the token changes that arrived; the companions whose tokens are alive.
    pub fn companions(&mut self) -> &BTreeSet<String> {
        while let Ok(Some(sample)) = self.tokens.try_recv() {
            let name = Keys::last_chunk(sample.key_expr().as_str()).to_string();
            match sample.kind() {
                SampleKind::Put => self.alive.insert(name),
                SampleKind::Delete => self.alive.remove(&name),
            };
        }
        &self.alive
    }

    /// Waits until at least `n` companions are alive or `deadline` passes; the companions
    /// alive then.
    pub fn wait_for_companions(&mut self, n: usize, deadline: Instant) -> &BTreeSet<String> {
        loop {
            if self.companions().len() >= n {
                break;
            }
            match self.tokens.recv_deadline(deadline) {
                Ok(Some(sample)) => {
                    let name = Keys::last_chunk(sample.key_expr().as_str()).to_string();
                    match sample.kind() {
                        SampleKind::Put => self.alive.insert(name),
                        SampleKind::Delete => self.alive.remove(&name),
                    };
                }
                _ => break,
            }
        }
        &self.alive
    }

    /// The next ack before `deadline`, with the name of the companion that sent it (the last
    /// chunk of its key). A payload outside the format is returned as its error, with the
    /// name, so the caller can report it and go on waiting.
    pub fn next_ack(&self, deadline: Instant) -> Option<(String, Result<Ack, WireError>)> {
        let sample = self.acks.recv_deadline(deadline).ok().flatten()?;
        let name = Keys::last_chunk(sample.key_expr().as_str()).to_string();
        Some((name, Ack::decode(&sample.payload().to_bytes())))
    }
}

/// A companion's end: subscribes to the frames (and optionally camera info and truth),
/// declares its liveliness token, sends acks.
pub struct CameraClient {
    keys: Keys,
    name: String,
    depth: Subscriber<FifoChannelHandler<Sample>>,
    info: Subscriber<FifoChannelHandler<Sample>>,
    ack: Publisher<'static>,
    token: Option<zenoh::liveliness::LivelinessToken>,
    session: zenoh::Session,
}

impl std::fmt::Debug for CameraClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraClient")
            .field("vehicle", &self.keys.vehicle())
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl CameraClient {
    /// Connects to `endpoint` as companion `name` of vehicle `vehicle` and subscribes to its
    /// frames and camera info (before any token, so a registered companion misses no frame).
    pub fn connect(
        endpoint: &Endpoint,
        vehicle: &str,
        name: &str,
    ) -> Result<CameraClient, CameraLinkError> {
        let keys = Keys::new(vehicle)?;
        let ack_key = keys.ack(name)?;
        let session = open_session(endpoint, false)?;
        let depth = session
            .declare_subscriber(keys.depth())
            .wait()
            .map_err(zenoh_err("subscribing to depth frames"))?;
        let info = session
            .declare_subscriber(keys.camera_info())
            .wait()
            .map_err(zenoh_err("subscribing to camera_info"))?;
        let ack = session
            .declare_publisher(ack_key)
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(zenoh_err("declaring the ack publisher"))?;
        Ok(CameraClient {
            keys,
            name: name.to_string(),
            depth,
            info,
            ack,
            token: None,
            session,
        })
    }

    /// Declares the liveliness token `landsim/<vehicle>/companion/<name>` (in lockstep the
    /// world then waits for this companion's acks). Call it once the MAVLink link is up.
    pub fn register(&mut self) -> Result<(), CameraLinkError> {
        if self.token.is_none() {
            let key = self.keys.companion(&self.name)?;
            self.token = Some(
                self.session
                    .liveliness()
                    .declare_token(key)
                    .wait()
                    .map_err(zenoh_err("declaring the liveliness token"))?,
            );
        }
        Ok(())
    }

    /// The next depth sample's payload within `timeout` (`None` when none came).
    pub fn next_payload(&self, timeout: Duration) -> Option<Vec<u8>> {
        let sample = self.depth.recv_timeout(timeout).ok().flatten()?;
        Some(sample.payload().to_bytes().into_owned())
    }

    /// The next depth sample within `timeout`, decoded into `depth`: its header, `None` when
    /// none came, the error when the payload is outside the format.
    pub fn next_frame(
        &self,
        timeout: Duration,
        depth: &mut Vec<u16>,
    ) -> Option<Result<DepthHeader, WireError>> {
        let sample = self.depth.recv_timeout(timeout).ok().flatten()?;
        Some(wire::decode_depth_into(&sample.payload().to_bytes(), depth))
    }

    /// The latest camera_info received, if any.
    pub fn camera_info(&self) -> Option<Result<CameraInfo, WireError>> {
        let mut latest = None;
        while let Ok(Some(sample)) = self.info.try_recv() {
            latest = Some(CameraInfo::from_json(&sample.payload().to_bytes()));
        }
        latest
    }

    /// Acknowledges a frame (lockstep).
    pub fn ack(&self, ack: &Ack) -> Result<(), CameraLinkError> {
        self.ack
            .put(ack.encode().to_vec())
            .wait()
            .map_err(zenoh_err("sending an ack"))
    }
}

/// The world's camera on the link: the scenario's Kinect (error model and frame faults
/// included) feeding a [`CameraServer`], one publication per delivered frame.
pub struct CameraFeed {
    server: CameraServer,
    kinect: Kinect,
    mount: sim::kinect::camera::Mount,
    info: CameraInfo,
    period_ticks: u64,
    next_info_s: f64,
    next_seq: u64,
}

impl std::fmt::Debug for CameraFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraFeed")
            .field("server", &self.server)
            .field("next_seq", &self.next_seq)
            .finish_non_exhaustive()
    }
}

impl CameraFeed {
    /// The feed of `kinect` (built from `config`) into `server`.
    pub fn new(server: CameraServer, kinect: Kinect, config: &KinectConfig) -> CameraFeed {
        let k = config.intrinsics();
        let range = &config.errors.range;
        let (min_range_m, max_range_m) = if range.enabled {
            (range.min_m, range.max_m)
        } else {
            (0.0, f64::from(u16::MAX) * f64::from(wire::DEPTH_UNIT_M))
        };
        let info = CameraInfo {
            version: wire::VERSION,
            width: config.width,
            height: config.height,
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
            depth_unit_m: wire::DEPTH_UNIT_M,
            rate_hz: config.rate_hz,
            min_range_m,
            max_range_m,
        };
        CameraFeed {
            period_ticks: crate::runner::camera_period_ticks(&kinect),
            server,
            kinect,
            mount: config.mount,
            info,
            next_info_s: f64::NEG_INFINITY,
            next_seq: 0,
        }
    }

    /// The server (companions, acks).
    pub fn server(&mut self) -> &mut CameraServer {
        &mut self.server
    }

    /// What `camera_info` says.
    pub fn info(&self) -> &CameraInfo {
        &self.info
    }

    /// Frames published so far.
    pub fn published(&self) -> u64 {
        self.next_seq
    }

    /// Opens the shutter when physics tick `tick` is a frame time (as the runner does).
    pub fn capture_if_due(
        &mut self,
        tick: u64,
        position_m: glam::DVec3,
        attitude: glam::DQuat,
        time_s: f64,
    ) {
        if tick.is_multiple_of(self.period_ticks) {
            self.kinect.capture(position_m, attitude, time_s);
        }
    }

    /// When a frame is due at world time `now`: calls `before(delivery_time_us)` (the
    /// MAVLink barrier), publishes camera_info when a second has passed since the last,
    /// the truth and the frame; the frame's `delivery_seq`.
    pub fn deliver<E: From<CameraLinkError>>(
        &mut self,
        now: f64,
        before: impl FnOnce(u64) -> Result<(), E>,
    ) -> Result<Option<u64>, E> {
        let Some(frame) = self.kinect.poll(now) else {
            return Ok(None);
        };
        let delivery_time_us = (now * 1e6).round() as u64;
        before(delivery_time_us)?;
        if now >= self.next_info_s {
            self.server.publish_info(&self.info)?;
            self.next_info_s = now + 1.0;
        }
        let seq = self.next_seq;
        self.next_seq += 1;
        let k = &frame.intrinsics;
        let capture_time_us = (frame.capture_time_s * 1e6).round() as u64;
        let header = DepthHeader {
            delivery_seq: seq,
            frame_index: frame.frame_index,
            capture_time_us,
            delivery_time_us: delivery_time_us.max(capture_time_us),
            width: frame.width,
            height: frame.height,
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
            depth_unit_m: wire::DEPTH_UNIT_M,
            flags: if frame.stale { wire::FLAG_STALE } else { 0 },
        };
        // The vehicle at the shutter, from the camera pose: camera = vehicle · mount.
        let vehicle_attitude =
            (frame.camera_orientation * self.mount.body_from_optical().inverse()).normalize();
        let vehicle_position = frame.camera_position_m
            - vehicle_attitude * glam::DVec3::from_array(self.mount.position_m);
        let q = frame.camera_orientation;
        let truth = TruthPose {
            delivery_seq: seq,
            frame_index: frame.frame_index,
            capture_time_us,
            camera_position_m: frame.camera_position_m.to_array(),
            camera_orientation_wxyz: [q.w, q.x, q.y, q.z],
            vehicle_position_m: vehicle_position.to_array(),
        };
        self.server.publish(&Delivery {
            header,
            depth: &frame.depth_mm,
            truth: &truth,
        })?;
        Ok(Some(seq))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_specs_parse_or_say_what_is_expected() {
        assert_eq!(
            parse_camera_spec("zenoh").expect("default").to_string(),
            DEFAULT_ENDPOINT
        );
        assert_eq!(
            parse_camera_spec("zenoh:tcp/127.0.0.1:7500")
                .expect("valid")
                .address()
                .port(),
            7500
        );
        assert!(parse_camera_spec("zenoh:tcp/[::1]:7500").is_ok());
        for bad in [
            "",
            "zenoh:",
            "ros",
            "zenoh:udp/127.0.0.1:7447",
            "zenoh:tcp/127.0.0.1",
            "zenoh:tcp/127.0.0.1:0",
            "zenoh:tcp/127.0.0.1:99999",
            "zenoh:tcp/localhost:7447",
            "zenoh:tcp/127.0.0.1:7447/x",
        ] {
            let e = parse_camera_spec(bad).expect_err(bad);
            assert!(e.to_string().contains("expected"), "{bad}: {e}");
        }
    }

    proptest::proptest! {
        #[test]
        fn endpoints_round_trip_and_any_text_is_answered(
            ip in proptest::prelude::any::<[u8; 4]>(),
            port in 1u16..,
            text in ".{0,40}",
        ) {
            let e = Endpoint::parse(&format!("tcp/{}.{}.{}.{}:{port}", ip[0], ip[1], ip[2], ip[3]))
                .expect("valid");
            proptest::prop_assert_eq!(Endpoint::parse(&e.to_string()).expect("again"), e.clone());
            proptest::prop_assert_eq!(parse_camera_spec(&format!("zenoh:{e}")).expect("spec"), e);
            let _ = parse_camera_spec(&text);
        }
    }
}
