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

pub mod address;
mod decoder;
pub mod signing;
mod tcp;
mod udp;

pub use address::{Address, Kind};
pub use decoder::Incoming;

use ::mavlink::dialects::ardupilotmega::MavMessage;
use ::mavlink::{MavHeader, MavlinkVersion, SigningConfig, SigningData};
use decoder::FrameReader;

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
    /// A socket could not be opened.
    #[error("{address}: {source}")]
    Io {
        /// The address being opened.
        address: String,
        /// The cause.
        source: std::io::Error,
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
    fn receive(&mut self, signing: Option<&SigningData>, out: &mut Vec<Incoming>) {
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
}

/// Every open link, sending and receiving as one.
pub struct Transports {
    links: Vec<(Address, Link)>,
    signing: Option<SigningData>,
    scratch: Vec<u8>,
}

impl std::fmt::Debug for Transports {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Transports")
            .field(
                "links",
                &self
                    .links
                    .iter()
                    .map(|(a, _)| a.to_string())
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
            let io = |source| TransportError::Io {
                address: a.to_string(),
                source,
            };
            let link = match a.kind {
                Kind::UdpOut => Link::Udp(udp::UdpLink::udpout(a.socket).map_err(io)?),
                Kind::UdpIn => Link::Udp(udp::UdpLink::udpin(a.socket).map_err(io)?),
                Kind::TcpIn => Link::Tcp(tcp::TcpLink::listen(a.socket).map_err(io)?),
            };
            links.push((a.clone(), link));
        }
        let signing = signing.map(|s| {
            SigningData::from_config(SigningConfig::new(s.key, 0, true, s.allow_unsigned))
        });
        Ok(Transports {
            links,
            signing,
            scratch: Vec::with_capacity(300),
        })
    }

    /// The addresses as opened, with the port actually bound (useful with port 0).
    pub fn local_addresses(&self) -> Vec<String> {
        self.links
            .iter()
            .map(|(a, l)| match l {
                Link::Udp(u) => u.describe(a),
                Link::Tcp(t) => t.describe(a),
            })
            .collect()
    }

    /// Connected peers over all links (TCP clients, UDP peers heard from or targeted).
    pub fn peers(&self) -> usize {
        self.links.iter().map(|(_, l)| l.peers()).sum()
    }

    /// Everything received since the last call, on every link.
    pub fn receive(&mut self) -> Vec<Incoming> {
        let mut out = Vec::new();
        for (_, l) in &mut self.links {
            l.receive(self.signing.as_ref(), &mut out);
        }
        out
    }

    /// Encodes `msg` as MAVLink 2 (signed when configured), sends it on every link and
    /// returns the bytes sent (for the telemetry log).
    pub fn send(&mut self, header: MavHeader, msg: &MavMessage) -> Result<&[u8], TransportError> {
        self.scratch.clear();
        ::mavlink::write_versioned_msg_signed(
            &mut self.scratch,
            MavlinkVersion::V2,
            header,
            msg,
            self.signing.as_ref(),
        )
        .map_err(|e| TransportError::Encode(e.to_string()))?;
        for (_, l) in &mut self.links {
            l.send(&self.scratch);
        }
        Ok(&self.scratch)
    }

    /// Sends already-encoded bytes on every link.
    pub fn send_raw(&mut self, bytes: &[u8]) {
        for (_, l) in &mut self.links {
            l.send(bytes);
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
        self.inner.drain(None, &mut out);
        out
    }
}
