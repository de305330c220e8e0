//! Standard base64 (RFC 4648 alphabet, `=` padding), encode only: all that VTK's inline binary format needs.

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Appends the base64 encoding of `bytes` to `out`.
pub(crate) fn encode_into(bytes: &[u8], out: &mut String) {
    out.reserve(bytes.len().div_ceil(3) * 4);
    let mut chunks = bytes.chunks_exact(3);
    for c in &mut chunks {
        let n = (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
        for shift in [18, 12, 6, 0] {
            out.push(ALPHABET[((n >> shift) & 63) as usize] as char);
        }
    }
    match *chunks.remainder() {
        [a] => {
            let n = u32::from(a) << 16;
            out.push(ALPHABET[((n >> 18) & 63) as usize] as char);
            out.push(ALPHABET[((n >> 12) & 63) as usize] as char);
            out.push_str("==");
        }
        [a, b] => {
            let n = (u32::from(a) << 16) | (u32::from(b) << 8);
            out.push(ALPHABET[((n >> 18) & 63) as usize] as char);
            out.push(ALPHABET[((n >> 12) & 63) as usize] as char);
            out.push(ALPHABET[((n >> 6) & 63) as usize] as char);
            out.push('=');
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::encode_into;

    fn encode(bytes: &[u8]) -> String {
        let mut s = String::new();
        encode_into(bytes, &mut s);
        s
    }

    /// Pins the encoder to the RFC 4648 section 10 test vectors, which cover all three padding cases.
    #[test]
    fn rfc4648_vectors() {
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(encode(plain.as_bytes()), encoded, "input {plain:?}");
        }
    }

    /// Pins the high bits: bytes >= 0x80 map onto the end of the alphabet.
    #[test]
    fn high_bytes() {
        assert_eq!(encode(&[0xff, 0xff, 0xff]), "////");
        assert_eq!(encode(&[0xfb, 0xef]), "++8=");
    }
}

/// Decodes standard base64 (RFC 4648 alphabet) into bytes, ignoring ASCII whitespace.
///
/// The input is read in groups of four characters, and every group may end in `=` padding: this accepts a
/// single padded block (what [`encode_into`] writes) as well as several padded blocks written one after the
/// other, which is how some VTK writers encode the byte-count header and the data of one `DataArray`.
/// Errors (as a message for the caller to wrap): a character outside the alphabet, padding anywhere but at
/// the end of a group, or a final group of fewer than four characters.
pub(crate) fn decode(text: &str) -> Result<Vec<u8>, String> {
    fn value(c: u8) -> Option<u32> {
        match c {
            b'A'..=b'Z' => Some(u32::from(c - b'A')),
            b'a'..=b'z' => Some(u32::from(c - b'a') + 26),
            b'0'..=b'9' => Some(u32::from(c - b'0') + 52),
            b'+' => Some(62),
            b'/' => Some(63),
            _ => None,
        }
    }
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let mut group = [0u8; 4];
    let mut filled = 0;
    for (position, c) in text.bytes().enumerate() {
        if c.is_ascii_whitespace() {
            continue;
        }
        if c != b'=' && value(c).is_none() {
            return Err(format!("invalid base64 character {:?} at byte {position}", c as char));
        }
        group[filled] = c;
        filled += 1;
        if filled < 4 {
            continue;
        }
        filled = 0;
        let padding = group.iter().rev().take_while(|&&g| g == b'=').count();
        if padding > 2 || group[..4 - padding].contains(&b'=') {
            return Err(format!("misplaced base64 padding before byte {position}"));
        }
        let mut n = 0u32;
        for &g in &group[..4 - padding] {
            n = (n << 6) | value(g).unwrap_or(0);
        }
        n <<= 6 * padding as u32;
        let decoded = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&decoded[..3 - padding]);
    }
    if filled != 0 {
        return Err(format!("base64 text ends in an incomplete group of {filled} characters"));
    }
    Ok(out)
}

#[cfg(test)]
mod decode_tests {
    use super::{decode, encode_into};

    /// The RFC 4648 section 10 vectors decode back, with whitespace anywhere.
    #[test]
    fn rfc4648_vectors_decode() {
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9v\n Yg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9v\tYmFy"),
        ] {
            assert_eq!(decode(encoded).unwrap(), plain.as_bytes(), "input {encoded:?}");
        }
    }

    /// Every byte value and every padding case survives encode then decode; two padded blocks in a row
    /// decode to the concatenation.
    #[test]
    fn round_trip_and_concatenated_blocks() {
        let bytes: Vec<u8> = (0..=255u8).chain(0..=255u8).collect();
        for len in 0..bytes.len() {
            let mut s = String::new();
            encode_into(&bytes[..len], &mut s);
            assert_eq!(decode(&s).unwrap(), &bytes[..len]);
        }
        let mut s = String::new();
        encode_into(b"header!!", &mut s);
        encode_into(b"data", &mut s);
        assert_eq!(decode(&s).unwrap(), b"header!!data");
    }

    /// Bad characters, misplaced padding and truncated groups are refused with a message.
    #[test]
    fn refuses_malformed_text() {
        assert!(decode("Zm9*").unwrap_err().contains("invalid base64 character"));
        assert!(decode("Z=9v").unwrap_err().contains("padding"));
        assert!(decode("Z===").unwrap_err().contains("padding"));
        assert!(decode("Zm9vY").unwrap_err().contains("incomplete"));
    }
}
