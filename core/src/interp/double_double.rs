//! Double-double arithmetic (about 32 significant digits): independent high-precision
//! references for the interpolation tests only (compiled under `cfg(test)`).
//!
//! A value is the unevaluated sum `hi + lo` (Dekker's two-sum / two-product, with `mul_add`
//! for the exact product error). Depends on nothing.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// An unevaluated sum `hi + lo`, `|lo| <= ulp(hi)/2`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dd {
    pub hi: f64,
    pub lo: f64,
}

fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd {
        hi: s,
        lo: (a - (s - bb)) + (b - bb),
    }
}

fn quick(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd {
        hi: s,
        lo: b - (s - a),
    }
}

impl Dd {
    pub fn new(x: f64) -> Self {
        Dd { hi: x, lo: 0.0 }
    }
    pub fn to_f64(self) -> f64 {
        self.hi + self.lo
    }
    pub fn sqrt(self) -> Self {
        if self.hi <= 0.0 {
            return Dd::new(0.0);
        }
        let y = Dd::new(self.hi.sqrt());
        y + (self - y * y) / (y + y)
    }
}

impl Add for Dd {
    type Output = Dd;
    fn add(self, o: Dd) -> Dd {
        let s = two_sum(self.hi, o.hi);
        let t = two_sum(self.lo, o.lo);
        let s = quick(s.hi, s.lo + t.hi);
        quick(s.hi, s.lo + t.lo)
    }
}
impl Neg for Dd {
    type Output = Dd;
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}
impl Sub for Dd {
    type Output = Dd;
    fn sub(self, o: Dd) -> Dd {
        self + (-o)
    }
}
impl Mul for Dd {
    type Output = Dd;
    fn mul(self, o: Dd) -> Dd {
        let p = self.hi * o.hi;
        let e = self.hi.mul_add(o.hi, -p);
        quick(p, e + (self.hi * o.lo + self.lo * o.hi))
    }
}
impl Div for Dd {
    type Output = Dd;
    fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self - o * Dd::new(q1);
        let q2 = r.hi / o.hi;
        let r = r - o * Dd::new(q2);
        let q3 = r.hi / o.hi;
        quick(q1, q2) + Dd::new(q3)
    }
}

/// Gaussian elimination with partial pivoting, row-major `n x n`.
pub fn solve(mut a: Vec<Dd>, mut b: Vec<Dd>, n: usize) -> Vec<Dd> {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i * n + k].hi.abs().total_cmp(&a[j * n + k].hi.abs()))
            .unwrap_or(k);
        for j in 0..n {
            a.swap(k * n + j, p * n + j);
        }
        b.swap(k, p);
        for i in k + 1..n {
            let l = a[i * n + k] / a[k * n + k];
            for j in k..n {
                a[i * n + j] = a[i * n + j] - l * a[k * n + j];
            }
            b[i] = b[i] - l * b[k];
        }
    }
    for k in (0..n).rev() {
        let mut acc = b[k];
        for j in k + 1..n {
            acc = acc - a[k * n + j] * b[j];
        }
        b[k] = acc / a[k * n + k];
    }
    b
}

mod tests {
    use super::*;

    #[test]
    fn dd_sqrt_and_div() {
        let two = Dd::new(2.0);
        let r = two.sqrt();
        let e = r * r - two;
        assert!(e.to_f64().abs() < 1e-30);
        let q = Dd::new(1.0) / Dd::new(3.0);
        assert!((q * Dd::new(3.0) - Dd::new(1.0)).to_f64().abs() < 1e-31);
    }
}
