use super::int8::{self, Int8Layer, int8_section_words};
use super::{
    EncodeError, F32s, FLAG_INT8, FORMAT_VERSION, LoadError, MAGIC, MAX_META_LEN, Meta, MetaView,
    PREFIX_LEN, WeightKind, crc::crc32,
};

/// A blob whose structure, CRC, metadata and weights have been checked: every f32 of the
/// weight section is finite and its length matches the layer sizes and the weight kind. The
/// golden vector is checked by the typed loaders, which can run the policy.
#[derive(Debug, Clone)]
pub struct BlobView<'a> {
    meta: MetaView<'a>,
    kind: WeightKind,
    weights: &'a [u8],
    weights_offset: usize,
    crc: u32,
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    let mut w = [0u8; 2];
    if let Some(s) = b.get(at..at + 2) {
        w.copy_from_slice(s);
    }
    u16::from_le_bytes(w)
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut w = [0u8; 4];
    if let Some(s) = b.get(at..at + 4) {
        w.copy_from_slice(s);
    }
    u32::from_le_bytes(w)
}

/// Zero bytes after the metadata up to a multiple of 4 (`PREFIX_LEN` is one, so only
/// `meta_len` counts; no addition that could wrap on a 32-bit target).
fn padding(meta_len: usize) -> usize {
    const _: () = assert!(PREFIX_LEN.is_multiple_of(4));
    (4 - meta_len % 4) % 4
}

/// A blob whose frame has been checked: prefix, lengths, CRC and padding.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame<'a> {
    pub(crate) meta: &'a [u8],
    pub(crate) weights: &'a [u8],
    pub(crate) weights_offset: usize,
    /// The header's count: f32 weights, or the int8 section's 32-bit words.
    pub(crate) weight_count: usize,
    pub(crate) kind: WeightKind,
    pub(crate) crc: u32,
}

/// Checks, in order: length of the prefix, magic, version, flags, declared lengths, CRC,
/// padding.
pub(crate) fn frame(bytes: &[u8]) -> Result<Frame<'_>, LoadError> {
    let found = bytes.len();
    if found < PREFIX_LEN + 4 {
        return Err(LoadError::Truncated {
            needed: PREFIX_LEN + 4,
            found,
        });
    }
    let mut magic = [0u8; 4];
    if let Some(m) = bytes.get(..4) {
        magic.copy_from_slice(m);
    }
    if magic != MAGIC {
        return Err(LoadError::BadMagic { found: magic });
    }
    let version = u16_at(bytes, 4);
    if version != FORMAT_VERSION {
        return Err(LoadError::UnsupportedVersion { found: version });
    }
    let flags = u16_at(bytes, 6);
    let kind = match flags {
        0 => WeightKind::F32,
        FLAG_INT8 => WeightKind::Int8,
        _ => return Err(LoadError::ReservedFlags { found: flags }),
    };
    let meta_len = u32_at(bytes, 8) as usize;
    let weight_count = u32_at(bytes, 12) as usize;
    // Checked: on a 32-bit target a declared length near u32::MAX must not wrap.
    let too_long = LoadError::Truncated {
        needed: usize::MAX,
        found,
    };
    let weights_offset = PREFIX_LEN
        .checked_add(meta_len)
        .and_then(|n| n.checked_add(padding(meta_len)))
        .ok_or(too_long)?;
    let expected = weight_count
        .checked_mul(4)
        .and_then(|w| w.checked_add(weights_offset))
        .and_then(|w| w.checked_add(4))
        .ok_or(too_long)?;
    if found < expected {
        return Err(LoadError::Truncated {
            needed: expected,
            found,
        });
    }
    if found > expected {
        return Err(LoadError::TrailingBytes { expected, found });
    }
    let (content, crc_bytes) = bytes.split_at(found - 4);
    let stored = u32_at(crc_bytes, 0);
    let computed = crc32(content);
    if stored != computed {
        return Err(LoadError::CrcMismatch { stored, computed });
    }
    let meta = content
        .get(PREFIX_LEN..PREFIX_LEN + meta_len)
        .ok_or(LoadError::Decode)?;
    let pad = content
        .get(PREFIX_LEN + meta_len..weights_offset)
        .unwrap_or(&[]);
    if pad.iter().any(|b| *b != 0) {
        return Err(LoadError::BadPadding);
    }
    let weights = content.get(weights_offset..).unwrap_or(&[]);
    Ok(Frame {
        meta,
        weights,
        weights_offset,
        weight_count,
        kind,
        crc: stored,
    })
}

/// Checks the weight section of a frame against its metadata's layer sizes: its length, and
/// every f32 finite (an int8 section: also its multipliers and padding).
pub(crate) fn check_weights(f: &Frame<'_>, meta: &MetaView<'_>) -> Result<(), LoadError> {
    let expected = match f.kind {
        WeightKind::F32 => meta.arch.param_count(),
        WeightKind::Int8 => int8_section_words(&meta.arch),
    };
    if f.weight_count != expected {
        return Err(LoadError::ShapeMismatch {
            what: "weight count",
            expected,
            found: f.weight_count,
        });
    }
    match f.kind {
        WeightKind::F32 => match first_non_finite(f.weights) {
            Some(index) => Err(LoadError::NonFinite {
                what: "weights",
                index,
            }),
            None => Ok(()),
        },
        WeightKind::Int8 => int8::check(&meta.arch, f.weights),
    }
}

/// Index of the first non-finite weight.
pub(crate) fn first_non_finite(weights: &[u8]) -> Option<usize> {
    let (words, _) = weights.as_chunks::<4>();
    words
        .iter()
        .position(|w| !f32::from_le_bytes(*w).is_finite())
}

impl<'a> BlobView<'a> {
    /// Checks `bytes` and decodes the metadata with [`MetaView::parse`], whatever the layer
    /// sizes (the typed loaders also compare them with the compiled policy type). Checks run in
    /// this order: the frame (prefix, magic, version, flags, lengths, CRC, padding), the
    /// metadata, the weight count and finiteness.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, LoadError> {
        let f = frame(bytes)?;
        let meta = MetaView::parse(f.meta)?;
        check_weights(&f, &meta)?;
        Ok(Self {
            meta,
            kind: f.kind,
            weights: f.weights,
            weights_offset: f.weights_offset,
            crc: f.crc,
        })
    }

    /// The decoded, validated metadata.
    pub fn meta(&self) -> &MetaView<'a> {
        &self.meta
    }

    /// How the weights are stored.
    pub fn kind(&self) -> WeightKind {
        self.kind
    }

    /// The weight section's bytes: little-endian f32 weights, or the int8 section.
    pub fn weights_le(&self) -> &'a [u8] {
        self.weights
    }

    /// The header's count: f32 weights, or the int8 section's 32-bit words.
    pub fn weight_count(&self) -> usize {
        self.weights.len() / 4
    }

    /// Number of parameters of the network (weights and biases), whatever their kind.
    pub fn param_count(&self) -> usize {
        self.meta.arch.param_count()
    }

    /// The f32 weights, decoded on access (all finite, checked); `None` for an int8 blob.
    pub fn weights(&self) -> Option<F32s<'a>> {
        (self.kind == WeightKind::F32).then(|| F32s::new(self.weights))
    }

    /// Offset of the weights from the blob's start: a multiple of 4, so a 4-aligned blob
    /// (for example `include_bytes!` wrapped in an `#[repr(align(4))]` struct) holds them as
    /// an aligned `[f32]` that the firmware can use in place.
    pub fn weights_offset(&self) -> usize {
        self.weights_offset
    }

    /// The stored (and verified) CRC-32.
    pub fn crc(&self) -> u32 {
        self.crc
    }
}

/// Where the weights of `bytes` would be, from the fixed prefix alone: `(offset, count)`, with
/// `offset` a multiple of 4. Nothing else is checked (the loaders check everything); this only
/// lets firmware build its in-place `[f32]` view before loading.
pub fn weights_section(bytes: &[u8]) -> Option<(usize, usize)> {
    if bytes.len() < PREFIX_LEN + 4 {
        return None;
    }
    let meta_len = u32_at(bytes, 8) as usize;
    let count = u32_at(bytes, 12) as usize;
    let offset = PREFIX_LEN
        .checked_add(meta_len)?
        .checked_add(padding(meta_len))?;
    let end = count.checked_mul(4)?.checked_add(offset)?;
    (end <= bytes.len()).then_some((offset, count))
}

/// The most bytes a blob with `weight_count` weights (or int8 section words) can take.
/// Saturating: a count no buffer can hold gives `usize::MAX` rather than wrapping on a 32-bit
/// target.
pub const fn max_encoded_len(weight_count: usize) -> usize {
    weight_count
        .saturating_mul(4)
        .saturating_add(PREFIX_LEN + MAX_META_LEN + 3 + 4)
}

/// Writes a blob into `out` and returns its length. What it wrote must pass the loader's checks
/// ([`EncodeError::Invalid`] otherwise: the metadata is re-read with [`MetaView::parse`]); the
/// golden vector is the caller's responsibility and is checked on load.
pub fn encode_into(meta: &Meta, weights: &[f32], out: &mut [u8]) -> Result<usize, EncodeError> {
    let expected = meta.arch.param_count();
    if weights.len() != expected {
        return Err(EncodeError::Invalid(LoadError::ShapeMismatch {
            what: "weight count",
            expected,
            found: weights.len(),
        }));
    }
    if let Some(index) = weights.iter().position(|w| !w.is_finite()) {
        return Err(EncodeError::Invalid(LoadError::NonFinite {
            what: "weights",
            index,
        }));
    }
    encode_section(meta, WeightKind::F32, weights.len(), out, |area| {
        for (d, w) in area.chunks_exact_mut(4).zip(weights) {
            d.copy_from_slice(&w.to_le_bytes());
        }
        Ok(())
    })
}

/// Writes an int8 blob (flag [`FLAG_INT8`]) of the three `layers` into `out` and returns its
/// length, checked as [`encode_into`]'s (the section too: lengths, finite values, positive
/// multipliers).
pub fn encode_int8_into(
    meta: &Meta,
    layers: &[Int8Layer<'_>; 3],
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    let words = int8_section_words(&meta.arch);
    encode_section(meta, WeightKind::Int8, words, out, |area| {
        int8::write(&meta.arch, layers, area).ok_or(EncodeError::Invalid(
            LoadError::ShapeMismatch {
                what: "int8 layer sizes",
                expected: words,
                found: 0,
            },
        ))?;
        int8::check(&meta.arch, area).map_err(EncodeError::Invalid)
    })
}

/// The frame around a weight section of `words` 32-bit words that `fill` writes.
fn encode_section(
    meta: &Meta,
    kind: WeightKind,
    words: usize,
    out: &mut [u8],
    fill: impl FnOnce(&mut [u8]) -> Result<(), EncodeError>,
) -> Result<usize, EncodeError> {
    let weight_count = u32::try_from(words).map_err(|_| EncodeError::TooManyWeights)?;
    let too_small = EncodeError::BufferTooSmall {
        needed: max_encoded_len(words),
    };
    let meta_area = out.get_mut(PREFIX_LEN..).ok_or(too_small)?;
    let written = postcard::to_slice(meta, meta_area).map_err(|_| too_small)?;
    MetaView::parse(written).map_err(EncodeError::Invalid)?;
    let meta_len = written.len();
    let weights_offset = PREFIX_LEN + meta_len + padding(meta_len);
    let total = words
        .checked_mul(4)
        .and_then(|w| w.checked_add(weights_offset + 4))
        .ok_or(EncodeError::TooManyWeights)?;
    if out.len() < total {
        return Err(EncodeError::BufferTooSmall { needed: total });
    }
    let (blob, _) = out.split_at_mut(total);
    let (content, crc_area) = blob.split_at_mut(total - 4);
    let (prefix, rest) = content.split_at_mut(PREFIX_LEN);
    prefix.copy_from_slice(&[0u8; PREFIX_LEN]);
    let flags = match kind {
        WeightKind::F32 => 0u16,
        WeightKind::Int8 => FLAG_INT8,
    };
    let fields: [&[u8]; 4] = [
        &MAGIC,
        &FORMAT_VERSION.to_le_bytes(),
        &flags.to_le_bytes(),
        &(meta_len as u32).to_le_bytes(),
    ];
    let mut at = 0;
    for f in fields {
        if let Some(d) = prefix.get_mut(at..at + f.len()) {
            d.copy_from_slice(f);
        }
        at += f.len();
    }
    if let Some(d) = prefix.get_mut(12..16) {
        d.copy_from_slice(&weight_count.to_le_bytes());
    }
    let (_, rest) = rest.split_at_mut(meta_len);
    let (pad, weight_area) = rest.split_at_mut(weights_offset - PREFIX_LEN - meta_len);
    pad.fill(0);
    fill(weight_area)?;
    crc_area.copy_from_slice(&crc32(content).to_le_bytes());
    Ok(total)
}
