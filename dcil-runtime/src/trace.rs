//! A fixed-depth trace of the last ticks, for post-mortem.

use dcil_core::ChainEvent;

/// One tick as recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceEntry<const A: usize> {
    /// Tick counter.
    pub tick: u32,
    /// Time given to the tick.
    pub now_us: u64,
    /// The skill acted for, if any.
    pub skill: Option<u8>,
    /// The chain's event on this tick.
    pub event: Option<ChainEvent>,
    /// The action written.
    pub action: [f32; A],
    /// The fault entered on this tick.
    pub fault: Option<crate::FaultKind>,
}

/// A ring of the last `D` entries (`D >= 1`).
#[derive(Debug, Clone)]
pub struct Trace<const A: usize, const D: usize> {
    buf: [Option<TraceEntry<A>>; D],
    next: usize,
    len: usize,
}

impl<const A: usize, const D: usize> Default for Trace<A, D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const A: usize, const D: usize> Trace<A, D> {
    /// An empty trace.
    pub const fn new() -> Self {
        Self {
            buf: [None; D],
            next: 0,
            len: 0,
        }
    }

    /// Records an entry, dropping the oldest when full.
    pub fn push(&mut self, e: TraceEntry<A>) {
        if D == 0 {
            return;
        }
        if let Some(slot) = self.buf.get_mut(self.next) {
            *slot = Some(e);
        }
        self.next = (self.next + 1) % D;
        self.len = (self.len + 1).min(D);
    }

    /// Entries held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is recorded.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The entries, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &TraceEntry<A>> {
        let start = (self.next + D - self.len) % D.max(1);
        (0..self.len).filter_map(move |k| {
            self.buf
                .get((start + k) % D.max(1))
                .and_then(Option::as_ref)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(tick: u32) -> TraceEntry<1> {
        TraceEntry {
            tick,
            now_us: 0,
            skill: None,
            event: None,
            action: [0.0],
            fault: None,
        }
    }

    #[test]
    fn keeps_the_last_entries_in_order() {
        let mut t = Trace::<1, 3>::new();
        assert!(t.is_empty());
        for k in 0..5 {
            t.push(e(k));
        }
        assert_eq!(t.len(), 3);
        assert_eq!(
            t.iter().map(|x| x.tick).collect::<heapless_vec::V>(),
            heapless_vec::V::from([2, 3, 4])
        );
    }

    mod heapless_vec {
        /// A tiny fixed collection for the test (the crate has no alloc).
        #[derive(Debug, PartialEq)]
        pub struct V(pub [u32; 3], pub usize);
        impl From<[u32; 3]> for V {
            fn from(a: [u32; 3]) -> Self {
                V(a, 3)
            }
        }
        impl FromIterator<u32> for V {
            fn from_iter<I: IntoIterator<Item = u32>>(it: I) -> Self {
                let mut v = V([0; 3], 0);
                for x in it {
                    v.0[v.1] = x;
                    v.1 += 1;
                }
                v
            }
        }
    }
}

/// FNV-1a (64-bit) over the bits of every action written: a short fingerprint of a closed-loop
/// run that host and microcontroller compute the same way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActionHash(u64);

impl Default for ActionHash {
    fn default() -> Self {
        Self::new()
    }
}

impl ActionHash {
    /// The empty hash.
    pub const fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    /// Adds one action.
    pub fn add<const A: usize>(&mut self, action: &[f32; A]) {
        for v in action {
            for b in v.to_bits().to_le_bytes() {
                self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x100_0000_01b3);
            }
        }
    }

    /// The hash value.
    pub const fn value(&self) -> u64 {
        self.0
    }
}
