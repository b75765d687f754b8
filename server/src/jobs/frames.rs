//! Live field frames of a running job: the latest-frame slot shared by the solver thread and
//! the websocket subscribers, and the binary wire format of one frame (`docs/live-frames.md`).
//!
//! The solver renders a frame only when a subscriber wants one and the fastest requested
//! interval has elapsed ([`Frames::offer`], a few atomic loads when nobody watches). The slot
//! holds one frame (a `tokio::sync::watch`): a slow subscriber skips frames, it never slows
//! the run or makes the server buffer more than the latest frame. Each frame encodes a field
//! at most once per encoding, however many subscribers send it.
//!
//! Depends on `mlemp_core::Fields` only; no HTTP here.

use mlemp_core::Fields;
use mlemp_core::fields::GridInfo;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// Magic bytes opening every frame (format version 1).
pub const MAGIC: &[u8; 4] = b"MLF1";
/// Bytes before the field name in a frame.
pub const HEADER_BYTES: usize = 48;
/// Quantised (`u8`) value standing for a solid cell (NaN in `f32`).
pub const U8_SOLID: u8 = 255;
/// Largest quantised level of a fluid cell: `q = round(254 (v - min) / (max - min))`.
pub const U8_LEVELS: f32 = 254.0;
/// Default interval when a request names neither steps nor milliseconds.
pub const DEFAULT_EVERY_MS: u64 = 1000;
/// Accepted range of `every_ms` (at most 50 frames per second).
pub const EVERY_MS_RANGE: std::ops::RangeInclusive<u64> = 20..=3_600_000;
/// Largest share of the solver's wall time spent rendering frames: after a render that took
/// `c`, the next one waits at least `c / MAX_SOLVER_SHARE`, whatever the subscribers ask
/// (on large grids they get fewer frames than asked rather than a slower run).
pub const MAX_SOLVER_SHARE: f64 = 0.015;
/// Accepted range of `every_steps`.
pub const EVERY_STEPS_RANGE: std::ops::RangeInclusive<u64> = 1..=1_000_000_000;

/// A field a subscriber can ask for: the core's cell-centred fields.
pub use mlemp_core::fields::FieldKind;

/// Parse a field name of the frame query: `u | v | p | pressure | speed | vorticity`.
pub fn parse_field(s: &str) -> Option<FieldKind> {
    FieldKind::parse(if s == "pressure" { "p" } else { s })
}

/// How the values of a frame are sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// 4 bytes per cell, little-endian IEEE f32; solid cells NaN.
    F32,
    /// 1 byte per cell: `round(254 (v - min) / (max - min))`, solid cells 255.
    U8,
}

impl Encoding {
    /// Parse `f32 | u8`.
    pub fn parse(s: &str) -> Option<Encoding> {
        match s {
            "f32" => Some(Encoding::F32),
            "u8" => Some(Encoding::U8),
            _ => None,
        }
    }

    fn code(self) -> u8 {
        match self {
            Encoding::F32 => 0,
            Encoding::U8 => 1,
        }
    }
}

/// What one subscriber asks for: a field, an encoding and an interval (a frame at most every
/// `every_steps` steps or every `every_ms` milliseconds, whichever comes first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameRequest {
    /// The field to send.
    pub field: FieldKind,
    /// How frames are encoded.
    pub encoding: Encoding,
    /// Send a frame at most every this many steps.
    pub every_steps: Option<u64>,
    /// Send a frame at most every this many milliseconds.
    pub every_ms: Option<u64>,
}

impl FrameRequest {
    /// Is a frame at `step`, `now` due after the last one sent at `last` (None: none yet)?
    pub fn due(&self, last: Option<(u64, Instant)>, step: u64, now: Instant) -> bool {
        let Some((s0, t0)) = last else { return true };
        self.every_steps
            .is_some_and(|n| step.saturating_sub(s0) >= n)
            || self
                .every_ms
                .is_some_and(|m| now.duration_since(t0) >= Duration::from_millis(m))
    }
}

/// The fields of one instant in f32, ready to encode (row-major, `nx * ny` each).
#[derive(Debug)]
pub struct Frame {
    /// Step number of the fields.
    pub step: u64,
    /// Simulated time, T.
    pub t: f64,
    /// Cells in x.
    pub nx: usize,
    /// Cells in y.
    pub ny: usize,
    /// Cell size, L.
    pub dx: f64,
    /// Cell height, L.
    pub dy: f64,
    /// The rendered fields (by [`FieldKind`] index); the others are `None`.
    values: [Option<Vec<f32>>; 5],
    encoded: [[OnceLock<axum::body::Bytes>; 2]; 5],
}

impl Frame {
    /// Render the fields in `wanted` at `step`, `t` with `field` (called once per wanted
    /// field: cell-centred f64 values, solids NaN), converted to f32.
    pub fn render(
        step: u64,
        t: f64,
        grid: GridInfo,
        wanted: &[FieldKind],
        mut field: impl FnMut(FieldKind) -> Vec<f64>,
    ) -> Frame {
        let mut values: [Option<Vec<f32>>; 5] = Default::default();
        for &kind in wanted {
            values[kind as usize] = Some(field(kind).iter().map(|x| *x as f32).collect());
        }
        Frame {
            step,
            t,
            nx: grid.nx,
            ny: grid.ny,
            dx: grid.dx,
            dy: grid.dy,
            values,
            encoded: Default::default(),
        }
    }

    /// A frame holding every field of `f`.
    pub fn from_fields(f: &Fields) -> Frame {
        Frame::render(f.step, f.t, f.grid, &FieldKind::ALL, |kind| {
            f.fields
                .get(kind.name())
                .map(<[f64]>::to_vec)
                .unwrap_or_default()
        })
    }

    /// The values of `field`, if this frame has it.
    pub fn values(&self, field: FieldKind) -> Option<&[f32]> {
        self.values[field as usize].as_deref()
    }

    /// The binary message of `field` in `encoding` (encoded once, then shared); `None` when
    /// this frame does not hold `field`.
    pub fn encoded(&self, field: FieldKind, encoding: Encoding) -> Option<axum::body::Bytes> {
        let vals = self.values(field)?;
        Some(
            self.encoded[field as usize][encoding.code() as usize]
                .get_or_init(|| encode(self, field, vals, encoding).into())
                .clone(),
        )
    }
}

/// Encode a frame (layout in `docs/live-frames.md`; all numbers little-endian):
///
/// | offset | type | content |
/// |---|---|---|
/// | 0 | 4 bytes | `MLF1` |
/// | 4 | u8 | encoding: 0 = f32, 1 = u8 |
/// | 5 | u8 | length L of the field name |
/// | 6 | u16 | 0 (reserved) |
/// | 8 | u64 | step |
/// | 16 | f64 | t, T |
/// | 24 | u32, u32 | nx, ny |
/// | 32 | f32, f32 | min, max over fluid cells (NaN, NaN when none) |
/// | 40 | f32, f32 | dx, dy, L |
/// | 48 | L bytes | field name (ASCII), zero-padded to a multiple of 4 |
/// | 48 + pad(L) | nx ny values | f32, or u8 levels |
pub fn encode(frame: &Frame, field: FieldKind, vals: &[f32], encoding: Encoding) -> Vec<u8> {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for &v in vals.iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        (lo, hi) = (f32::NAN, f32::NAN);
    }
    let name = field.name().as_bytes();
    let padded = name.len().div_ceil(4) * 4;
    let width = match encoding {
        Encoding::F32 => 4,
        Encoding::U8 => 1,
    };
    let mut out = Vec::with_capacity(HEADER_BYTES + padded + width * vals.len());
    out.extend_from_slice(MAGIC);
    out.push(encoding.code());
    out.push(name.len() as u8);
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&frame.step.to_le_bytes());
    out.extend_from_slice(&frame.t.to_le_bytes());
    out.extend_from_slice(&(frame.nx as u32).to_le_bytes());
    out.extend_from_slice(&(frame.ny as u32).to_le_bytes());
    out.extend_from_slice(&lo.to_le_bytes());
    out.extend_from_slice(&hi.to_le_bytes());
    out.extend_from_slice(&(frame.dx as f32).to_le_bytes());
    out.extend_from_slice(&(frame.dy as f32).to_le_bytes());
    out.extend_from_slice(name);
    out.resize(HEADER_BYTES + padded, 0);
    match encoding {
        Encoding::F32 => {
            for v in vals {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        Encoding::U8 => {
            let span = hi - lo;
            let scale = if span > 0.0 { U8_LEVELS / span } else { 0.0 };
            out.extend(vals.iter().map(|&v| {
                if v.is_finite() {
                    ((v - lo) * scale).round().clamp(0.0, U8_LEVELS) as u8
                } else {
                    U8_SOLID
                }
            }));
        }
    }
    out
}

/// Intervals asked for by the subscribers, folded for the solver (u64::MAX: nobody asks so).
#[derive(Debug, Default)]
struct Demand {
    requests: HashMap<u64, FrameRequest>,
}

/// The latest-frame slot of one job.
#[derive(Debug)]
pub struct Frames {
    demand: Mutex<Demand>,
    next_id: AtomicU64,
    subscribers: AtomicUsize,
    /// Smallest `every_steps` of the subscribers (u64::MAX when none asks by steps).
    min_steps: AtomicU64,
    /// Smallest `every_ms` of the subscribers (u64::MAX when none asks by time).
    min_ms: AtomicU64,
    /// The fields some subscriber asks for (bit `1 << FieldKind as u8`).
    wanted: AtomicU8,
    /// A new or changed subscriber: render at the next step.
    urgent: AtomicBool,
    /// Step, time and cost of the last rendered frame (touched by the solver thread only).
    last: Mutex<Option<(u64, Instant, Duration)>>,
    slot: watch::Sender<Option<Arc<Frame>>>,
}

impl Default for Frames {
    fn default() -> Self {
        Frames {
            demand: Mutex::new(Demand::default()),
            next_id: AtomicU64::new(0),
            subscribers: AtomicUsize::new(0),
            min_steps: AtomicU64::new(u64::MAX),
            min_ms: AtomicU64::new(u64::MAX),
            wanted: AtomicU8::new(0),
            urgent: AtomicBool::new(false),
            last: Mutex::new(None),
            slot: watch::channel(None).0,
        }
    }
}

impl Frames {
    /// Solver side, after a step: when a subscriber wants a frame and the fastest requested
    /// interval has passed since the last one, `render` the fields the subscribers ask for
    /// (its argument) and publish the frame (replacing the old).
    pub fn offer(&self, step: u64, render: impl FnOnce(&[FieldKind]) -> Frame) {
        if self.subscribers.load(Ordering::Relaxed) == 0 {
            return;
        }
        let now = Instant::now();
        let mut last = super::lock(&self.last);
        let due = match *last {
            None => true,
            Some((s0, t0, cost)) => {
                let since = now.duration_since(t0);
                // the budget holds even for new subscribers (a client reconnecting in a loop
                // cannot make the solver render every step)
                let within_budget = since.as_secs_f64() * MAX_SOLVER_SHARE >= cost.as_secs_f64();
                let n = self.min_steps.load(Ordering::Relaxed);
                let m = self.min_ms.load(Ordering::Relaxed);
                within_budget
                    && (self.urgent.load(Ordering::Relaxed)
                        || step.saturating_sub(s0) >= n
                        || since >= Duration::from_millis(m))
            }
        };
        if !due {
            return;
        }
        self.urgent.store(false, Ordering::Relaxed);
        let bits = self.wanted.load(Ordering::Relaxed);
        let wanted: Vec<FieldKind> = FieldKind::ALL
            .into_iter()
            .filter(|&k| bits & (1 << k as u8) != 0)
            .collect();
        let frame = render(&wanted);
        *last = Some((step, now, now.elapsed()));
        drop(last);
        self.slot.send_replace(Some(Arc::new(frame)));
    }

    /// Register a subscriber; the frames stop being rendered for it when the handle drops.
    pub fn subscribe(self: &Arc<Self>, request: FrameRequest) -> FrameSubscription {
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let sub = FrameSubscription {
            id,
            frames: self.clone(),
            rx: self.slot.subscribe(),
            request,
            last_sent: None,
        };
        self.update(|d| {
            d.requests.insert(id, request);
        });
        sub
    }

    /// Number of subscribers now.
    pub fn subscribers(&self) -> usize {
        self.subscribers.load(Ordering::Relaxed)
    }

    fn update(&self, f: impl FnOnce(&mut Demand)) {
        let mut d = super::lock(&self.demand);
        f(&mut d);
        let min_steps = d.requests.values().filter_map(|r| r.every_steps).min();
        let min_ms = d.requests.values().filter_map(|r| r.every_ms).min();
        self.min_steps
            .store(min_steps.unwrap_or(u64::MAX), Ordering::Relaxed);
        self.min_ms
            .store(min_ms.unwrap_or(u64::MAX), Ordering::Relaxed);
        let wanted = d
            .requests
            .values()
            .fold(0u8, |bits, r| bits | (1 << r.field as u8));
        self.wanted.store(wanted, Ordering::Relaxed);
        self.subscribers.store(d.requests.len(), Ordering::Relaxed);
        self.urgent.store(true, Ordering::Relaxed);
    }
}

/// One subscriber's view of the slot.
#[derive(Debug)]
pub struct FrameSubscription {
    id: u64,
    frames: Arc<Frames>,
    rx: watch::Receiver<Option<Arc<Frame>>>,
    request: FrameRequest,
    last_sent: Option<(u64, Instant)>,
}

impl FrameSubscription {
    /// Change what this subscriber asks for.
    pub fn set(&mut self, request: FrameRequest) {
        self.request = request;
        self.last_sent = None;
        let id = self.id;
        self.frames.update(|d| {
            d.requests.insert(id, request);
        });
        self.rx.mark_changed();
    }

    /// The next message to send: waits for a new frame that is due for this subscriber and
    /// returns its encoding. `None` when the slot is gone (the job ended).
    pub async fn next(&mut self) -> Option<axum::body::Bytes> {
        loop {
            self.rx.changed().await.ok()?;
            let frame = self.rx.borrow_and_update().clone();
            let Some(frame) = frame else { continue };
            let now = Instant::now();
            // a frame rendered before this subscriber's field was asked for lacks it: the
            // next one (rendered at once: the request marked the demand urgent) has it
            if self.request.due(self.last_sent, frame.step, now)
                && let Some(b) = frame.encoded(self.request.field, self.request.encoding)
            {
                self.last_sent = Some((frame.step, now));
                return Some(b);
            }
        }
    }
}

impl Drop for FrameSubscription {
    fn drop(&mut self) {
        let id = self.id;
        self.frames.update(|d| {
            d.requests.remove(&id);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mlemp_core::fields::{FieldSet, GridInfo};

    fn fields(step: u64, speed: Vec<f64>) -> Fields {
        let n = speed.len();
        Fields {
            grid: GridInfo {
                nx: n,
                ny: 1,
                x0: 0.0,
                y0: 0.0,
                dx: 0.5,
                dy: 0.25,
            },
            t: 1.5,
            step,
            averaged: false,
            fields: FieldSet {
                u: vec![0.0; n],
                v: vec![0.0; n],
                p: vec![0.0; n],
                speed,
                vorticity: vec![0.0; n],
            },
        }
    }

    fn req(every_steps: Option<u64>, every_ms: Option<u64>) -> FrameRequest {
        FrameRequest {
            field: FieldKind::Speed,
            encoding: Encoding::U8,
            every_steps,
            every_ms,
        }
    }

    #[test]
    fn u8_frame_header_and_levels_follow_the_documented_layout() {
        let f = Frame::from_fields(&fields(7, vec![1.0, 2.0, f64::NAN, 3.0]));
        let b = f.encoded(FieldKind::Speed, Encoding::U8).unwrap();
        assert_eq!(&b[0..4], MAGIC);
        assert_eq!(b[4], 1);
        assert_eq!(b[5], 5);
        assert_eq!(u64::from_le_bytes(b[8..16].try_into().unwrap()), 7);
        assert_eq!(f64::from_le_bytes(b[16..24].try_into().unwrap()), 1.5);
        assert_eq!(u32::from_le_bytes(b[24..28].try_into().unwrap()), 4);
        assert_eq!(u32::from_le_bytes(b[28..32].try_into().unwrap()), 1);
        assert_eq!(f32::from_le_bytes(b[32..36].try_into().unwrap()), 1.0);
        assert_eq!(f32::from_le_bytes(b[36..40].try_into().unwrap()), 3.0);
        assert_eq!(f32::from_le_bytes(b[40..44].try_into().unwrap()), 0.5);
        assert_eq!(&b[48..53], b"speed");
        assert_eq!(&b[53..56], &[0, 0, 0]);
        assert_eq!(&b[56..], &[0, 127, U8_SOLID, 254]);
    }

    #[test]
    fn f32_frame_carries_the_values_and_nan_solids() {
        let f = Frame::from_fields(&fields(1, vec![0.25, f64::NAN]));
        let b = f.encoded(FieldKind::Speed, Encoding::F32).unwrap();
        assert_eq!(b.len(), 56 + 8);
        assert_eq!(f32::from_le_bytes(b[56..60].try_into().unwrap()), 0.25);
        assert!(f32::from_le_bytes(b[60..64].try_into().unwrap()).is_nan());
    }

    #[test]
    fn nothing_is_rendered_without_a_subscriber_and_rendering_follows_the_fastest_interval() {
        let frames = Arc::new(Frames::default());
        let mut renders = 0;
        frames.offer(1, |_| {
            renders += 1;
            Frame::from_fields(&fields(1, vec![1.0]))
        });
        assert_eq!(renders, 0);
        let a = frames.subscribe(req(Some(10), None));
        let b = frames.subscribe(req(Some(4), None));
        for step in 1..=21 {
            // steps of 2 ms: far longer than a render / MAX_SOLVER_SHARE
            std::thread::sleep(Duration::from_millis(2));
            frames.offer(step, |_| {
                renders += 1;
                Frame::from_fields(&fields(step, vec![1.0]))
            });
        }
        // step 1 (new subscribers), then every 4 steps: 5, 9, 13, 17, 21
        assert_eq!(renders, 6);
        drop(b);
        drop(a);
        assert_eq!(frames.subscribers(), 0);
        frames.offer(100, |_| {
            renders += 1;
            Frame::from_fields(&fields(100, vec![1.0]))
        });
        assert_eq!(renders, 6);
    }

    #[test]
    fn an_expensive_render_waits_for_its_budget() {
        // The contract: after a render that took c, the next starts no sooner than
        // c / MAX_SOLVER_SHARE later, and rendering resumes after that. Checked against the
        // measured render times (a loaded machine stretches the 2 ms sleep; the bound follows).
        let frames = Arc::new(Frames::default());
        let _sub = frames.subscribe(req(Some(1), None));
        let mut renders: Vec<(Instant, Duration)> = Vec::new();
        let t0 = Instant::now();
        let mut step = 0;
        while renders.len() < 3 && t0.elapsed() < Duration::from_secs(10) {
            step += 1;
            frames.offer(step, |_| {
                let start = Instant::now();
                std::thread::sleep(Duration::from_millis(2));
                renders.push((start, start.elapsed()));
                Frame::from_fields(&fields(step, vec![1.0]))
            });
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(renders.len(), 3, "rendering resumed after its budget");
        for w in renders.windows(2) {
            let ((t_a, cost), (t_b, _)) = (w[0], w[1]);
            let gap = t_b.duration_since(t_a).as_secs_f64();
            assert!(
                gap >= cost.as_secs_f64() / MAX_SOLVER_SHARE,
                "gap {gap:.4} s after a render of {:.4} s",
                cost.as_secs_f64()
            );
        }
        assert!(
            step > 3 * 2,
            "the steps between renders skipped rendering ({step} steps)"
        );
    }

    #[tokio::test]
    async fn a_slow_subscriber_gets_only_the_latest_frame() {
        let frames = Arc::new(Frames::default());
        let mut sub = frames.subscribe(req(Some(1), None));
        for step in 1..=50 {
            std::thread::sleep(Duration::from_millis(2));
            frames.offer(step, |_| {
                Frame::from_fields(&fields(step, vec![step as f64]))
            });
        }
        let b = sub.next().await.unwrap();
        assert_eq!(u64::from_le_bytes(b[8..16].try_into().unwrap()), 50);
        // nothing newer is queued behind it
        let next = tokio::time::timeout(Duration::from_millis(50), sub.next()).await;
        assert!(next.is_err());
    }

    #[test]
    fn request_due_by_steps_or_by_time() {
        let t0 = Instant::now();
        let r = req(Some(5), Some(1000));
        assert!(r.due(None, 0, t0));
        assert!(!r.due(Some((10, t0)), 14, t0));
        assert!(r.due(Some((10, t0)), 15, t0));
        assert!(r.due(Some((10, t0)), 11, t0 + Duration::from_millis(1000)));
    }
}
