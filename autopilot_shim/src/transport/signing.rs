//! MAVLink 2 signing keys from a file.
//!
//! The file holds either the 32 raw key bytes, 64 hexadecimal digits, or a passphrase whose
//! SHA-256 is the key (MAVProxy's `signing setup PASSPHRASE` convention).

use sha2::{Digest, Sha256};
use std::path::Path;

use super::TransportError;

/// The key a key file's content stands for.
pub fn key_from_bytes(content: &[u8]) -> Option<[u8; 32]> {
    if content.len() == 32 {
        let mut k = [0u8; 32];
        k.copy_from_slice(content);
        return Some(k);
    }
    let text = std::str::from_utf8(content).ok()?.trim();
    if text.is_empty() {
        return None;
    }
    if text.len() == 64 && text.bytes().all(|b| b.is_ascii_hexdigit()) {
        let mut k = [0u8; 32];
        for (i, byte) in k.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&text[2 * i..2 * i + 2], 16).ok()?;
        }
        return Some(k);
    }
    Some(Sha256::digest(text.as_bytes()).into())
}

/// The largest signing key file read: 4 KiB (the key is 32 bytes, 64 hex digits or a
/// passphrase; a longer file is a mistake, and a FIFO or a device is refused unread).
pub const KEY_FILE_LIMIT: landsim_files::Limit =
    landsim_files::Limit::new(4 * landsim_files::KIB, "a signing key file");

/// Reads the key file at `path` (a regular file of at most [`KEY_FILE_LIMIT`]).
pub fn load_key(path: &Path) -> Result<[u8; 32], TransportError> {
    let err = |reason: String| TransportError::Key {
        path: path.display().to_string(),
        reason,
    };
    let content = landsim_files::read_limited(path, KEY_FILE_LIMIT).map_err(|e| err(e.reason()))?;
    key_from_bytes(&content).ok_or_else(|| err("empty or not text".to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_hex_and_passphrase_keys() {
        let raw: Vec<u8> = (0u8..32).collect();
        assert_eq!(key_from_bytes(&raw).unwrap().to_vec(), raw);
        let hex: String = raw.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(
            key_from_bytes(format!("{hex}\n").as_bytes())
                .unwrap()
                .to_vec(),
            raw
        );
        // SHA-256("abc"), the FIPS 180-2 test vector
        let k = key_from_bytes(b"abc\n").unwrap();
        assert_eq!(k[0], 0xba);
        assert_eq!(k[31], 0xad);
        assert!(key_from_bytes(b"  \n").is_none());
    }
}
