//! The receive path shared by every link: bytes in, decoded messages out.

use std::io::Read;

use ::mavlink::dialects::ardupilotmega::MavMessage;
use ::mavlink::error::{MessageReadError, ParserError};
use ::mavlink::{MAVLinkMessageRaw, MavHeader, MavlinkReader, Message, SigningData};

/// One received frame.
// Short-lived values handed straight to the endpoint: boxing the message would cost an
// allocation per frame for nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Incoming {
    /// A decoded message.
    Message {
        /// Its header.
        header: MavHeader,
        /// The message.
        message: MavMessage,
        /// The frame as received (for the telemetry log).
        raw: Vec<u8>,
    },
    /// A CRC-valid frame of a known message id whose payload does not decode in this
    /// dialect (an enum value it lacks, such as an unknown MAV_CMD).
    Undecodable {
        /// Its header.
        header: MavHeader,
        /// The message id.
        message_id: u32,
        /// The payload (MAVLink 2 trailing zeros already restored by nothing: as received).
        payload: Vec<u8>,
        /// The frame as received.
        raw: Vec<u8>,
    },
}

/// Bytes waiting to be decoded; reads return `WouldBlock` when empty so the reader keeps a
/// partial frame for later. Its size is bounded by the caller (who reads from a socket only
/// while [`FrameReader::queued`] is under the per-tick budget).
#[derive(Default)]
struct Inbox {
    buf: Vec<u8>,
    pos: usize,
}

impl Inbox {
    fn push(&mut self, bytes: &[u8]) {
        if self.pos > 0 {
            self.buf.drain(..self.pos);
            self.pos = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    fn len(&self) -> usize {
        self.buf.len() - self.pos
    }
}

impl Read for Inbox {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let left = &self.buf[self.pos..];
        if left.is_empty() {
            return Err(std::io::ErrorKind::WouldBlock.into());
        }
        let n = left.len().min(out.len());
        out[..n].copy_from_slice(&left[..n]);
        self.pos += n;
        if self.pos == self.buf.len() {
            self.buf.clear();
            self.pos = 0;
        }
        Ok(n)
    }
}

/// The longest MAVLink frame: MAVLink 2 with a 255-byte payload and a signature.
const MAX_FRAME_SIZE: usize = ::mavlink::consts::MAX_FRAME_SIZE;

/// Bytes that cannot start a frame, appended after a datagram so that a header the datagram
/// cuts short is completed, fails its CRC and is skipped, and the parser never waits for
/// bytes of a later datagram.
const DATAGRAM_END: [u8; MAX_FRAME_SIZE] = [0; MAX_FRAME_SIZE];

/// A MAVLink 1/2 frame reader over pushed bytes.
pub(crate) struct FrameReader {
    reader: MavlinkReader<Inbox>,
}

fn raw_parts(raw: &MAVLinkMessageRaw) -> (MavHeader, u32, &[u8], &[u8]) {
    let header = MavHeader {
        system_id: raw.system_id(),
        component_id: raw.component_id(),
        sequence: raw.sequence(),
    };
    let bytes = match raw {
        MAVLinkMessageRaw::V1(r) => r.raw_bytes(),
        MAVLinkMessageRaw::V2(r) => r.raw_bytes(),
    };
    (header, raw.message_id(), raw.payload(), bytes)
}

impl FrameReader {
    pub(crate) fn new() -> FrameReader {
        FrameReader {
            reader: MavlinkReader::new(Inbox::default()),
        }
    }

    /// Queues received bytes.
    pub(crate) fn push(&mut self, bytes: &[u8]) {
        self.reader.get_mut().push(bytes);
    }

    /// Bytes queued and not yet taken by the frame decoder (which itself holds at most its
    /// fixed read-ahead buffer).
    pub(crate) fn queued(&self) -> usize {
        self.reader.get_ref().len()
    }

    /// Decodes up to `max_frames` complete frames queued (verifying signatures when
    /// `signing` is given); the rest stays queued. Returns how many frames were read
    /// (frames of unknown message ids count: they cost the same to find).
    pub(crate) fn drain(
        &mut self,
        signing: Option<&SigningData>,
        out: &mut Vec<Incoming>,
        max_frames: usize,
    ) -> usize {
        let mut frames = 0;
        while frames < max_frames {
            match self
                .reader
                .read_any_raw_message_signed::<MavMessage>(signing)
            {
                Ok(raw) => {
                    frames += 1;
                    let (header, id, payload, bytes) = raw_parts(&raw);
                    match MavMessage::parse(raw.version(), id, payload) {
                        Ok(message) => out.push(Incoming::Message {
                            header,
                            message,
                            raw: bytes.to_vec(),
                        }),
                        Err(ParserError::UnknownMessage { .. }) => {}
                        Err(_) => out.push(Incoming::Undecodable {
                            header,
                            message_id: id,
                            payload: payload.to_vec(),
                            raw: bytes.to_vec(),
                        }),
                    }
                }
                Err(MessageReadError::Io(_)) => break,
                Err(MessageReadError::Parse(_)) => continue,
            }
        }
        frames
    }

    /// Decodes one datagram as a unit: every frame wholly inside it, and nothing else. A
    /// header it cuts short (garbage, or a truncated frame) is skipped at its end instead of
    /// waiting for the next datagram, so the parser starts each datagram empty. At most
    /// `max_frames` frames are delivered; returns how many more were found and dropped.
    pub(crate) fn decode_datagram(
        &mut self,
        datagram: &[u8],
        signing: Option<&SigningData>,
        out: &mut Vec<Incoming>,
        max_frames: usize,
    ) -> usize {
        self.push(datagram);
        self.push(&DATAGRAM_END);
        let first = out.len();
        self.drain(signing, out, usize::MAX);
        // Only the last frame can reach into the padding (nothing after it can start a
        // frame); keep it only when the datagram holds it whole.
        if let Some(last) = out.get(first..).and_then(<[Incoming]>::last) {
            let raw = last.raw();
            let whole = !raw.is_empty()
                && raw.len() <= datagram.len()
                && datagram.windows(raw.len()).rev().any(|w| w == raw);
            if !whole {
                out.pop();
            }
        }
        let dropped = (out.len() - first).saturating_sub(max_frames);
        out.truncate(out.len() - dropped);
        dropped
    }
}

impl Incoming {
    /// The frame as received.
    pub fn raw(&self) -> &[u8] {
        match self {
            Incoming::Message { raw, .. } | Incoming::Undecodable { raw, .. } => raw,
        }
    }
}
