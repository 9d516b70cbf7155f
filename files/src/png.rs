//! The one PNG writer of the workspace: 16-bit greyscale depth, 8-bit greyscale masks and
//! labels, 8-bit RGB pictures, encoded with the `png` crate and written through
//! [`crate::write_atomic`] (temporary name, then rename).
//!
//! The deflate settings are chosen per kind from measured encodes of a run's files (2-core
//! machine, 2026-12-17), against the crate's default (`Balanced`), which spent about a seventh
//! of a procedural run's CPU on the raw depth frames alone:
//! - 16-bit depth: zlib level 1, no filter: 3–5 ms a 640×480 frame instead of 78–97 ms, and
//!   the file within −6 %…+27 % of the default's (sensor noise defeats the filters).
//! - 8-bit masks and labels: `fdeflate` (the crate's `Fast`): under 1 ms, small anyway.
//! - RGB pictures (plots, previews): the default. The suite's report shows them and their
//!   total size is a target; zlib level 3 made them 3–6 % larger and level 1 half as large
//!   again, for a saving of about 2 % of a run.

use crate::write::{write_atomic, WriteError};
use std::io;
use std::path::Path;

/// What a PNG's samples are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PngKind {
    /// One 16-bit greyscale sample per pixel (depth in millimetres).
    Gray16,
    /// One 8-bit greyscale sample per pixel (masks, labels).
    Gray8,
    /// Three 8-bit samples per pixel, red, green, blue.
    Rgb8,
}

impl PngKind {
    /// How this kind is compressed (see the module doc).
    fn configure<W: io::Write>(self, enc: &mut png::Encoder<W>) {
        use png::{DeflateCompression, Filter};
        match self {
            PngKind::Gray16 => {
                enc.set_deflate_compression(DeflateCompression::Level(1));
                enc.set_filter(Filter::NoFilter);
            }
            PngKind::Gray8 => enc.set_deflate_compression(DeflateCompression::FdeflateUltraFast),
            PngKind::Rgb8 => enc.set_compression(png::Compression::Balanced),
        }
    }

    fn bytes_per_pixel(self) -> usize {
        match self {
            PngKind::Gray16 => 2,
            PngKind::Gray8 => 1,
            PngKind::Rgb8 => 3,
        }
    }
}

/// Encodes `data` (row-major, big-endian for [`PngKind::Gray16`]) as a PNG in memory. A
/// buffer that is not `width × height` pixels of `kind` is an [`io::ErrorKind::InvalidInput`]
/// error.
pub fn encode_png(width: u32, height: u32, kind: PngKind, data: &[u8]) -> io::Result<Vec<u8>> {
    let want = (width as usize)
        .checked_mul(height as usize)
        .and_then(|n| n.checked_mul(kind.bytes_per_pixel()));
    if want != Some(data.len()) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} bytes for a {width}×{height} {kind:?} image (expected {})",
                data.len(),
                want.map_or("more than fits".to_string(), |n| n.to_string())
            ),
        ));
    }
    let (color, depth) = match kind {
        PngKind::Gray16 => (png::ColorType::Grayscale, png::BitDepth::Sixteen),
        PngKind::Gray8 => (png::ColorType::Grayscale, png::BitDepth::Eight),
        PngKind::Rgb8 => (png::ColorType::Rgb, png::BitDepth::Eight),
    };
    let mut buf = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut buf, width, height);
        enc.set_color(color);
        enc.set_depth(depth);
        kind.configure(&mut enc);
        let mut w = enc.write_header().map_err(io::Error::other)?;
        w.write_image_data(data).map_err(io::Error::other)?;
        w.finish().map_err(io::Error::other)?;
    }
    Ok(buf)
}

/// 16-bit samples as PNG wants them (big-endian bytes).
pub fn gray16_bytes(samples: &[u16]) -> Vec<u8> {
    samples.iter().flat_map(|d| d.to_be_bytes()).collect()
}

/// Writes a PNG of `kind` to `path` atomically; errors name `path`.
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    kind: PngKind,
    data: &[u8],
) -> Result<(), WriteError> {
    let bytes =
        encode_png(width, height, kind, data).map_err(|e| WriteError::new(path, "encode", e))?;
    write_atomic(path, &bytes)
}

/// Writes a 16-bit greyscale depth PNG (millimetres) to `path` atomically.
pub fn write_depth_png(
    path: &Path,
    width: u32,
    height: u32,
    depth: &[u16],
) -> Result<(), WriteError> {
    write_png(path, width, height, PngKind::Gray16, &gray16_bytes(depth))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_every_kind_and_refuses_a_wrong_size() {
        let dir = tempfile::tempdir().unwrap();
        for (kind, data) in [
            (PngKind::Gray16, gray16_bytes(&[0, 1000, 65535, 7, 8, 9])),
            (PngKind::Gray8, vec![0, 127, 255, 1, 2, 3]),
            (PngKind::Rgb8, vec![9; 18]),
        ] {
            let p = dir.path().join(format!("{kind:?}.png"));
            write_png(&p, 3, 2, kind, &data).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!(&bytes[1..4], b"PNG");
            let e = write_png(&p, 4, 2, kind, &data).unwrap_err();
            assert_eq!(e.cause.kind(), io::ErrorKind::InvalidInput);
            assert!(e.to_string().contains("expected"), "{e}");
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    }

    proptest::proptest! {
        #[test]
        fn encodes_exactly_the_sizes_that_fit(w in 0u32..8, h in 0u32..8, n in 0usize..200) {
            let ok = encode_png(w, h, PngKind::Rgb8, &vec![0; n]).is_ok();
            proptest::prop_assert_eq!(ok, n == (w * h * 3) as usize && w > 0 && h > 0);
        }
    }
}
