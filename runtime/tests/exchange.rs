//! The perception-to-control exchange under concurrency: a writer publishing many sets whose
//! values all equal their sequence number, a reader checking it never sees a torn set and that
//! sequence numbers never go backwards; neither side allocates (counting global allocator).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use mpc_runtime::alloc_count::{allocations, CountingAllocator};
use mpc_runtime::exchange::{channel, LengthMismatch, Stamp};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn publish_and_read_allocate_nothing() {
    let (mut p, mut s) = channel(420);
    let values = vec![1.5; 420];
    let mut out = vec![0.0; 420];
    let before = allocations();
    for k in 0..100u64 {
        p.publish(k, &values).unwrap();
        if k % 2 == 0 {
            assert!(s.read(&mut out).unwrap().is_some());
        }
    }
    assert_eq!(allocations() - before, 0);
    assert_eq!(out, values);
    // The counter does count.
    let v = std::hint::black_box(vec![0u8; 8]);
    assert!(allocations() > before && v.len() == 8);
}

#[test]
fn reader_never_sees_a_torn_or_older_set() {
    const LEN: usize = 420; // K (N + 1) 2 for the seed
    const SETS: u64 = 20_000;
    let (mut publisher, mut subscriber) = channel(LEN);
    let done = Arc::new(AtomicBool::new(false));
    let writer = {
        let done = Arc::clone(&done);
        std::thread::spawn(move || {
            let mut values = vec![0.0; LEN];
            for s in 1..=SETS {
                values.fill(s as f64);
                let seq = publisher.publish(s * 3, &values).unwrap();
                assert_eq!(seq, s);
            }
            done.store(true, Ordering::Release);
        })
    };
    let reader = std::thread::spawn(move || {
        let mut out = vec![-1.0; LEN];
        let (mut last, mut reads, mut distinct) = (0u64, 0u64, 0u64);
        // Bounded: at most this many reads, and stop soon after the writer finished.
        for _ in 0..5_000_000u64 {
            let finished = done.load(Ordering::Acquire);
            if let Some(Stamp { seq, tag }) = subscriber.read(&mut out).unwrap() {
                reads += 1;
                assert!(seq >= last, "sequence went backwards: {seq} after {last}");
                if seq > last {
                    distinct += 1;
                }
                last = seq;
                assert_eq!(tag, seq * 3, "header torn");
                let first = out[0];
                assert_eq!(first, seq as f64, "values of set {seq} are from set {first}");
                assert!(out.iter().all(|&v| v == first), "torn set at {seq}");
            }
            if finished {
                break;
            }
        }
        (subscriber, last, reads, distinct)
    });
    writer.join().unwrap();
    let (mut subscriber, last, reads, distinct) = reader.join().unwrap();
    // After the writer is done, the latest set is the last one.
    let mut out = vec![0.0; LEN];
    let stamp = subscriber.read(&mut out).unwrap().unwrap();
    assert!(stamp.seq == SETS && stamp.seq >= last && out.iter().all(|&v| v == SETS as f64));
    assert!(reads > 0 && distinct > 0);
}

#[test]
fn nothing_before_the_first_publish_then_always_the_latest() {
    let (mut p, mut s) = channel(3);
    let mut out = [7.0; 3];
    assert_eq!(s.read(&mut out).unwrap(), None);
    assert_eq!(out, [7.0; 3]);
    p.publish(10, &[1.0, 2.0, 3.0]).unwrap();
    p.publish(11, &[4.0, 5.0, 6.0]).unwrap();
    assert_eq!(s.read(&mut out).unwrap(), Some(Stamp { seq: 2, tag: 11 }));
    assert_eq!(out, [4.0, 5.0, 6.0]);
    // No new set: the same one again.
    assert_eq!(s.read(&mut out).unwrap(), Some(Stamp { seq: 2, tag: 11 }));
    // Many publishes between reads: the reader gets the latest, never a mix.
    for k in 0..10 {
        let v = f64::from(k);
        p.publish(k as u64, &[v, v, v]).unwrap();
        if k % 3 == 0 {
            s.read(&mut out).unwrap();
            assert_eq!(out, [v, v, v]);
        }
    }
    assert_eq!(s.read(&mut out).unwrap(), Some(Stamp { seq: 12, tag: 9 }));
    assert_eq!(out, [9.0; 3]);
    assert_eq!(p.publish(0, &[1.0]), Err(LengthMismatch { expected: 3, got: 1 }));
    assert_eq!(s.read(&mut [0.0; 4]), Err(LengthMismatch { expected: 3, got: 4 }));
    assert_eq!((p.len(), s.len(), p.is_empty()), (3, 3, false));
}
