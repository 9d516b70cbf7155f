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
/// partial frame for later.
#[derive(Default)]
struct Inbox {
    buf: Vec<u8>,
    pos: usize,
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
        self.reader.get_mut().buf.extend_from_slice(bytes);
    }

    /// Decodes every complete frame queued (verifying signatures when `signing` is given).
    pub(crate) fn drain(&mut self, signing: Option<&SigningData>, out: &mut Vec<Incoming>) {
        loop {
            match self
                .reader
                .read_any_raw_message_signed::<MavMessage>(signing)
            {
                Ok(raw) => {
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
    }
}
