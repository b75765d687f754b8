//! The step allocates nothing once its workspaces exist (issue 7: "no allocation in the step").
//! A counting global allocator wraps the system one and counts on the threads that ask it to
//! (thread-local flag and count); the steps run on a rayon pool of one thread, so every
//! allocation of a step lands on the counting thread.

use mlemp_core::scene::{G2pScheme, TransferScheme};
use mlemp_core::{Scene, Simulation};

mod support;

fn cavity(n: usize) -> Scene {
    support::cavity(n, 1e9)
}
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCS.with(|a| a.set(a.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations during `steps` steps after `warm` warm-up steps.
fn allocations(scene: &Scene, warm: usize, steps: usize) -> usize {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    pool.install(|| {
        let mut sim = Simulation::new(scene).expect("setup");
        for _ in 0..warm {
            sim.advance().expect("step");
        }
        ALLOCS.with(|a| a.set(0));
        COUNTING.with(|c| c.set(true));
        for _ in 0..steps {
            sim.advance().expect("step");
        }
        COUNTING.with(|c| c.set(false));
        ALLOCS.with(Cell::get)
    })
}

#[test]
fn default_step_allocates_nothing_after_warm_up() {
    // the cavity empties and reseeds cells and removes extras every step: the paths that used
    // to allocate
    let n = allocations(&cavity(32), 20, 40);
    assert_eq!(n, 0, "{n} allocations in 40 steps");
}

#[test]
fn flip_step_with_an_interpolating_g2p_allocates_nothing_after_warm_up() {
    let mut s = cavity(24);
    s.schemes.transfer = TransferScheme::Flip;
    s.schemes.flip = 0.95;
    s.schemes.g2p = G2pScheme::Divfree;
    let n = allocations(&s, 10, 20);
    assert_eq!(n, 0, "{n} allocations in 20 steps");
}

#[test]
fn open_channel_step_allocates_nothing_after_warm_up() {
    // inflow injection, outflow removal and even images at the outflow
    let path = format!(
        "{}/../cases/couette-open-re100.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).expect("case");
    let mut s = Scene::from_json(&text).expect("scene");
    s.stop.t_end = 1e9;
    // past the first averaging window (its mean is allocated once)
    let n = allocations(&s, 100, 100);
    assert_eq!(n, 0, "{n} allocations in 100 steps");
}
