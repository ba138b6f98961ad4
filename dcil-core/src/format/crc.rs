//! CRC-32/ISO-HDLC (the zlib / PNG / Ethernet CRC) from the `crc` crate: reflected polynomial
//! 0xEDB88320, initial value and final xor 0xFFFFFFFF. It detects every single-bit and every
//! burst error up to 32 bits, which covers a flipped bit anywhere in a blob.

const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// The CRC-32 of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    CRC32.checksum(bytes)
}

#[cfg(test)]
mod tests {
    #[test]
    fn standard_check_value() {
        assert_eq!(super::crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(super::crc32(b""), 0);
    }
}
