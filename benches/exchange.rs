//! Reading outside input: a 5-million-point binary PLY (x, y, z as doubles and an int label, a
//! laser cloud 45 times paper.toml's pose) through `read_ply`, its time and its peak memory
//! beyond the cloud (target: at most 100 bytes a point). The peak comes from a counting
//! allocator around the system one, printed once before the timings.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use digitus::exchange::read_ply;

/// The system allocator, counting the bytes in use and their peak.
struct Counting;

static IN_USE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded unchanged to the system allocator.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = IN_USE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) };
        IN_USE.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded unchanged to the system allocator.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                let grow = new_size - layout.size();
                let now = IN_USE.fetch_add(grow, Ordering::Relaxed) + grow;
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                IN_USE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

const POINTS: usize = 5_000_000;

/// A binary little-endian PLY of `n` labelled points on a helix (mm).
fn cloud(n: usize) -> Vec<u8> {
    let mut b = format!(
        "ply\nformat binary_little_endian 1.0\ncomment units mm\nelement vertex {n}\n\
         property double x\nproperty double y\nproperty double z\nproperty int label\nend_header\n"
    )
    .into_bytes();
    b.reserve(n * 28);
    for i in 0..n {
        let t = i as f64 * 1e-4;
        for x in [10.0 * t.cos(), 10.0 * t.sin(), t] {
            b.extend(x.to_le_bytes());
        }
        b.extend(((i % 3) as i32).to_le_bytes());
    }
    b
}

fn bench(c: &mut Criterion) {
    let bytes = cloud(POINTS);
    let before = IN_USE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let read = read_ply(&bytes, "bench.ply").unwrap();
    let peak = PEAK.load(Ordering::Relaxed) - before;
    assert_eq!(read.points.len(), POINTS);
    let cloud_bytes = POINTS * (24 + 4);
    println!(
        "read_ply, {POINTS} points: peak {:.1} MB above the file's bytes, of which the cloud is {:.1} MB: {:.1} bytes a point beyond the cloud",
        peak as f64 / 1e6,
        cloud_bytes as f64 / 1e6,
        (peak as f64 - cloud_bytes as f64) / POINTS as f64
    );
    drop(read);
    let mut g = c.benchmark_group("exchange");
    g.sample_size(10);
    g.throughput(Throughput::Elements(POINTS as u64));
    g.bench_function("read_ply, 5 M binary points", |b| {
        b.iter(|| read_ply(&bytes, "bench.ply").unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
