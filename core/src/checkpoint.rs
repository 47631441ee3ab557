//! Checkpoints: the complete state of a [`crate::World`] as a stream of 64-bit words, so
//! that a run stopped and restored continues bit for bit as if it had never stopped.
//!
//! One function, [`crate::World::visit_state`], walks every field in a fixed order; saving
//! and loading are two visitors of it, so the two can never disagree on the layout.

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
