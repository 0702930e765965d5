//! Eight f64 lanes as a plain array with element-wise operators.
//!
//! Hand-written rather than `wide`/`std::simd`: the loops below are compiled for the instruction set
//! of the function they are inlined into, so one source gives AVX-512 (one zmm register per value),
//! AVX2 (two ymm) or SSE2 (four xmm) code under `#[target_feature]` with run-time detection, while
//! `wide` fixes its instruction set at build time and `std::simd` is not stable. Every operation is a
//! correctly rounded IEEE operation per lane, so each lane computes exactly what scalar code does.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lane count.
pub(super) const W: usize = 8;

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(super) struct F8(pub [f64; W]);

/// Lane mask.
#[derive(Clone, Copy, Debug)]
pub(super) struct M8(pub [bool; W]);

impl F8 {
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        F8([x; W])
    }

    /// Lane l = f(l). (Plain loops here and below: `std::array::from_fn`/`map` are not reliably
    /// inlined, and a call per lane would undo the vectorization.)
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let mut r = [0.0; W];
        for (l, x) in r.iter_mut().enumerate() {
            *x = f(l);
        }
        F8(r)
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self::from_fn(|l| f(self.0[l]))
    }

    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self::from_fn(|l| f(self.0[l], o.0[l]))
    }

    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }

    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    /// `f64::max` per lane (the other operand when one is NaN).
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        self.zip(o, f64::max)
    }

    #[inline(always)]
    pub fn gt(self, o: Self) -> M8 {
        M8::from_fn(|l| self.0[l] > o.0[l])
    }

    #[inline(always)]
    pub fn eq(self, o: Self) -> M8 {
        M8::from_fn(|l| self.0[l] == o.0[l])
    }
}

impl M8 {
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        let mut r = [false; W];
        for (l, x) in r.iter_mut().enumerate() {
            *x = f(l);
        }
        M8(r)
    }

    /// Whether any lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().any(|&b| b)
    }

    /// `if self { a } else { b }` per lane.
    #[inline(always)]
    pub fn select(self, a: F8, b: F8) -> F8 {
        F8::from_fn(|l| if self.0[l] { a.0[l] } else { b.0[l] })
    }

    #[inline(always)]
    pub fn select3(self, a: V8, b: V8) -> V8 {
        [
            self.select(a[0], b[0]),
            self.select(a[1], b[1]),
            self.select(a[2], b[2]),
        ]
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, o: F8) -> F8 {
                F8::from_fn(|l| self.0[l] $op o.0[l])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        self.map(|x| -x)
    }
}

/// 3-vectors of lanes, the `vec3` helpers with the same operation order.
pub(super) type V8 = [F8; 3];

#[inline(always)]
pub(super) fn add(a: V8, b: V8) -> V8 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline(always)]
pub(super) fn sub(a: V8, b: V8) -> V8 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline(always)]
pub(super) fn scale(a: V8, s: F8) -> V8 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline(always)]
pub(super) fn dot(a: V8, b: V8) -> F8 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline(always)]
pub(super) fn cross(a: V8, b: V8) -> V8 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline(always)]
pub(super) fn norm2(a: V8) -> F8 {
    dot(a, a)
}
/// `a + s·b`.
#[inline(always)]
pub(super) fn axpy(a: V8, s: F8, b: V8) -> V8 {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}
