//! CRC-32/ISO-HDLC (the zlib / PNG / Ethernet CRC): reflected polynomial 0xEDB88320, initial
//! value and final xor 0xFFFFFFFF. It detects every single-bit and every burst error up to
//! 32 bits, which covers a flipped bit anywhere in a blob.

#[allow(
    clippy::indexing_slicing,
    reason = "const-evaluated: an out-of-range index fails the build"
)]
const TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// The CRC-32 of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for b in bytes {
        let idx = ((c ^ u32::from(*b)) & 0xFF) as u8;
        #[allow(clippy::indexing_slicing, reason = "a u8 index into a 256-entry table")]
        let t = TABLE[usize::from(idx)];
        c = t ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

#[cfg(test)]
mod tests {
    #[test]
    fn standard_check_value() {
        assert_eq!(super::crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(super::crc32(b""), 0);
    }
}
