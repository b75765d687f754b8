//! Time averaging for `output.average_over`: each step's dt goes to the window its end time
//! falls in; a window closes when a step ends on or beyond its end, storing its mean and the
//! change against the previous mean (the steady residual of averaged runs).

use crate::model::{Averager, Model};

/// Accumulate the step of size `dt` (T) that just ended at `m.clock.time`.
pub fn update(m: &mut Model, dt: f64) {
    let t = m.clock.time;
    let Some(a) = m.averager.as_mut() else {
        return;
    };
    let idx = ((t - 1e-9 * a.window) / a.window).floor().max(0.0) as u64;
    if idx > a.index && a.acc_t > 0.0 {
        close_window(a, (a.index + 1) as f64 * a.window);
    }
    a.index = a.index.max(idx);
    for (acc, x) in a.acc_u.iter_mut().zip(&m.u) {
        *acc += dt * x;
    }
    for (acc, x) in a.acc_v.iter_mut().zip(&m.v) {
        *acc += dt * x;
    }
    for (acc, x) in a.acc_p.iter_mut().zip(&m.p) {
        *acc += dt * x;
    }
    a.acc_t += dt;
    let end = (a.index + 1) as f64 * a.window;
    if t >= end - 1e-9 * a.window {
        close_window(a, end);
        a.index += 1;
    }
}

/// Finish the current window: store its mean and the change against the previous mean (in
/// place: the previous mean's buffers are reused).
fn close_window(a: &mut Averager, end: f64) {
    let inv = 1.0 / a.acc_t;
    match &mut a.last {
        Some((mu, mv, mp, t)) => {
            let mut r: f64 = 0.0;
            for (m, acc) in mu
                .iter_mut()
                .zip(&mut a.acc_u)
                .chain(mv.iter_mut().zip(&mut a.acc_v))
            {
                let new = *acc * inv;
                r = r.max((new - *m).abs());
                *m = new;
                *acc = 0.0;
            }
            for (m, acc) in mp.iter_mut().zip(&mut a.acc_p) {
                *m = *acc * inv;
                *acc = 0.0;
            }
            *t = end;
            a.residual = Some(r / a.window);
        }
        None => {
            let mean = |acc: &mut Vec<f64>| -> Vec<f64> {
                let m = acc.iter().map(|x| x * inv).collect();
                acc.iter_mut().for_each(|x| *x = 0.0);
                m
            };
            let (mu, mv, mp) = (mean(&mut a.acc_u), mean(&mut a.acc_v), mean(&mut a.acc_p));
            a.last = Some((mu, mv, mp, end));
        }
    }
    a.acc_t = 0.0;
}
