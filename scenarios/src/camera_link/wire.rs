//! The camera link's wire format: the depth sample (header + image), the lockstep ack, the
//! `camera_info` and truth JSON, and the key expressions they travel on. Pure encode/decode,
//! no I/O; `docs/CAMERA.md` is the byte-level reference and the Python client
//! (`python/landsim_client`) is its other implementation.
//!
//! Every decoder refuses a malformed payload with a [`WireError`] (never a panic), and
//! reads nothing past the payload it is given.

use serde::{Deserialize, Serialize};

/// Magic of a depth sample.
pub const DEPTH_MAGIC: [u8; 4] = *b"LSDP";
/// Magic of an ack.
pub const ACK_MAGIC: [u8; 4] = *b"LSAK";
/// The wire version this module writes and reads.
pub const VERSION: u16 = 1;
/// Length of the v1 depth header, bytes (a reader skips to the sample's `header_len`, so a
/// later version may append fields).
pub const DEPTH_HEADER_LEN: usize = 88;
/// Length of an ack, bytes.
pub const ACK_LEN: usize = 32;
/// Metres per depth count (the image is millimetres).
pub const DEPTH_UNIT_M: f32 = 0.001;
/// Flag bit: the image repeats an earlier frame (a stale repeat).
pub const FLAG_STALE: u32 = 1;
/// The largest image a sample may carry, pixels per side (far above any depth camera; it
/// bounds what a decoder allocates).
pub const MAX_SIDE_PX: u32 = 8192;

/// Why a payload or a name was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    /// Fewer bytes than the fixed part needs.
    #[error("{what}: {len} bytes, expected at least {need}")]
    Short {
        /// Which payload.
        what: &'static str,
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        need: usize,
    },
    /// The magic is not the expected one.
    #[error("{what}: magic {found:?}, expected {expected:?}")]
    Magic {
        /// Which payload.
        what: &'static str,
        /// The first four bytes.
        found: [u8; 4],
        /// The magic of this payload.
        expected: [u8; 4],
    },
    /// A version this reader does not know.
    #[error("{what}: version {version}, expected {}", VERSION)]
    Version {
        /// Which payload.
        what: &'static str,
        /// The version found.
        version: u16,
    },
    /// A field outside its range.
    #[error("{what}: field {field} = {value}, expected {expected}")]
    Field {
        /// Which payload.
        what: &'static str,
        /// The field.
        field: &'static str,
        /// Its value, as text.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The image length does not match width × height.
    #[error("depth sample: {len} bytes, expected {expected} (header {header_len} + 2 × {width} × {height})")]
    Length {
        /// Bytes given.
        len: usize,
        /// Bytes expected.
        expected: usize,
        /// Header length.
        header_len: usize,
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
    },
    /// A JSON payload that does not parse or fails its checks.
    #[error("{what}: {message}")]
    Json {
        /// Which payload.
        what: &'static str,
        /// The parser's or the check's message.
        message: String,
    },
    /// A vehicle or companion name that cannot be one chunk of a key expression.
    #[error("{what} {name:?}: expected 1–64 characters of letters, digits, '_', '-' or '.'")]
    Name {
        /// `vehicle` or `companion name`.
        what: &'static str,
        /// The name given.
        name: String,
    },
}

/// The fixed header of a depth sample (the metadata of one delivered frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthHeader {
    /// 0, 1, 2 … one per publication; acks name it.
    pub delivery_seq: u64,
    /// Capture index of the image content (a stale repeat repeats an older one).
    pub frame_index: u64,
    /// World time of the shutter, microseconds.
    pub capture_time_us: u64,
    /// World time of the publication, microseconds.
    pub delivery_time_us: u64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Metres per depth count.
    pub depth_unit_m: f32,
    /// Flag bits ([`FLAG_STALE`]); unknown bits are kept and ignored.
    pub flags: u32,
}

impl DepthHeader {
    /// Whether the image repeats an earlier frame.
    pub fn stale(&self) -> bool {
        self.flags & FLAG_STALE != 0
    }

    /// Pixels in the image.
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    fn check(&self) -> Result<(), WireError> {
        let what = "depth sample";
        let field = |field: &'static str, value: String, expected: &str| WireError::Field {
            what,
            field,
            value,
            expected: expected.to_string(),
        };
        for (name, side) in [("width", self.width), ("height", self.height)] {
            if side == 0 || side > MAX_SIDE_PX {
                return Err(field(
                    name,
                    side.to_string(),
                    &format!("1..={MAX_SIDE_PX} pixels"),
                ));
            }
        }
        for (name, f) in [("fx", self.fx), ("fy", self.fy)] {
            if !(f.is_finite() && f > 0.0) {
                return Err(field(name, f.to_string(), "a positive finite focal length"));
            }
        }
        for (name, c) in [("cx", self.cx), ("cy", self.cy)] {
            if !c.is_finite() {
                return Err(field(name, c.to_string(), "a finite principal point"));
            }
        }
        if !(self.depth_unit_m.is_finite() && self.depth_unit_m > 0.0) {
            return Err(field(
                "depth_unit_m",
                self.depth_unit_m.to_string(),
                "a positive finite unit",
            ));
        }
        if self.delivery_time_us < self.capture_time_us {
            return Err(field(
                "delivery_time_us",
                self.delivery_time_us.to_string(),
                &format!("≥ capture_time_us ({})", self.capture_time_us),
            ));
        }
        Ok(())
    }
}

/// A decoded depth sample.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthSample {
    /// The header.
    pub header: DepthHeader,
    /// Depth counts (× `depth_unit_m` = metres along the optical axis), row-major, 0 = no
    /// reading.
    pub depth: Vec<u16>,
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut a = [0; 4];
    a.copy_from_slice(&b[at..at + 4]);
    u32::from_le_bytes(a)
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut a = [0; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(a)
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_bits(u64_at(b, at))
}

fn magic_and_version(
    what: &'static str,
    bytes: &[u8],
    need: usize,
    expected: [u8; 4],
) -> Result<(), WireError> {
    if bytes.len() < need {
        return Err(WireError::Short {
            what,
            len: bytes.len(),
            need,
        });
    }
    let mut found = [0; 4];
    found.copy_from_slice(&bytes[..4]);
    if found != expected {
        return Err(WireError::Magic {
            what,
            found,
            expected,
        });
    }
    let version = u16_at(bytes, 4);
    if version != VERSION {
        return Err(WireError::Version { what, version });
    }
    Ok(())
}

/// Writes the sample for `header` and `depth` into `out` (cleared first; reusing the buffer
/// keeps a publisher from allocating per frame). Refuses a header out of range or an image
/// of the wrong size.
pub fn encode_depth_into(
    header: &DepthHeader,
    depth: &[u16],
    out: &mut Vec<u8>,
) -> Result<(), WireError> {
    header.check()?;
    if depth.len() != header.pixels() {
        return Err(WireError::Length {
            len: DEPTH_HEADER_LEN + 2 * depth.len(),
            expected: DEPTH_HEADER_LEN + 2 * header.pixels(),
            header_len: DEPTH_HEADER_LEN,
            width: header.width,
            height: header.height,
        });
    }
    out.clear();
    out.reserve(DEPTH_HEADER_LEN + 2 * depth.len());
    out.extend_from_slice(&DEPTH_MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(DEPTH_HEADER_LEN as u16).to_le_bytes());
    for v in [
        header.delivery_seq,
        header.frame_index,
        header.capture_time_us,
        header.delivery_time_us,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&header.width.to_le_bytes());
    out.extend_from_slice(&header.height.to_le_bytes());
    for v in [header.fx, header.fy, header.cx, header.cy] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&header.depth_unit_m.to_le_bytes());
    out.extend_from_slice(&header.flags.to_le_bytes());
    for d in depth {
        out.extend_from_slice(&d.to_le_bytes());
    }
    Ok(())
}

/// The sample for `header` and `depth`.
pub fn encode_depth(header: &DepthHeader, depth: &[u16]) -> Result<Vec<u8>, WireError> {
    let mut out = Vec::new();
    encode_depth_into(header, depth, &mut out)?;
    Ok(out)
}

/// Reads the header of a depth sample and checks the payload's length (the image itself is
/// not copied): the header and the image's byte offset.
pub fn decode_depth_header(bytes: &[u8]) -> Result<(DepthHeader, usize), WireError> {
    let what = "depth sample";
    magic_and_version(what, bytes, DEPTH_HEADER_LEN, DEPTH_MAGIC)?;
    let header_len = usize::from(u16_at(bytes, 6));
    if header_len < DEPTH_HEADER_LEN {
        return Err(WireError::Field {
            what,
            field: "header_len",
            value: header_len.to_string(),
            expected: format!("≥ {DEPTH_HEADER_LEN}"),
        });
    }
    let header = DepthHeader {
        delivery_seq: u64_at(bytes, 8),
        frame_index: u64_at(bytes, 16),
        capture_time_us: u64_at(bytes, 24),
        delivery_time_us: u64_at(bytes, 32),
        width: u32_at(bytes, 40),
        height: u32_at(bytes, 44),
        fx: f64_at(bytes, 48),
        fy: f64_at(bytes, 56),
        cx: f64_at(bytes, 64),
        cy: f64_at(bytes, 72),
        depth_unit_m: f32::from_bits(u32_at(bytes, 80)),
        flags: u32_at(bytes, 84),
    };
    header.check()?;
    let expected = header_len + 2 * header.pixels();
    if bytes.len() != expected {
        return Err(WireError::Length {
            len: bytes.len(),
            expected,
            header_len,
            width: header.width,
            height: header.height,
        });
    }
    Ok((header, header_len))
}

/// Decodes a depth sample into `depth` (resized; reusing it keeps a subscriber from
/// allocating per frame).
pub fn decode_depth_into(bytes: &[u8], depth: &mut Vec<u16>) -> Result<DepthHeader, WireError> {
    let (header, offset) = decode_depth_header(bytes)?;
    depth.clear();
    depth.extend(
        bytes[offset..]
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]])),
    );
    Ok(header)
}

/// Decodes a depth sample.
pub fn decode_depth(bytes: &[u8]) -> Result<DepthSample, WireError> {
    let mut depth = Vec::new();
    let header = decode_depth_into(bytes, &mut depth)?;
    Ok(DepthSample { header, depth })
}

/// A companion's acknowledgement of one delivered frame (lockstep).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ack {
    /// The `delivery_seq` acknowledged.
    pub delivery_seq: u64,
    /// The companion's MAVLink system id (0 if it uses no MAVLink).
    pub mavlink_system: u8,
    /// The companion's MAVLink component id (0 if it uses no MAVLink).
    pub mavlink_component: u8,
    /// MAVLink messages this companion has sent to landsim since it connected, in total.
    pub mavlink_sent: u64,
}

impl Ack {
    /// The payload.
    pub fn encode(&self) -> [u8; ACK_LEN] {
        let mut out = [0u8; ACK_LEN];
        out[..4].copy_from_slice(&ACK_MAGIC);
        out[4..6].copy_from_slice(&VERSION.to_le_bytes());
        out[8..16].copy_from_slice(&self.delivery_seq.to_le_bytes());
        out[16] = self.mavlink_system;
        out[17] = self.mavlink_component;
        out[24..32].copy_from_slice(&self.mavlink_sent.to_le_bytes());
        out
    }

    /// Decodes an ack (the reserved bytes are ignored; bytes past [`ACK_LEN`] are refused).
    pub fn decode(bytes: &[u8]) -> Result<Ack, WireError> {
        let what = "ack";
        magic_and_version(what, bytes, ACK_LEN, ACK_MAGIC)?;
        if bytes.len() != ACK_LEN {
            return Err(WireError::Field {
                what,
                field: "length",
                value: bytes.len().to_string(),
                expected: format!("{ACK_LEN} bytes"),
            });
        }
        Ok(Ack {
            delivery_seq: u64_at(bytes, 8),
            mavlink_system: bytes[16],
            mavlink_component: bytes[17],
            mavlink_sent: u64_at(bytes, 24),
        })
    }
}

/// The camera's description, `landsim/<vehicle>/camera/camera_info` (JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraInfo {
    /// Wire version ([`VERSION`]).
    pub version: u16,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Metres per depth count.
    pub depth_unit_m: f32,
    /// Shutter rate, Hz.
    pub rate_hz: f64,
    /// Nearest reading, metres (nearer reads 0).
    pub min_range_m: f64,
    /// Farthest reading, metres (farther reads 0).
    pub max_range_m: f64,
}

impl CameraInfo {
    /// The JSON payload.
    pub fn to_json(&self) -> Vec<u8> {
        serde_json::to_vec(self).unwrap_or_default()
    }

    /// Parses and checks a payload.
    pub fn from_json(bytes: &[u8]) -> Result<CameraInfo, WireError> {
        let what = "camera_info";
        let info: CameraInfo = serde_json::from_slice(bytes).map_err(|e| WireError::Json {
            what,
            message: e.to_string(),
        })?;
        let bad = |message: String| Err(WireError::Json { what, message });
        if info.version != VERSION {
            return bad(format!("version {}, expected {VERSION}", info.version));
        }
        // The same ranges as a depth header's.
        DepthHeader {
            delivery_seq: 0,
            frame_index: 0,
            capture_time_us: 0,
            delivery_time_us: 0,
            width: info.width,
            height: info.height,
            fx: info.fx,
            fy: info.fy,
            cx: info.cx,
            cy: info.cy,
            depth_unit_m: info.depth_unit_m,
            flags: 0,
        }
        .check()
        .map_err(|e| WireError::Json {
            what,
            message: e.to_string(),
        })?;
        if !(info.rate_hz.is_finite() && info.rate_hz > 0.0) {
            return bad(format!("rate_hz = {}, expected > 0", info.rate_hz));
        }
        if !(info.min_range_m.is_finite()
            && info.max_range_m.is_finite()
            && 0.0 <= info.min_range_m
            && info.min_range_m < info.max_range_m)
        {
            return bad(format!(
                "range {}..{} m, expected 0 ≤ min_range_m < max_range_m",
                info.min_range_m, info.max_range_m
            ));
        }
        Ok(info)
    }
}

/// Where the camera and the vehicle were at a frame's shutter, `landsim/<vehicle>/truth/pose`
/// (JSON; for tests — a companion never needs it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthPose {
    /// The depth sample this describes.
    pub delivery_seq: u64,
    /// Capture index of the image content.
    pub frame_index: u64,
    /// World time of the shutter, microseconds.
    pub capture_time_us: u64,
    /// Camera optical centre, world ENU metres.
    pub camera_position_m: [f64; 3],
    /// Rotation optical → world (x right, y down, z forward → ENU), `[w, x, y, z]`.
    pub camera_orientation_wxyz: [f64; 4],
    /// Vehicle body origin, world ENU metres.
    pub vehicle_position_m: [f64; 3],
}

impl TruthPose {
    /// The JSON payload.
    pub fn to_json(&self) -> Vec<u8> {
        serde_json::to_vec(self).unwrap_or_default()
    }

    /// Parses a payload.
    pub fn from_json(bytes: &[u8]) -> Result<TruthPose, WireError> {
        serde_json::from_slice(bytes).map_err(|e| WireError::Json {
            what: "truth pose",
            message: e.to_string(),
        })
    }
}

/// Checks that `name` can be one chunk of a key expression: 1–64 of `[A-Za-z0-9_.-]`.
pub fn check_name(what: &'static str, name: &str) -> Result<(), WireError> {
    let ok = (1..=64).contains(&name.len())
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'));
    if ok {
        Ok(())
    } else {
        Err(WireError::Name {
            what,
            name: name.to_string(),
        })
    }
}

/// The key expressions of one vehicle's camera link.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    vehicle: String,
}

impl Keys {
    /// The keys of vehicle `vehicle` (checked by [`check_name`]).
    pub fn new(vehicle: &str) -> Result<Keys, WireError> {
        check_name("vehicle", vehicle)?;
        Ok(Keys {
            vehicle: vehicle.to_string(),
        })
    }

    /// The vehicle's name.
    pub fn vehicle(&self) -> &str {
        &self.vehicle
    }

    /// `landsim/<vehicle>/camera/depth`.
    pub fn depth(&self) -> String {
        format!("landsim/{}/camera/depth", self.vehicle)
    }

    /// `landsim/<vehicle>/camera/camera_info`.
    pub fn camera_info(&self) -> String {
        format!("landsim/{}/camera/camera_info", self.vehicle)
    }

    /// `landsim/<vehicle>/truth/pose`.
    pub fn truth_pose(&self) -> String {
        format!("landsim/{}/truth/pose", self.vehicle)
    }

    /// `landsim/<vehicle>/camera/ack/<name>`.
    pub fn ack(&self, name: &str) -> Result<String, WireError> {
        check_name("companion name", name)?;
        Ok(format!("landsim/{}/camera/ack/{name}", self.vehicle))
    }

    /// `landsim/<vehicle>/camera/ack/*`: every companion's acks.
    pub fn acks(&self) -> String {
        format!("landsim/{}/camera/ack/*", self.vehicle)
    }

    /// `landsim/<vehicle>/companion/<name>`: the liveliness token a companion declares.
    pub fn companion(&self, name: &str) -> Result<String, WireError> {
        check_name("companion name", name)?;
        Ok(format!("landsim/{}/companion/{name}", self.vehicle))
    }

    /// `landsim/<vehicle>/companion/*`: every companion's token.
    pub fn companions(&self) -> String {
        format!("landsim/{}/companion/*", self.vehicle)
    }

    /// The last chunk of `key` (the companion's name in an ack or token key).
    pub fn last_chunk(key: &str) -> &str {
        key.rsplit('/').next().unwrap_or(key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn header(width: u32, height: u32) -> DepthHeader {
        DepthHeader {
            delivery_seq: 7,
            frame_index: 5,
            capture_time_us: 1_000_000,
            delivery_time_us: 1_033_333,
            width,
            height,
            fx: 580.0,
            fy: 581.5,
            cx: 319.5,
            cy: 239.5,
            depth_unit_m: DEPTH_UNIT_M,
            flags: FLAG_STALE,
        }
    }

    #[test]
    fn header_layout_matches_the_table() {
        let h = header(2, 1);
        let bytes = encode_depth(&h, &[0x0102, 0xfffe]).expect("encodes");
        assert_eq!(bytes.len(), 88 + 4);
        assert_eq!(&bytes[0..4], b"LSDP");
        assert_eq!(u16_at(&bytes, 4), 1);
        assert_eq!(u16_at(&bytes, 6), 88);
        assert_eq!(u64_at(&bytes, 8), 7);
        assert_eq!(u64_at(&bytes, 16), 5);
        assert_eq!(u64_at(&bytes, 24), 1_000_000);
        assert_eq!(u64_at(&bytes, 32), 1_033_333);
        assert_eq!(u32_at(&bytes, 40), 2);
        assert_eq!(u32_at(&bytes, 44), 1);
        assert_eq!(f64_at(&bytes, 48), 580.0);
        assert_eq!(f64_at(&bytes, 72), 239.5);
        assert_eq!(f32::from_bits(u32_at(&bytes, 80)), 0.001);
        assert_eq!(u32_at(&bytes, 84), 1);
        assert_eq!(&bytes[88..], &[0x02, 0x01, 0xfe, 0xff]);
        assert!(decode_depth(&bytes).expect("decodes").header.stale());
    }

    #[test]
    fn a_longer_header_is_skipped() {
        let h = header(1, 1);
        let mut bytes = encode_depth(&h, &[42]).expect("encodes");
        // A later version's appended header field: 8 bytes before the image.
        bytes[6..8].copy_from_slice(&96u16.to_le_bytes());
        bytes.splice(88..88, [9u8; 8]);
        let s = decode_depth(&bytes).expect("decodes");
        assert_eq!(s.depth, vec![42]);
        assert_eq!(s.header, h);
    }

    #[test]
    fn ack_layout_matches_the_table() {
        let a = Ack {
            delivery_seq: 0x0102_0304_0506_0708,
            mavlink_system: 245,
            mavlink_component: 191,
            mavlink_sent: 12,
        };
        let b = a.encode();
        assert_eq!(&b[0..4], b"LSAK");
        assert_eq!(u16_at(&b, 4), 1);
        assert_eq!(u64_at(&b, 8), 0x0102_0304_0506_0708);
        assert_eq!((b[16], b[17]), (245, 191));
        assert_eq!(u64_at(&b, 24), 12);
        assert_eq!(Ack::decode(&b), Ok(a));
    }

    #[test]
    fn malformed_depth_samples_are_refused() {
        let good = encode_depth(&header(4, 3), &[1; 12]).expect("encodes");
        let mut bad_magic = good.clone();
        bad_magic[0] = b'X';
        assert!(matches!(
            decode_depth(&bad_magic),
            Err(WireError::Magic { .. })
        ));
        let mut bad_version = good.clone();
        bad_version[4] = 2;
        assert!(matches!(
            decode_depth(&bad_version),
            Err(WireError::Version { version: 2, .. })
        ));
        let mut short_header = good.clone();
        short_header[6] = 80;
        assert!(matches!(
            decode_depth(&short_header),
            Err(WireError::Field {
                field: "header_len",
                ..
            })
        ));
        assert!(matches!(
            decode_depth(&good[..good.len() - 1]),
            Err(WireError::Length { .. })
        ));
        let mut huge = good.clone();
        huge[40..44].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            decode_depth(&huge),
            Err(WireError::Field { field: "width", .. })
        ));
        let mut nan_fx = good.clone();
        nan_fx[48..56].copy_from_slice(&f64::NAN.to_le_bytes());
        assert!(matches!(
            decode_depth(&nan_fx),
            Err(WireError::Field { field: "fx", .. })
        ));
        assert!(matches!(
            decode_depth(&good[..10]),
            Err(WireError::Short { .. })
        ));
        assert!(encode_depth(&header(4, 3), &[1; 11]).is_err());
    }

    #[test]
    fn camera_info_round_trips_and_checks_ranges() {
        let info = CameraInfo {
            version: VERSION,
            width: 640,
            height: 480,
            fx: 580.0,
            fy: 580.0,
            cx: 319.5,
            cy: 239.5,
            depth_unit_m: DEPTH_UNIT_M,
            rate_hz: 30.0,
            min_range_m: 0.5,
            max_range_m: 5.0,
        };
        assert_eq!(CameraInfo::from_json(&info.to_json()), Ok(info.clone()));
        let bad = CameraInfo {
            rate_hz: 0.0,
            ..info.clone()
        };
        let e = CameraInfo::from_json(&bad.to_json()).expect_err("refused");
        assert!(e.to_string().contains("rate_hz"), "{e}");
        assert!(CameraInfo::from_json(b"{\"version\":1}").is_err());
        assert!(CameraInfo::from_json(b"\xff").is_err());
    }

    #[test]
    fn names_are_single_key_chunks() {
        let k = Keys::new("1").expect("valid");
        assert_eq!(k.depth(), "landsim/1/camera/depth");
        assert_eq!(k.camera_info(), "landsim/1/camera/camera_info");
        assert_eq!(k.truth_pose(), "landsim/1/truth/pose");
        assert_eq!(k.ack("py").expect("valid"), "landsim/1/camera/ack/py");
        assert_eq!(k.companion("py").expect("valid"), "landsim/1/companion/py");
        assert_eq!(Keys::last_chunk("landsim/1/companion/py"), "py");
        for bad in ["", "a/b", "*", "**", "a$b", "é", &"x".repeat(65)] {
            assert!(Keys::new(bad).is_err(), "{bad:?}");
            assert!(k.ack(bad).is_err(), "{bad:?}");
        }
    }

    fn any_header() -> impl Strategy<Value = DepthHeader> {
        (
            (any::<u64>(), any::<u64>(), any::<u64>(), any::<u32>()),
            (1u32..=16, 1u32..=16),
            (1e-3f64..1e4, 1e-3f64..1e4, -1e4f64..1e4, -1e4f64..1e4),
            (1e-6f32..1.0, any::<u32>()),
        )
            .prop_map(|((seq, index, capture, lag), (w, h), (fx, fy, cx, cy), (unit, flags))| {
                DepthHeader {
                    delivery_seq: seq,
                    frame_index: index,
                    capture_time_us: capture / 2,
                    delivery_time_us: capture / 2 + u64::from(lag),
                    width: w,
                    height: h,
                    fx,
                    fy,
                    cx,
                    cy,
                    depth_unit_m: unit,
                    flags,
                }
            })
    }

    proptest! {
        #[test]
        fn depth_round_trips(h in any_header(), seed in any::<u16>()) {
            let depth: Vec<u16> = (0..h.pixels()).map(|i| seed.wrapping_mul(i as u16 + 1)).collect();
            let bytes = encode_depth(&h, &depth).expect("encodes");
            let s = decode_depth(&bytes).expect("decodes");
            prop_assert_eq!(s.header, h);
            prop_assert_eq!(s.depth, depth);
        }

        #[test]
        fn ack_round_trips(seq in any::<u64>(), sys in any::<u8>(), comp in any::<u8>(), sent in any::<u64>()) {
            let a = Ack { delivery_seq: seq, mavlink_system: sys, mavlink_component: comp, mavlink_sent: sent };
            prop_assert_eq!(Ack::decode(&a.encode()), Ok(a));
        }

        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let _ = decode_depth(&bytes);
            let _ = Ack::decode(&bytes);
            let _ = CameraInfo::from_json(&bytes);
            let _ = TruthPose::from_json(&bytes);
        }

        #[test]
        fn corrupted_samples_never_panic(h in any_header(), at in any::<usize>(), byte in any::<u8>(), cut in any::<usize>()) {
            let depth = vec![1u16; h.pixels()];
            let mut bytes = encode_depth(&h, &depth).expect("encodes");
            let i = at % bytes.len();
            bytes[i] = byte;
            bytes.truncate(cut % (bytes.len() + 1));
            if let Ok(s) = decode_depth(&bytes) {
                // Whatever decodes is self-consistent.
                prop_assert_eq!(s.depth.len(), s.header.pixels());
            }
            let mut ack = Ack { delivery_seq: 1, mavlink_system: 1, mavlink_component: 1, mavlink_sent: 1 }.encode().to_vec();
            ack[i % ACK_LEN] = byte;
            ack.truncate(cut % (ACK_LEN + 1));
            let _ = Ack::decode(&ack);
        }
    }
}
