//! Checkpoints: the complete state of a [`crate::World`] as a stream of 64-bit words, so
//! that a run stopped and restored continues bit for bit as if it had never stopped.
//!
//! One function, [`crate::World::visit_state`], walks every field in a fixed order; saving
//! and loading are two visitors of it, so the two can never disagree on the layout.
//! [`Digest`] is the hash that [`crate::World::checksum`] and checkpoint files use.

/// Receives (save) or supplies (load) each word of the state in order.
pub trait StateVisitor {
    /// One 64-bit word: read it (save) or overwrite it (load).
    fn word(&mut self, w: &mut u64);
    /// `true` once the stream has failed (load: ran out of words); visiting then stops early.
    fn failed(&self) -> bool {
        false
    }
}

/// Collects the words of a state into a caller's buffer (a slice: no allocation).
#[derive(Debug)]
pub struct SaveTo<'a> {
    buf: &'a mut [u64],
    len: usize,
    overflow: bool,
}

impl<'a> SaveTo<'a> {
    /// Saving into `buf`.
    pub fn new(buf: &'a mut [u64]) -> Self {
        Self { buf, len: 0, overflow: false }
    }
    /// Words written, or `None` when `buf` was too small.
    pub fn finish(&self) -> Option<usize> {
        (!self.overflow).then_some(self.len)
    }
}

impl StateVisitor for SaveTo<'_> {
    fn word(&mut self, w: &mut u64) {
        match self.buf.get_mut(self.len) {
            Some(slot) => {
                *slot = *w;
                self.len += 1;
            }
            None => self.overflow = true,
        }
    }
    fn failed(&self) -> bool {
        self.overflow
    }
}

/// Counts the words a state needs.
#[derive(Debug, Default)]
pub struct CountWords(pub usize);

impl StateVisitor for CountWords {
    fn word(&mut self, _: &mut u64) {
        self.0 += 1;
    }
}

/// Supplies the words of a saved state.
#[derive(Debug)]
pub struct LoadFrom<'a> {
    words: &'a [u64],
    pos: usize,
    short: bool,
}

impl<'a> LoadFrom<'a> {
    /// Loading from `words`.
    pub fn new(words: &'a [u64]) -> Self {
        Self { words, pos: 0, short: false }
    }
}

impl StateVisitor for LoadFrom<'_> {
    fn word(&mut self, w: &mut u64) {
        match self.words.get(self.pos) {
            Some(&x) => {
                *w = x;
                self.pos += 1;
            }
            None => self.short = true,
        }
    }
    fn failed(&self) -> bool {
        self.short
    }
}

/// FNV-1a over bytes, 64 bits: the digest of [`crate::World::checksum`], and the one the host
/// appends to checkpoint files so that a damaged file is refused rather than resumed. It finds
/// accidental damage (any single changed byte changes it); it is not a cryptographic hash.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Digest(u64);

impl Digest {
    /// The FNV-1a offset basis.
    pub const fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    /// Feeds bytes in order.
    pub fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// Feeds a word as its 8 little-endian bytes.
    pub fn word(&mut self, w: u64) {
        self.bytes(&w.to_le_bytes());
    }
    /// The digest so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digest_is_fnv1a_64() {
        // the published FNV-1a 64-bit test vectors
        for (text, want) in
            [("", 0xcbf2_9ce4_8422_2325u64), ("a", 0xaf63_dc4c_8601_ec8c), ("foobar", 0x8594_4171_f739_67e8)]
        {
            let mut d = Digest::new();
            d.bytes(text.as_bytes());
            assert_eq!(d.finish(), want, "{text:?}");
        }
        // a word is its little-endian bytes
        let (mut a, mut b) = (Digest::new(), Digest::new());
        a.word(0x0102_0304_0506_0708);
        b.bytes(&[8, 7, 6, 5, 4, 3, 2, 1]);
        assert_eq!(a, b);
    }
}
