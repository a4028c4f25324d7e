//! Perception beside control: a wait-free, lock-free triple buffer that hands the latest complete
//! obstacle set from one writer (perception, e.g. 5 Hz) to one reader (control, e.g. 10 Hz).
//!
//! # Design
//! Three slots, each an array of `AtomicU64` (the `f64` bit patterns) plus a header (sequence
//! number and a user tag). At any time the writer owns one slot (the *back*), the reader owns one
//! (the *front*) and the third is the *middle*, whose index sits in one shared `AtomicU8`
//! together with a "fresh" bit.
//!
//! - [`Publisher::publish`] writes the whole set into its back slot, then swaps it with the
//!   middle (`swap(back | FRESH)`, release-acquire): the set becomes the latest, and the writer
//!   takes the old middle as its next back slot.
//! - [`Subscriber::read`] checks the fresh bit; if set it swaps its front slot with the middle
//!   (one `swap`), then copies its front slot out. Without a new set it rereads its front slot.
//!
//! Both sides do a bounded amount of work with one atomic swap: neither ever waits, spins,
//! retries or takes a lock, and a slot is only written by the side that owns it, so a read is
//! never torn (the concurrent test checks this). The reader always gets the latest set that was
//! complete when it swapped; sets published in between are skipped, never mixed. The split into
//! one [`Publisher`] and one [`Subscriber`] (neither is `Clone`, both take `&mut self`) is what
//! makes the single-writer, single-reader ownership hold. No `unsafe` is used: the values are
//! atomics accessed with `Relaxed` ordering, ordered by the acquire-release swaps.
//!
//! Neither side allocates after [`channel`].

use alloc::boxed::Box;
use alloc::sync::Arc;
use core::sync::atomic::{AtomicU64, AtomicU8, Ordering};

const INDEX: u8 = 0b011;
const FRESH: u8 = 0b100;

#[derive(Debug)]
struct Slot {
    seq: AtomicU64,
    tag: AtomicU64,
    values: Box<[AtomicU64]>,
}

impl Slot {
    fn new(len: usize) -> Self {
        Slot {
            seq: AtomicU64::new(0),
            tag: AtomicU64::new(0),
            values: (0..len).map(|_| AtomicU64::new(0)).collect(),
        }
    }
}

#[derive(Debug)]
struct Shared {
    slots: [Slot; 3],
    middle: AtomicU8,
}

/// The header of a published set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamp {
    /// Sequence number given by the publisher: 1 for the first set, then increasing by one.
    pub seq: u64,
    /// The publisher's tag for the set (e.g. the number of real obstacles, or a scan index).
    pub tag: u64,
}

/// Why a publish or read was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LengthMismatch {
    /// The channel's set length.
    pub expected: usize,
    /// The slice length given.
    pub got: usize,
}

impl core::fmt::Display for LengthMismatch {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "the channel carries sets of {} values, got a slice of {}", self.expected, self.got)
    }
}

impl core::error::Error for LengthMismatch {}

/// The writing end (perception): owns the back slot.
#[derive(Debug)]
pub struct Publisher {
    shared: Arc<Shared>,
    back: u8,
    seq: u64,
}

/// The reading end (control): owns the front slot.
#[derive(Debug)]
pub struct Subscriber {
    shared: Arc<Shared>,
    front: u8,
}

/// A triple-buffer channel for sets of `len` values; nothing is published yet.
pub fn channel(len: usize) -> (Publisher, Subscriber) {
    let shared = Arc::new(Shared {
        slots: [Slot::new(len), Slot::new(len), Slot::new(len)],
        middle: AtomicU8::new(1),
    });
    (Publisher { shared: Arc::clone(&shared), back: 0, seq: 0 }, Subscriber { shared, front: 2 })
}

impl Publisher {
    /// The set length.
    pub fn len(&self) -> usize {
        self.shared.slots[0].values.len()
    }

    /// Whether sets are empty (length 0).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Publishes `values` with `tag`; returns the set's sequence number. Never waits.
    pub fn publish(&mut self, tag: u64, values: &[f64]) -> Result<u64, LengthMismatch> {
        let slot = &self.shared.slots[self.back as usize];
        if values.len() != slot.values.len() {
            return Err(LengthMismatch { expected: slot.values.len(), got: values.len() });
        }
        self.seq += 1;
        for (a, v) in slot.values.iter().zip(values) {
            a.store(v.to_bits(), Ordering::Relaxed);
        }
        slot.seq.store(self.seq, Ordering::Relaxed);
        slot.tag.store(tag, Ordering::Relaxed);
        // Release: the slot's contents are visible to whoever acquires it from the middle.
        // Acquire: the reader's last reads of the slot we take back happened before.
        let old = self.shared.middle.swap(self.back | FRESH, Ordering::AcqRel);
        self.back = old & INDEX;
        Ok(self.seq)
    }
}

impl Subscriber {
    /// The set length.
    pub fn len(&self) -> usize {
        self.shared.slots[0].values.len()
    }

    /// Whether sets are empty (length 0).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Copies the latest complete set into `out`; `Ok(None)` (and `out` untouched) when nothing
    /// was published yet. Never waits: at most one atomic swap and one copy.
    pub fn read(&mut self, out: &mut [f64]) -> Result<Option<Stamp>, LengthMismatch> {
        if out.len() != self.len() {
            return Err(LengthMismatch { expected: self.len(), got: out.len() });
        }
        if self.shared.middle.load(Ordering::Relaxed) & FRESH != 0 {
            let old = self.shared.middle.swap(self.front, Ordering::AcqRel);
            self.front = old & INDEX;
        }
        let slot = &self.shared.slots[self.front as usize];
        let seq = slot.seq.load(Ordering::Relaxed);
        if seq == 0 {
            return Ok(None);
        }
        for (o, a) in out.iter_mut().zip(slot.values.iter()) {
            *o = f64::from_bits(a.load(Ordering::Relaxed));
        }
        Ok(Some(Stamp { seq, tag: slot.tag.load(Ordering::Relaxed) }))
    }
}
