//! Network transports for the vehicle endpoint: `udpout:HOST:PORT`, `udpin:HOST:PORT` and
//! `tcpin:HOST:PORT`, any number at once, all non-blocking.
//!
//! Receiving accepts MAVLink 1 and MAVLink 2 (pymavlink starts in MAVLink 1 until it hears a
//! MAVLink 2 frame); sending is always MAVLink 2, signed when a key is configured
//! ([`signing`]). Frames with a bad CRC, truncated frames and unknown message ids are dropped
//! by the decoder; a CRC-valid frame whose content does not decode (an enum value this
//! dialect lacks, e.g. an unknown command id) is reported as [`Incoming::Undecodable`] so the
//! caller can answer it.
//!
//! A host that is not given binds 127.0.0.1 (`tcpin:5760` = `tcpin:127.0.0.1:5760`).
//!
//! Whatever a peer sends, each [`Transports::receive`] (one per 400 Hz control tick) reads a
//! bounded amount from each peer and link ([`budget`]): a flood on one link cannot stop the
//! control loop or starve another client; TCP clients beyond [`budget::MAX_TCP_CLIENTS`] are
//! refused; each UDP peer has its own parser and every datagram is decoded on its own.
//! [`Transports::stats`] counts what was received, deferred, dropped and refused, and
//! [`Transports::take_flood_onsets`] reports each flood episode once.

pub mod address;
pub mod budget;
mod decoder;
pub mod signing;
mod tcp;
mod udp;

pub use address::{Address, Kind};
pub use budget::{FloodOnset, LinkStats};
pub use decoder::Incoming;

use ::mavlink::dialects::ardupilotmega::MavMessage;
use ::mavlink::{MavHeader, MavlinkVersion, SigningConfig, SigningData};
use budget::FloodTracker;
use decoder::FrameReader;
use std::net::SocketAddr;

/// A transport failure.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The address string is malformed.
    #[error("bad MAVLink address {address:?}: {reason} (expected udpout:HOST:PORT, udpin:HOST:PORT or tcpin:HOST:PORT)")]
    BadAddress {
        /// What was given.
        address: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A socket could not be opened (the address is in use, not local, not permitted).
    /// The cause is part of the message, not a separate source, so it is said once.
    #[error("cannot open MAVLink link {address}: {}", describe_io(.cause))]
    Io {
        /// The address being opened.
        address: String,
        /// The cause.
        cause: std::io::Error,
    },
    /// The signing key could not be read.
    #[error("signing key {path}: {reason}")]
    Key {
        /// The key file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A message could not be encoded.
    #[error("MAVLink encode failed: {0}")]
    Encode(String),
}

/// The OS error in words, with a hint for the common case of a port already taken.
fn describe_io(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::AddrInUse => {
            "the address is already in use (another landsim serve, SITL or ground station \
             listening there? pick another port, or port 0 for a free one)"
                .to_string()
        }
        std::io::ErrorKind::AddrNotAvailable => {
            "the address is not one of this machine's (bind 127.0.0.1 or 0.0.0.0)".to_string()
        }
        _ => e.to_string(),
    }
}

/// Signing settings: the 32-byte secret, and whether unsigned frames are accepted.
#[derive(Debug, Clone)]
pub struct Signing {
    /// The secret key.
    pub key: [u8; 32],
    /// Accept unsigned (and MAVLink 1) frames too.
    pub allow_unsigned: bool,
}

/// One open link.
enum Link {
    Udp(udp::UdpLink),
    Tcp(tcp::TcpLink),
}

impl Link {
    /// Receives within budget; returns the first peer that reached its budget.
    fn receive(
        &mut self,
        signing: Option<&SigningData>,
        out: &mut Vec<Incoming>,
    ) -> Option<SocketAddr> {
        match self {
            Link::Udp(l) => l.receive(signing, out),
            Link::Tcp(l) => l.receive(signing, out),
        }
    }

    fn send(&mut self, bytes: &[u8]) {
        match self {
            Link::Udp(l) => l.send(bytes),
            Link::Tcp(l) => l.send(bytes),
        }
    }

    fn peers(&self) -> usize {
        match self {
            Link::Udp(l) => l.peers(),
            Link::Tcp(l) => l.peers(),
        }
    }

    fn stats(&self) -> &LinkStats {
        match self {
            Link::Udp(l) => l.stats(),
            Link::Tcp(l) => l.stats(),
        }
    }

    /// What happens to input over budget on this kind of link (for the flood event).
    fn excess(&self) -> &'static str {
        match self {
            Link::Udp(_) => "the excess is dropped (UDP)",
            Link::Tcp(_) => "the excess waits in the kernel (TCP back-pressure)",
        }
    }
}

/// Flood onsets kept until taken; one per link per quiet second at most, so this holds
/// seconds of them for a caller that never takes them.
const MAX_QUEUED_ONSETS: usize = 64;

/// One open link with its flood bookkeeping.
struct Open {
    address: Address,
    link: Link,
    flood: FloodTracker,
    episodes: u64,
    /// The MAVLink sequence number of the next frame sent on this link: each link counts
    /// its own, as each ArduPilot channel does, so a ground station sees no gaps when
    /// another link gets messages it does not (its own stream rates).
    sequence: u8,
}

impl Open {
    /// The address with the port actually bound.
    fn describe(&self) -> String {
        match &self.link {
            Link::Udp(u) => u.describe(&self.address),
            Link::Tcp(t) => t.describe(&self.address),
        }
    }
}

/// Every open link, sending and receiving as one.
pub struct Transports {
    links: Vec<Open>,
    signing: Option<SigningData>,
    scratch: Vec<u8>,
    first: Vec<u8>,
    onsets: Vec<FloodOnset>,
}

impl std::fmt::Debug for Transports {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Transports")
            .field(
                "links",
                &self
                    .links
                    .iter()
                    .map(|o| o.address.to_string())
                    .collect::<Vec<_>>(),
            )
            .field("signing", &self.signing.is_some())
            .finish()
    }
}

impl Transports {
    /// Opens every address (non-blocking), with optional signing.
    pub fn open(
        addresses: &[Address],
        signing: Option<&Signing>,
    ) -> Result<Transports, TransportError> {
        let mut links = Vec::with_capacity(addresses.len());
        for a in addresses {
            let io = |cause| TransportError::Io {
                address: a.to_string(),
                cause,
            };
            let link = match a.kind {
                Kind::UdpOut => Link::Udp(udp::UdpLink::udpout(a.socket).map_err(io)?),
                Kind::UdpIn => Link::Udp(udp::UdpLink::udpin(a.socket).map_err(io)?),
                Kind::TcpIn => Link::Tcp(tcp::TcpLink::listen(a.socket).map_err(io)?),
            };
            links.push(Open {
                address: a.clone(),
                link,
                flood: FloodTracker::default(),
                episodes: 0,
                sequence: 0,
            });
        }
        let signing = signing.map(|s| {
            SigningData::from_config(SigningConfig::new(s.key, 0, true, s.allow_unsigned))
        });
        Ok(Transports {
            links,
            signing,
            scratch: Vec::with_capacity(300),
            first: Vec::with_capacity(300),
            onsets: Vec::new(),
        })
    }

    /// The addresses as opened, with the port actually bound (useful with port 0).
    pub fn local_addresses(&self) -> Vec<String> {
        self.links.iter().map(Open::describe).collect()
    }

    /// Connected peers over all links (TCP clients, UDP peers heard from or targeted).
    pub fn peers(&self) -> usize {
        self.links.iter().map(|o| o.link.peers()).sum()
    }

    /// What each link received and refused so far, in the order opened (addresses as
    /// bound).
    pub fn stats(&self) -> Vec<LinkStats> {
        self.local_addresses()
            .into_iter()
            .zip(&self.links)
            .map(|(address, o)| LinkStats {
                address,
                flood_episodes: o.episodes,
                ..o.link.stats().clone()
            })
            .collect()
    }

    /// What was received since the last call on every link, within each peer's and link's
    /// per-tick budget ([`budget`]); call once per control tick.
    pub fn receive(&mut self) -> Vec<Incoming> {
        self.receive_tagged().into_iter().map(|(_, m)| m).collect()
    }

    /// As [`Transports::receive`], each message with the index of the link it came in on
    /// (the order of [`Transports::open`]'s addresses), for per-link replies and stream
    /// rates.
    pub fn receive_tagged(&mut self) -> Vec<(usize, Incoming)> {
        let mut out = Vec::new();
        let mut tagged = Vec::new();
        for (index, o) in self.links.iter_mut().enumerate() {
            let hit = o.link.receive(self.signing.as_ref(), &mut out);
            tagged.extend(out.drain(..).map(|m| (index, m)));
            if o.flood.end_tick(hit.is_some()) {
                o.episodes += 1;
                if let (Some(peer), true) = (hit, self.onsets.len() < MAX_QUEUED_ONSETS) {
                    self.onsets.push(FloodOnset {
                        link: o.describe(),
                        peer,
                        excess: o.link.excess(),
                    });
                }
            }
        }
        tagged
    }

    /// How many links are open.
    pub fn link_count(&self) -> usize {
        self.links.len()
    }

    /// Encodes `msg` for link `index` into `scratch`, with that link's next sequence number.
    fn encode(
        &mut self,
        index: usize,
        header: MavHeader,
        msg: &MavMessage,
    ) -> Result<(), TransportError> {
        let sequence = match self.links.get_mut(index) {
            Some(o) => {
                let s = o.sequence;
                o.sequence = s.wrapping_add(1);
                s
            }
            None => header.sequence,
        };
        self.scratch.clear();
        ::mavlink::write_versioned_msg_signed(
            &mut self.scratch,
            MavlinkVersion::V2,
            MavHeader { sequence, ..header },
            msg,
            self.signing.as_ref(),
        )
        .map_err(|e| TransportError::Encode(e.to_string()))?;
        Ok(())
    }

    /// Sends `msg` on link `index` only (a stream at that link's rate) and returns the
    /// bytes sent; nothing is sent when there is no such link.
    pub fn send_to(
        &mut self,
        index: usize,
        header: MavHeader,
        msg: &MavMessage,
    ) -> Result<&[u8], TransportError> {
        self.encode(index, header, msg)?;
        if let Some(o) = self.links.get_mut(index) {
            o.link.send(&self.scratch);
        }
        Ok(&self.scratch)
    }

    /// The flood episodes that started since the last call: one per link per episode
    /// (budget hits with less than [`budget::FLOOD_QUIET_TICKS`] quiet ticks between).
    pub fn take_flood_onsets(&mut self) -> Vec<FloodOnset> {
        std::mem::take(&mut self.onsets)
    }

    /// Encodes `msg` as MAVLink 2 (signed when configured), sends it on every link (each
    /// with its own sequence number; `header.sequence` is used only with no link open) and
    /// returns the bytes sent on the first (for the telemetry log).
    pub fn send(&mut self, header: MavHeader, msg: &MavMessage) -> Result<&[u8], TransportError> {
        self.first.clear();
        if self.links.is_empty() {
            self.encode(usize::MAX, header, msg)?;
            self.first.extend_from_slice(&self.scratch);
        }
        for i in 0..self.links.len() {
            self.encode(i, header, msg)?;
            self.links[i].link.send(&self.scratch);
            if i == 0 {
                self.first.extend_from_slice(&self.scratch);
            }
        }
        Ok(&self.first)
    }

    /// Sends already-encoded bytes on every link.
    pub fn send_raw(&mut self, bytes: &[u8]) {
        for o in &mut self.links {
            o.link.send(bytes);
        }
    }
}

/// A reusable decoder for one byte stream (exposed for tests and fuzzing of the receive
/// path without sockets).
pub struct StreamDecoder {
    inner: FrameReader,
}

impl std::fmt::Debug for StreamDecoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StreamDecoder").finish_non_exhaustive()
    }
}

impl Default for StreamDecoder {
    fn default() -> Self {
        StreamDecoder {
            inner: FrameReader::new(),
        }
    }
}

impl StreamDecoder {
    /// An empty decoder.
    pub fn new() -> StreamDecoder {
        StreamDecoder::default()
    }

    /// Feeds `bytes` and returns every complete frame now decodable (partial frames are kept
    /// for the next call).
    pub fn feed(&mut self, bytes: &[u8]) -> Vec<Incoming> {
        let mut out = Vec::new();
        self.inner.push(bytes);
        self.inner.drain(None, &mut out, usize::MAX);
        out
    }

    /// Decodes `datagram` as one UDP datagram: only frames wholly inside it, none waiting
    /// for later bytes (what a `udpin` link does with each datagram of a peer).
    pub fn feed_datagram(&mut self, datagram: &[u8]) -> Vec<Incoming> {
        let mut out = Vec::new();
        self.inner
            .decode_datagram(datagram, None, &mut out, usize::MAX);
        out
    }
}
