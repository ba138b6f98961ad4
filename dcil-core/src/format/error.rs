use core::fmt;

/// Why a blob was refused. Every variant names the reason; nothing is half-loaded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadError {
    /// Fewer bytes than the header or the declared lengths need.
    Truncated {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        found: usize,
    },
    /// More bytes than the declared lengths account for.
    TrailingBytes {
        /// Bytes expected.
        expected: usize,
        /// Bytes given.
        found: usize,
    },
    /// Not a dcil policy blob.
    BadMagic {
        /// The first four bytes.
        found: [u8; 4],
    },
    /// A format version this build does not read.
    UnsupportedVersion {
        /// The version in the blob.
        found: u16,
    },
    /// Reserved flag bits are set.
    ReservedFlags {
        /// The flags field.
        found: u16,
    },
    /// Non-zero padding bytes before the weights.
    BadPadding,
    /// The stored CRC-32 does not match the content.
    CrcMismatch {
        /// The CRC in the blob.
        stored: u32,
        /// The CRC of the content.
        computed: u32,
    },
    /// The metadata is not canonical postcard for this version's `Meta`.
    Decode,
    /// A size in the blob differs from the compiled policy type.
    ShapeMismatch {
        /// Which size.
        what: &'static str,
        /// The compiled size.
        expected: usize,
        /// The size in the blob.
        found: usize,
    },
    /// NaN or an infinity where a finite value is required.
    NonFinite {
        /// Which field.
        what: &'static str,
        /// Index of the first bad value in that field.
        index: usize,
    },
    /// A finite value outside its allowed range.
    InvalidValue {
        /// Which field, and the rule it breaks.
        what: &'static str,
        /// Index of the first bad value in that field.
        index: usize,
    },
    /// The in-place weight slice does not hold the blob's weights.
    WeightViewMismatch {
        /// Index of the first differing weight (or the expected count on a length mismatch).
        index: usize,
    },
    /// The golden input does not reproduce the golden output with these weights.
    GoldenMismatch {
        /// The action coordinate.
        index: usize,
        /// The stored output, as f32 bits.
        expected_bits: u32,
        /// The re-computed output, as f32 bits.
        found_bits: u32,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Truncated { needed, found } => {
                write!(f, "truncated blob: {found} bytes, at least {needed} needed")
            }
            Self::TrailingBytes { expected, found } => {
                write!(
                    f,
                    "blob has {found} bytes, its header accounts for {expected}"
                )
            }
            Self::BadMagic { found } => write!(f, "not a dcil policy blob (magic {found:02x?})"),
            Self::UnsupportedVersion { found } if found < super::FORMAT_VERSION => write!(
                f,
                "format version {found} is older than this build's {} (version 3 stores every \
                 skill's start); re-create it with `dcil train --config RUN/config.toml`, \
                 which repeats its run bit for bit",
                super::FORMAT_VERSION
            ),
            Self::UnsupportedVersion { found } => write!(
                f,
                "unsupported format version {found} (this build reads {})",
                super::FORMAT_VERSION
            ),
            Self::ReservedFlags { found } => write!(f, "reserved flags set: {found:#06x}"),
            Self::BadPadding => write!(f, "non-zero padding before the weights"),
            Self::CrcMismatch { stored, computed } => {
                write!(
                    f,
                    "CRC mismatch: stored {stored:#010x}, content {computed:#010x}"
                )
            }
            Self::Decode => write!(f, "metadata does not decode"),
            Self::ShapeMismatch {
                what,
                expected,
                found,
            } => {
                write!(
                    f,
                    "{what}: blob has {found}, this policy type needs {expected}"
                )
            }
            Self::NonFinite { what, index } => write!(f, "{what}[{index}] is not finite"),
            Self::InvalidValue { what, index } => write!(f, "{what}[{index}] is out of range"),
            Self::WeightViewMismatch { index } => {
                write!(
                    f,
                    "in-place weight view differs from the blob at weight {index}"
                )
            }
            Self::GoldenMismatch {
                index,
                expected_bits,
                found_bits,
            } => write!(
                f,
                "golden output {index} does not reproduce: stored {expected_bits:#010x}, \
                 computed {found_bits:#010x}"
            ),
        }
    }
}

impl core::error::Error for LoadError {}

/// Why a blob could not be written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EncodeError {
    /// The output buffer is too small.
    BufferTooSmall {
        /// Bytes needed (a lower bound when the metadata itself did not fit).
        needed: usize,
    },
    /// More weights than a u32 count.
    TooManyWeights,
    /// The metadata or weights would make a blob the loader refuses.
    Invalid(LoadError),
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::BufferTooSmall { needed } => {
                write!(f, "output buffer too small: at least {needed} bytes needed")
            }
            Self::TooManyWeights => write!(f, "too many weights for the format"),
            Self::Invalid(e) => write!(f, "refusing to write an invalid blob: {e}"),
        }
    }
}

impl core::error::Error for EncodeError {}
