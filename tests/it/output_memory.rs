//! Bounded memory: the writer allocates nothing per sample, so its heap use after 1e7 frames
//! is what it was after the first block (a counting global allocator measures it).
//! All tests share this binary, so the allocator counts per thread: the writer runs on the
//! test's own thread, and other tests allocating in parallel do not move its counts.

use armlock::sim::output::{Downsample, RunInfo, RunWriter, WriterOptions};
use armlock::sim::sink::{Frame, FrameSink, Outcome, NCHAN};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Const-initialised, no destructor: usable inside the allocator without allocating.
    // Signed: a block allocated on another thread may be freed here.
    pub(crate) static LIVE: Cell<isize> = const { Cell::new(0) };
    pub(crate) static PEAK: Cell<isize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let live = LIVE.get() + l.size() as isize;
        LIVE.set(live);
        PEAK.set(PEAK.get().max(live));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.set(LIVE.get() - l.size() as isize);
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static A: Counting = Counting;

/// Keeps one sample in 1000 (stands in for a decimator; its memory is its own business).
struct Every1000(u64);
impl Downsample for Every1000 {
    fn push<'a>(&'a mut self, frame: &'a Frame) -> Option<&'a Frame> {
        self.0 += 1;
        self.0.is_multiple_of(1000).then_some(frame)
    }
    fn rate_out(&self, fs_in: f64) -> f64 {
        fs_in / 1000.0
    }
    fn delay_s(&self) -> f64 {
        0.0
    }
}

#[test]
fn heap_use_does_not_grow_with_the_run_length() {
    let dir = tempfile::tempdir().unwrap();
    let info = RunInfo {
        model: "synthetic".into(),
        sample_rate_hz: 1e5,
        duration_requested_s: 100.0,
        ..Default::default()
    };
    let opts = WriterOptions {
        csv: true,
        // Checkpoints (manifest rewrites) allocate transiently; include them in the peak.
        checkpoint_every: std::time::Duration::ZERO,
    };
    let mut w = RunWriter::create(dir.path(), info, Every1000(0), opts).unwrap();
    let cap0 = w.buffer_capacity();
    let mut frame = [0.0; NCHAN];
    let mut peak_after = Vec::new();
    for k in 0..10_000_000u64 {
        frame[0] = k as f64;
        w.push(&frame).unwrap();
        if k == 99_999 || k == 999_999 {
            w.checkpoint().unwrap();
            PEAK.set(LIVE.get());
        }
        if k == 999_999 || k == 9_999_999 {
            peak_after.push(PEAK.get());
        }
    }
    assert_eq!(w.buffer_capacity(), cap0);
    let live_end = LIVE.get();
    // Peak between 1e6 and 1e7 frames (9e6 frames, 9000 saved samples, 35 checkpoints)
    // against the peak between 1e5 and 1e6 frames: the same transient allocations.
    let (p1, p2) = (peak_after[0], peak_after[1]);
    assert!(p2 <= p1 + 4096, "peak grew: {p1} -> {p2} bytes");
    assert!(live_end < 2 << 20, "live heap {live_end} bytes");
    let m = w.finish(&Ok(Outcome::Completed)).unwrap();
    assert_eq!(m.samples_saved, 10_000);
}
