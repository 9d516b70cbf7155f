//! 16-bit depth PNG input (with a depth scale) and 8-bit mask / 16-bit depth PNG output.

use landsim_files::png::{self as png_out, PngKind};
use landsim_files::Limit;
use std::io::{BufReader, Cursor};
use std::path::Path;
use thiserror::Error;

/// Why a PNG could not be read or written. Read errors do not repeat the path (the caller
/// names the file); write errors name it.
#[derive(Debug, Error)]
pub enum IoError {
    /// The file could not be read: missing, not a regular file, or over its size limit.
    #[error("{}", .0.reason())]
    Input(#[from] landsim_files::ReadError),
    /// The output could not be written (names the path and the reason).
    #[error(transparent)]
    Output(#[from] landsim_files::WriteError),
    /// The image is larger than [`MAX_IMAGE_SIDE`] a side.
    #[error("the image is {width}x{height} pixels, more than the {MAX_IMAGE_SIDE}x{MAX_IMAGE_SIDE} limit for a depth frame or mask")]
    TooLarge {
        /// Width declared in the header.
        width: u32,
        /// Height declared in the header.
        height: u32,
    },
    /// Not a decodable PNG.
    #[error("not a PNG image: {0}")]
    NotPng(String),
    /// Wrong bit depth or colour type.
    #[error("expected a 16-bit single-channel (grayscale) depth PNG, found {bits}-bit {color}")]
    Format {
        /// Bits per sample.
        bits: u8,
        /// Colour type name.
        color: String,
    },
    /// Width or height zero.
    #[error("empty image ({width}x{height})")]
    Empty {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// The depth scale is not finite and positive.
    #[error("depth scale must be a positive number of units per metre, got {0}")]
    BadScale(f64),
    /// Encoding failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
}

/// A depth image in millimetres.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// Row-major mm, 0 = no reading.
    pub data: Vec<u16>,
}

/// The widest and tallest depth or mask image read: 4096 pixels a side. A Kinect frame is
/// 640 × 480 and the largest common depth sensors stay under 2048 a side; 4096 × 4096 at 16
/// bits decodes into 32 MiB. The limit is checked from the PNG header, before decoding.
pub const MAX_IMAGE_SIDE: u32 = 4096;

/// The largest depth PNG file read: 64 MiB (an uncompressed 4096 × 4096 16-bit PNG is
/// 32 MiB; a real depth frame compresses to a few hundred KiB).
pub const DEPTH_PNG_LIMIT: Limit = Limit::new(64 * landsim_files::MIB, "a 16-bit depth PNG");

/// The largest mask or label PNG file read: 64 MiB, as [`DEPTH_PNG_LIMIT`].
pub const MASK_PNG_LIMIT: Limit = Limit::new(64 * landsim_files::MIB, "an 8-bit mask PNG");

/// What the PNG decoder may allocate beyond the image: the largest image allowed (16 bits
/// at [`MAX_IMAGE_SIDE`] a side) and 1 MiB for rows and ancillary chunks.
const DECODER_BYTES: usize = (MAX_IMAGE_SIDE as usize) * (MAX_IMAGE_SIDE as usize) * 2 + (1 << 20);

/// Reads a 16-bit grayscale PNG file whose values are `units_per_m` per metre (1000 for
/// millimetres, 5000 for TUM RGB-D) and converts it to millimetres (rounded, saturating).
///
/// The file must be a regular file of at most [`DEPTH_PNG_LIMIT`], its image at most
/// [`MAX_IMAGE_SIDE`] pixels a side.
pub fn read_depth_png(path: &Path, units_per_m: f64) -> Result<DepthImage, IoError> {
    let bytes = landsim_files::read_limited(path, DEPTH_PNG_LIMIT)?;
    decode_depth_png(&bytes, units_per_m)
}

/// Decodes a grayscale PNG of bit depth `bits` after checking its header: the colour type,
/// the bit depth and the size (at most [`MAX_IMAGE_SIDE`] a side) are known before any pixel
/// is decoded. Returns the width, the height, the row stride in bytes and the raw rows.
fn decode_gray(
    bytes: &[u8],
    bits: png::BitDepth,
) -> Result<(usize, usize, usize, Vec<u8>), IoError> {
    let limits = png::Limits {
        bytes: DECODER_BYTES,
    };
    let mut decoder = png::Decoder::new_with_limits(BufReader::new(Cursor::new(bytes)), limits);
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder.read_info().map_err(not_png)?;
    let info = reader.info();
    let (w, h) = (info.width, info.height);
    let (color, found_bits) = (info.color_type, info.bit_depth);
    if w == 0 || h == 0 {
        return Err(IoError::Empty {
            width: w,
            height: h,
        });
    }
    if color != png::ColorType::Grayscale || found_bits != bits {
        return Err(IoError::Format {
            bits: found_bits as u8,
            color: format!("{color:?}").to_lowercase(),
        });
    }
    if w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
        return Err(IoError::TooLarge {
            width: w,
            height: h,
        });
    }
    let size = reader.output_buffer_size().ok_or(IoError::TooLarge {
        width: w,
        height: h,
    })?;
    let mut buf = vec![0u8; size];
    let out = reader.next_frame(&mut buf).map_err(not_png)?;
    Ok((out.width as usize, out.height as usize, out.line_size, buf))
}

fn not_png(e: png::DecodingError) -> IoError {
    match e {
        png::DecodingError::LimitsExceeded => {
            IoError::NotPng("it needs more memory than a depth frame may".into())
        }
        e => IoError::NotPng(e.to_string()),
    }
}

/// [`read_depth_png`] on bytes in memory.
pub fn decode_depth_png(bytes: &[u8], units_per_m: f64) -> Result<DepthImage, IoError> {
    if !(units_per_m.is_finite() && units_per_m > 0.0) {
        return Err(IoError::BadScale(units_per_m));
    }
    let (width, height, line_size, buf) = decode_gray(bytes, png::BitDepth::Sixteen)?;
    let k = 1000.0 / units_per_m;
    let identity = (k - 1.0).abs() < 1e-12;
    let mut data = Vec::with_capacity(width * height);
    for row in buf.chunks(line_size).take(height) {
        for px in row.chunks_exact(2).take(width) {
            let raw = u16::from_be_bytes([px[0], px[1]]);
            data.push(if identity {
                raw
            } else {
                (f64::from(raw) * k).round().min(65535.0) as u16
            });
        }
    }
    Ok(DepthImage {
        width,
        height,
        data,
    })
}

/// A side length as PNG takes it (a side beyond `u32` is refused by the size check).
fn dim(side: usize) -> u32 {
    u32::try_from(side).unwrap_or(u32::MAX)
}

/// Writes an 8-bit grayscale mask PNG (written to a temporary name, then renamed).
pub fn write_mask_png(
    path: &Path,
    width: usize,
    height: usize,
    mask: &[u8],
) -> Result<(), IoError> {
    let mask = mask.get(..width * height).unwrap_or(mask);
    Ok(png_out::write_png(
        path,
        dim(width),
        dim(height),
        PngKind::Gray8,
        mask,
    )?)
}

/// Writes a 16-bit grayscale depth PNG in millimetres (temporary name, then renamed).
pub fn write_depth_png(
    path: &Path,
    width: usize,
    height: usize,
    depth: &[u16],
) -> Result<(), IoError> {
    let depth = depth.get(..width * height).unwrap_or(depth);
    Ok(png_out::write_depth_png(
        path,
        dim(width),
        dim(height),
        depth,
    )?)
}

/// Reads an 8-bit grayscale PNG (labels, masks): a regular file of at most
/// [`MASK_PNG_LIMIT`], at most [`MAX_IMAGE_SIDE`] pixels a side.
pub fn read_mask_png(path: &Path) -> Result<(usize, usize, Vec<u8>), IoError> {
    let bytes = landsim_files::read_limited(path, MASK_PNG_LIMIT)?;
    let (w, h, line_size, buf) = decode_gray(&bytes, png::BitDepth::Eight)?;
    let mut data = Vec::with_capacity(w * h);
    for row in buf.chunks(line_size).take(h) {
        data.extend_from_slice(&row[..w]);
    }
    Ok((w, h, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_round_trip_and_scale() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d.png");
        write_depth_png(&p, 3, 2, &[0, 1000, 5000, 65535, 2, 3]).unwrap();
        assert_eq!(
            read_depth_png(&p, 1000.0).unwrap().data,
            vec![0, 1000, 5000, 65535, 2, 3]
        );
        // TUM: 5000 units per metre → 1000 units = 200 mm.
        assert_eq!(
            read_depth_png(&p, 5000.0).unwrap().data,
            vec![0, 200, 1000, 13107, 0, 1]
        );
        assert!(matches!(read_depth_png(&p, 0.0), Err(IoError::BadScale(_))));
    }

    #[test]
    fn rejects_8_bit_and_garbage() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.png");
        write_mask_png(&p, 2, 2, &[0, 128, 255, 0]).unwrap();
        assert!(matches!(
            read_depth_png(&p, 1000.0),
            Err(IoError::Format { bits: 8, .. })
        ));
        assert_eq!(read_mask_png(&p).unwrap().2, vec![0, 128, 255, 0]);
        assert!(matches!(
            decode_depth_png(b"not a png", 1000.0),
            Err(IoError::NotPng(_))
        ));
    }

    /// A PNG whose header declares `w`×`h` 16-bit grey pixels, followed by a short IDAT.
    fn declared(w: u32, h: u32) -> Vec<u8> {
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, w, h);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Sixteen);
            let mut wr = enc.write_header().unwrap();
            wr.write_chunk(png::chunk::IDAT, &[0x78, 0x9c, 0, 0, 0])
                .unwrap();
        }
        bytes
    }

    #[test]
    fn a_huge_declared_image_is_refused_from_its_header() {
        let e = decode_depth_png(&declared(20_000, 20_000), 1000.0).unwrap_err();
        assert!(
            matches!(
                e,
                IoError::TooLarge {
                    width: 20_000,
                    height: 20_000
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("4096x4096 limit"), "{e}");
        // One pixel over on either side is refused too; the limit itself is not.
        assert!(matches!(
            decode_depth_png(&declared(MAX_IMAGE_SIDE + 1, 1), 1000.0),
            Err(IoError::TooLarge { .. })
        ));
        assert!(matches!(
            decode_depth_png(&declared(1, MAX_IMAGE_SIDE + 1), 1000.0),
            Err(IoError::TooLarge { .. })
        ));
        assert!(matches!(
            decode_depth_png(&declared(MAX_IMAGE_SIDE, 1), 1000.0),
            Err(IoError::NotPng(_))
        ));
    }

    #[test]
    fn a_failed_write_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        // The target is a folder with something in it: the final rename fails.
        let p = dir.path().join("mask.png");
        std::fs::create_dir(&p).unwrap();
        std::fs::write(p.join("x"), b"").unwrap();
        assert!(matches!(
            write_mask_png(&p, 2, 2, &[0, 1, 2, 3]),
            Err(IoError::Output(_))
        ));
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("mask.png")]);
    }

    #[test]
    fn a_folder_is_not_a_depth_png() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_depth_png(dir.path(), 1000.0).unwrap_err();
        assert!(matches!(e, IoError::Input(_)), "{e}");
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }
}
