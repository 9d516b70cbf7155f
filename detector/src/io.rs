//! 16-bit depth PNG input (with a depth scale) and 8-bit mask / 16-bit depth PNG output.

use std::fs;
use std::io::{BufReader, BufWriter, Cursor};
use std::path::Path;
use thiserror::Error;

/// Why a PNG could not be read or written.
#[derive(Debug, Error)]
pub enum IoError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    File {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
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

/// Reads a 16-bit grayscale PNG file whose values are `units_per_m` per metre (1000 for
/// millimetres, 5000 for TUM RGB-D) and converts it to millimetres (rounded, saturating).
pub fn read_depth_png(path: &Path, units_per_m: f64) -> Result<DepthImage, IoError> {
    let bytes = fs::read(path).map_err(|source| IoError::File {
        path: path.display().to_string(),
        source,
    })?;
    decode_depth_png(&bytes, units_per_m)
}

/// [`read_depth_png`] on bytes in memory.
pub fn decode_depth_png(bytes: &[u8], units_per_m: f64) -> Result<DepthImage, IoError> {
    if !(units_per_m.is_finite() && units_per_m > 0.0) {
        return Err(IoError::BadScale(units_per_m));
    }
    let mut decoder = png::Decoder::new(BufReader::new(Cursor::new(bytes)));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder
        .read_info()
        .map_err(|e| IoError::NotPng(e.to_string()))?;
    let info = reader.info();
    let (w, h) = (info.width, info.height);
    let (color, bits) = (info.color_type, info.bit_depth);
    if w == 0 || h == 0 {
        return Err(IoError::Empty {
            width: w,
            height: h,
        });
    }
    if color != png::ColorType::Grayscale || bits != png::BitDepth::Sixteen {
        return Err(IoError::Format {
            bits: bits as u8,
            color: format!("{color:?}").to_lowercase(),
        });
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| IoError::NotPng("image too large".into()))?;
    let mut buf = vec![0u8; size];
    let out = reader
        .next_frame(&mut buf)
        .map_err(|e| IoError::NotPng(e.to_string()))?;
    let (width, height) = (out.width as usize, out.height as usize);
    let k = 1000.0 / units_per_m;
    let identity = (k - 1.0).abs() < 1e-12;
    let mut data = Vec::with_capacity(width * height);
    for row in buf.chunks(out.line_size).take(height) {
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

fn write_png(
    path: &Path,
    w: usize,
    h: usize,
    color: png::ColorType,
    depth: png::BitDepth,
    bytes: &[u8],
) -> Result<(), IoError> {
    let file_err = |source| IoError::File {
        path: path.display().to_string(),
        source,
    };
    let tmp = path.with_extension("png.tmp");
    {
        let f = fs::File::create(&tmp).map_err(file_err)?;
        let mut enc = png::Encoder::new(BufWriter::new(f), w as u32, h as u32);
        enc.set_color(color);
        enc.set_depth(depth);
        let mut wr = enc
            .write_header()
            .map_err(|e| IoError::Encode(e.to_string()))?;
        wr.write_image_data(bytes)
            .map_err(|e| IoError::Encode(e.to_string()))?;
        wr.finish().map_err(|e| IoError::Encode(e.to_string()))?;
    }
    fs::rename(&tmp, path).map_err(file_err)
}

/// Writes an 8-bit grayscale mask PNG (written to a temporary name, then renamed).
pub fn write_mask_png(
    path: &Path,
    width: usize,
    height: usize,
    mask: &[u8],
) -> Result<(), IoError> {
    write_png(
        path,
        width,
        height,
        png::ColorType::Grayscale,
        png::BitDepth::Eight,
        &mask[..width * height],
    )
}

/// Writes a 16-bit grayscale depth PNG in millimetres (temporary name, then renamed).
pub fn write_depth_png(
    path: &Path,
    width: usize,
    height: usize,
    depth: &[u16],
) -> Result<(), IoError> {
    let bytes: Vec<u8> = depth[..width * height]
        .iter()
        .flat_map(|d| d.to_be_bytes())
        .collect();
    write_png(
        path,
        width,
        height,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &bytes,
    )
}

/// Reads an 8-bit grayscale PNG (labels, masks).
pub fn read_mask_png(path: &Path) -> Result<(usize, usize, Vec<u8>), IoError> {
    let bytes = fs::read(path).map_err(|source| IoError::File {
        path: path.display().to_string(),
        source,
    })?;
    let mut decoder = png::Decoder::new(BufReader::new(Cursor::new(&bytes[..])));
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder
        .read_info()
        .map_err(|e| IoError::NotPng(e.to_string()))?;
    let info = reader.info();
    let (color, bits) = (info.color_type, info.bit_depth);
    if color != png::ColorType::Grayscale || bits != png::BitDepth::Eight {
        return Err(IoError::Format {
            bits: bits as u8,
            color: format!("{color:?}").to_lowercase(),
        });
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| IoError::NotPng("image too large".into()))?;
    let mut buf = vec![0u8; size];
    let out = reader
        .next_frame(&mut buf)
        .map_err(|e| IoError::NotPng(e.to_string()))?;
    let (w, h) = (out.width as usize, out.height as usize);
    let mut data = Vec::with_capacity(w * h);
    for row in buf.chunks(out.line_size).take(h) {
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
}
