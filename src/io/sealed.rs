//! Cache files that must read back exactly or not at all: a body with its
//! SHA-256 after it, and the little-endian numbers the bodies are made of.
//! A file that is truncated, edited or of another version fails `unseal` or
//! its reader's checks and is rebuilt, never trusted.
use sha2::{Digest, Sha256};

const CHECKSUM: usize = 32;

/// `body` with its checksum after it.
pub fn seal(mut body: Vec<u8>) -> Vec<u8> {
    let sum = Sha256::digest(&body);
    body.extend_from_slice(&sum);
    body
}

/// The body of a sealed file, `None` when its checksum does not match.
pub fn unseal(bytes: &[u8]) -> Option<&[u8]> {
    let (body, sum) = bytes.split_at_checked(bytes.len().checked_sub(CHECKSUM)?)?;
    (Sha256::digest(body).as_slice() == sum).then_some(body)
}

pub fn put_u32(out: &mut Vec<u8>, n: usize) {
    out.extend_from_slice(&(n as u32).to_le_bytes());
}

pub fn put_f32s<'a>(out: &mut Vec<u8>, xs: impl IntoIterator<Item = &'a f32>) {
    for x in xs {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

/// The u32 at byte `at`.
pub fn u32_at(bytes: &[u8], at: usize) -> Option<usize> {
    let word = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(word.try_into().ok()?) as usize)
}

/// `bytes` read as f32s; `None` when they are not a whole number of them.
pub fn f32s(bytes: &[u8]) -> Option<Vec<f32>> {
    bytes.len().is_multiple_of(4).then(|| {
        bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sealed_body_reads_back_and_any_damage_is_refused() {
        let mut body = b"HEAD".to_vec();
        put_u32(&mut body, 7);
        put_f32s(&mut body, &[1.5, -2.0]);
        let sealed = seal(body.clone());
        assert_eq!(unseal(&sealed), Some(body.as_slice()));
        assert_eq!(u32_at(&body, 4), Some(7));
        assert_eq!(f32s(&body[8..]), Some(vec![1.5, -2.0]));
        let mut edited = sealed.clone();
        edited[5] ^= 1;
        assert_eq!(unseal(&edited), None);
        assert_eq!(unseal(&sealed[..sealed.len() - 1]), None);
        assert_eq!(unseal(&sealed[..10]), None);
        assert_eq!(u32_at(&body, 14), None);
        assert_eq!(f32s(&body[8..11]), None);
    }
}
