//! Checksummed values: every value the store writes is `SHA-256(key || 0 || payload) ||
//! payload`, so a damaged page, a truncated value or a value under the wrong key is detected
//! on read instead of being served.

use sha2::{Digest, Sha256};

/// Length of the checksum prefix, bytes.
pub const SUM_LEN: usize = 32;

fn sum(key: &str, payload: &[u8]) -> [u8; SUM_LEN] {
    let mut h = Sha256::new();
    h.update(key.as_bytes());
    h.update([0u8]);
    h.update(payload);
    h.finalize().into()
}

/// A payload sealed under its key.
pub struct Sealed;

impl Sealed {
    /// `checksum || payload` for storing `payload` under `key`.
    pub fn seal(key: &str, payload: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(SUM_LEN + payload.len());
        out.extend_from_slice(&sum(key, payload));
        out.extend_from_slice(payload);
        out
    }

    /// The payload of a sealed value read under `key`, or None when it fails its checksum.
    pub fn open<'a>(key: &str, stored: &'a [u8]) -> Option<&'a [u8]> {
        if stored.len() < SUM_LEN {
            return None;
        }
        let (s, payload) = stored.split_at(SUM_LEN);
        (s == sum(key, payload)).then_some(payload)
    }
}

/// Lower-case hex SHA-256 of `bytes` (the ETag of a served body).
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in d {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flipped_bit_or_a_moved_value_fails_the_checksum() {
        let v = Sealed::seal("j1/u.npy", b"payload");
        assert_eq!(Sealed::open("j1/u.npy", &v), Some(&b"payload"[..]));
        assert_eq!(Sealed::open("j2/u.npy", &v), None);
        for i in 0..v.len() {
            let mut w = v.clone();
            w[i] ^= 0x10;
            assert_eq!(Sealed::open("j1/u.npy", &w), None, "byte {i}");
        }
        assert_eq!(Sealed::open("j1/u.npy", &v[..10]), None);
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
