//! Several states at once: the arithmetic of the batch kernels on [`LANES`] states side by side.
//!
//! A batch of independent states (FK, Jacobians, RNEA of `(N, n)` arrays) does the same operations
//! on every state. [`F4`] holds one number of four states, and each operation on it is the same
//! IEEE operation on each lane; inside a function compiled with AVX2 (see [`crate::cpu`]) it is one
//! vector instruction for four states, so the kernels built from it need about a quarter of the
//! instructions of four scalar calls. The spatial types here ([`V3`], [`Rot4`], [`Se34`],
//! [`Motion4`], [`Force4`]) mirror those of [`crate::spatial`] (linear part first), and
//! [`parent_frame4`] is [`crate::dynamics::parent_frame`] on four joint values.
//!
//! Each kernel performs the operations of its one-state algorithm in the same order (the fused
//! multiply-adds of the dynamics included: the `*_fused` helpers mirror those of
//! [`crate::spatial`]), so a batch gives the one-state results bit for bit; the tests check it.

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

use crate::math::{sin_cos_in_range, sin_cos_reduced, Real};
use crate::model::{Joint, JointType, Model};
use crate::spatial::{RigidInertia, Se3, Vec3};

/// States processed side by side.
pub const LANES: usize = 4;

/// One number of [`LANES`] states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(32))]
pub struct F4(pub [f64; LANES]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                let (a, b) = (self.0, o.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
        impl $tr<f64> for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: f64) -> F4 {
                self.$f(F4::splat(o))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        let a = self.0;
        F4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl AddAssign for F4 {
    #[inline(always)]
    fn add_assign(&mut self, o: F4) {
        *self = *self + o;
    }
}

impl F4 {
    /// `x` in every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> F4 {
        F4([x; LANES])
    }

    /// Zero in every lane.
    #[inline(always)]
    pub fn zero() -> F4 {
        F4([0.0; LANES])
    }

    /// `self * b + c` in each lane with one rounding ([`f64::mul_add`]), as the one-state
    /// kernels of [`crate::spatial`] compute it.
    #[inline(always)]
    pub fn mul_add(self, b: F4, c: F4) -> F4 {
        let (x, y, z) = (self.0, b.0, c.0);
        F4([
            x[0].mul_add(y[0], z[0]),
            x[1].mul_add(y[1], z[1]),
            x[2].mul_add(y[2], z[2]),
            x[3].mul_add(y[3], z[3]),
        ])
    }

    /// Lane k from `x[k * stride + i]`: value `i` of [`LANES`] consecutive rows of `stride` values.
    #[inline(always)]
    pub fn gather(x: &[f64], stride: usize, i: usize) -> F4 {
        let x = &x[i..i + 3 * stride + 1];
        F4([x[0], x[stride], x[2 * stride], x[3 * stride]])
    }

    /// Writes lane k to `out[k * stride + i]`.
    #[inline(always)]
    pub fn scatter(self, out: &mut [f64], stride: usize, i: usize) {
        let out = &mut out[i..i + 3 * stride + 1];
        out[0] = self.0[0];
        out[stride] = self.0[1];
        out[2 * stride] = self.0[2];
        out[3 * stride] = self.0[3];
    }
}

impl Real for F4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F4::splat(x)
    }
    #[inline(always)]
    fn quadrant(kb: F4) -> (F4, F4) {
        let (mut odd, mut sign) = (F4::zero(), F4::zero());
        for k in 0..LANES {
            (odd.0[k], sign.0[k]) = f64::quadrant(kb.0[k]);
        }
        (odd, sign)
    }
}

/// `(sin x, cos x)` of each lane, as [`crate::math::sin_cos`] computes them (lanes outside its
/// reduced range fall back to it one by one).
#[inline(always)]
pub fn sin_cos4(x: F4) -> (F4, F4) {
    let in_range = x.0.iter().all(|&v| sin_cos_in_range(v));
    if in_range {
        return sin_cos_reduced(x);
    }
    sin_cos4_slow(x)
}

#[cold]
#[inline(never)]
fn sin_cos4_slow(x: F4) -> (F4, F4) {
    let (mut s, mut c) = (F4::zero(), F4::zero());
    for k in 0..LANES {
        (s.0[k], c.0[k]) = crate::math::sin_cos(x.0[k]);
    }
    (s, c)
}

/// A 3-vector of [`LANES`] states.
pub type V3 = [F4; 3];

/// `a + b`.
#[inline(always)]
pub fn add3(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a - b`.
#[inline(always)]
pub fn sub3(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a s` for a constant `s`.
#[inline(always)]
pub fn scale3(a: &V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `a × b`.
#[inline(always)]
pub fn cross3(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `c × b` for a constant `c`.
#[inline(always)]
pub fn cross3_const(c: &Vec3, b: &V3) -> V3 {
    [
        b[2] * c[1] - b[1] * c[2],
        b[0] * c[2] - b[2] * c[0],
        b[1] * c[0] - b[0] * c[1],
    ]
}

/// `a · b` with fused multiply-adds, as [`crate::spatial::dot3`].
#[inline(always)]
pub fn dot3_fused(a: &V3, b: &V3) -> F4 {
    a[0].mul_add(b[0], a[1].mul_add(b[1], a[2] * b[2]))
}

/// `c + a × b` with fused multiply-adds, as [`crate::spatial::cross_add`].
#[inline(always)]
pub fn cross_add3(a: &V3, b: &V3, c: &V3) -> V3 {
    [
        a[1].mul_add(b[2], (-a[2]).mul_add(b[1], c[0])),
        a[2].mul_add(b[0], (-a[0]).mul_add(b[2], c[1])),
        a[0].mul_add(b[1], (-a[1]).mul_add(b[0], c[2])),
    ]
}

/// `a × b` with fused multiply-adds, as [`crate::spatial::cross3`].
#[inline(always)]
pub fn cross3_fused(a: &V3, b: &V3) -> V3 {
    [
        a[1].mul_add(b[2], -(a[2] * b[1])),
        a[2].mul_add(b[0], -(a[0] * b[2])),
        a[0].mul_add(b[1], -(a[1] * b[0])),
    ]
}

/// A constant vector in every lane.
#[inline(always)]
pub fn splat3(c: &Vec3) -> V3 {
    [F4::splat(c[0]), F4::splat(c[1]), F4::splat(c[2])]
}

/// A rotation of [`LANES`] states, by columns: `cols[j][i]` is entry (i, j).
#[derive(Debug, Clone, Copy, Default)]
pub struct Rot4 {
    /// The three columns.
    pub cols: [V3; 3],
}

impl Rot4 {
    /// `R v`.
    #[inline(always)]
    pub fn mul(&self, v: &V3) -> V3 {
        let c = &self.cols;
        [
            c[0][0] * v[0] + c[1][0] * v[1] + c[2][0] * v[2],
            c[0][1] * v[0] + c[1][1] * v[1] + c[2][1] * v[2],
            c[0][2] * v[0] + c[1][2] * v[1] + c[2][2] * v[2],
        ]
    }

    /// `R^T v`.
    #[inline(always)]
    pub fn tr_mul(&self, v: &V3) -> V3 {
        let c = &self.cols;
        [dot3(&c[0], v), dot3(&c[1], v), dot3(&c[2], v)]
    }

    /// `R v` with fused multiply-adds, as [`crate::spatial::mat_vec`].
    #[inline(always)]
    pub fn mul_fused(&self, v: &V3) -> V3 {
        let c = &self.cols;
        let row = |i: usize| c[2][i].mul_add(v[2], c[1][i].mul_add(v[1], c[0][i] * v[0]));
        [row(0), row(1), row(2)]
    }

    /// `R^T v` with fused multiply-adds, as [`crate::spatial::mat_tr_vec`].
    #[inline(always)]
    pub fn tr_mul_fused(&self, v: &V3) -> V3 {
        let c = &self.cols;
        let col = |j: usize| c[j][2].mul_add(v[2], c[j][1].mul_add(v[1], c[j][0] * v[0]));
        [col(0), col(1), col(2)]
    }

    /// `R B` for a constant rotation (or any 3x3 matrix) `B`.
    #[inline(always)]
    pub fn mul_const(&self, b: &crate::spatial::Mat3) -> Rot4 {
        let c = &self.cols;
        let col = |j: usize| -> V3 {
            let mut out = [F4::zero(); 3];
            for (i, o) in out.iter_mut().enumerate() {
                *o = c[0][i] * b[(0, j)] + c[1][i] * b[(1, j)] + c[2][i] * b[(2, j)];
            }
            out
        };
        Rot4 {
            cols: [col(0), col(1), col(2)],
        }
    }
}

/// `a · b`.
#[inline(always)]
pub fn dot3(a: &V3, b: &V3) -> F4 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A rigid transform of [`LANES`] states (as [`Se3`]: `p_A = R p_B + p`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Se34 {
    /// Rotation of B in A.
    pub r: Rot4,
    /// Origin of B in A.
    pub p: V3,
}

/// A spatial motion `[v; w]` of [`LANES`] states.
#[derive(Debug, Clone, Copy, Default)]
pub struct Motion4 {
    /// Linear part.
    pub v: V3,
    /// Angular part.
    pub w: V3,
}

/// A spatial force `[f; n]` of [`LANES`] states.
#[derive(Debug, Clone, Copy, Default)]
pub struct Force4 {
    /// Force.
    pub f: V3,
    /// Moment.
    pub n: V3,
}

impl Se34 {
    /// A constant transform in every lane.
    #[inline(always)]
    pub fn splat(t: &Se3) -> Se34 {
        let col = |j: usize| splat3(&t.r.column(j).into_owned());
        Se34 {
            r: Rot4 {
                cols: [col(0), col(1), col(2)],
            },
            p: splat3(&t.p),
        }
    }

    /// `self * other` for a constant `other` (the tool pose, a link offset).
    #[inline(always)]
    pub fn mul_const(&self, other: &Se3) -> Se34 {
        let p = self.r.mul(&splat3(&other.p));
        Se34 {
            r: self.r.mul_const(&other.r),
            p: add3(&p, &self.p),
        }
    }

    /// `self * other`.
    #[inline(always)]
    pub fn mul(&self, other: &Se34) -> Se34 {
        let c = &other.r.cols;
        Se34 {
            r: Rot4 {
                cols: [self.r.mul(&c[0]), self.r.mul(&c[1]), self.r.mul(&c[2])],
            },
            p: add3(&self.r.mul(&other.p), &self.p),
        }
    }

    /// A motion in A coordinates, expressed in B: `w_B = R^T w`, `v_B = R^T (v - p × w)`.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion4) -> Motion4 {
        Motion4 {
            v: self.r.tr_mul_fused(&cross_add3(&m.w, &self.p, &m.v)),
            w: self.r.tr_mul_fused(&m.w),
        }
    }

    /// A force in B coordinates, expressed in A: `f_A = R f`, `n_A = R n + p × f_A`.
    #[inline(always)]
    pub fn act_force(&self, f: &Force4) -> Force4 {
        let fa = self.r.mul_fused(&f.f);
        Force4 {
            n: cross_add3(&self.p, &fa, &self.r.mul_fused(&f.n)),
            f: fa,
        }
    }
}

/// [`crate::dynamics::parent_frame`] on [`LANES`] values of the joint: `placement * Motion_z(q +
/// offset)`.
#[inline(always)]
pub fn parent_frame4(j: &Joint, q: F4) -> Se34 {
    frame_times_motion(&Se34::splat(&j.placement), j.joint_type, q + j.offset)
}

/// `T_0_Ji` of every joint at [`LANES`] states into `frames` (`n` of them): the forward kinematics
/// of [`crate::kinematics::forward_unchecked`], each `T_0_J(i-1) * placement * Motion_z`.
/// `qs`: [`LANES`] rows of `n` values.
#[inline(always)]
pub fn joint_frames4(model: &Model, qs: &[f64], frames: &mut [Se34]) {
    let n = model.n();
    let mut prev: Option<Se34> = None;
    for (i, j) in model.joints().iter().enumerate() {
        let v = F4::gather(qs, n, i) + j.offset;
        let t = match prev {
            // the first joint frame is its placement moved by q: no product with the identity
            None => frame_times_motion(&Se34::splat(&j.placement), j.joint_type, v),
            Some(p) => frame_times_motion(&p.mul_const(&j.placement), j.joint_type, v),
        };
        frames[i] = t;
        prev = Some(t);
    }
}

/// `T * Motion_z(v)`: a rotation about (revolute) or a translation along (prismatic) T's z axis by
/// `v`, as [`Se3::mul_rot_z`] and [`Se3::mul_trans_z`] compute it.
#[inline(always)]
fn frame_times_motion(t: &Se34, jt: JointType, v: F4) -> Se34 {
    let [x, y, z] = t.r.cols;
    match jt {
        JointType::Revolute => {
            let (s, c) = sin_cos4(v);
            let cx = [
                x[0] * c + y[0] * s,
                x[1] * c + y[1] * s,
                x[2] * c + y[2] * s,
            ];
            let cy = [
                y[0] * c - x[0] * s,
                y[1] * c - x[1] * s,
                y[2] * c - x[2] * s,
            ];
            Se34 {
                r: Rot4 { cols: [cx, cy, z] },
                p: t.p,
            }
        }
        JointType::Prismatic => Se34 {
            r: t.r,
            p: [t.p[0] + z[0] * v, t.p[1] + z[1] * v, t.p[2] + z[2] * v],
        },
    }
}

impl Add for Motion4 {
    type Output = Motion4;
    #[inline(always)]
    fn add(self, o: Motion4) -> Motion4 {
        Motion4 {
            v: add3(&self.v, &o.v),
            w: add3(&self.w, &o.w),
        }
    }
}

impl Add for Force4 {
    type Output = Force4;
    #[inline(always)]
    fn add(self, o: Force4) -> Force4 {
        Force4 {
            f: add3(&self.f, &o.f),
            n: add3(&self.n, &o.n),
        }
    }
}

impl Motion4 {
    /// The spatial cross product `self ×* f`: `[w × f.f; w × f.n + v × f.f]`.
    #[inline(always)]
    pub fn cross_force(&self, f: &Force4) -> Force4 {
        Force4 {
            f: cross3_fused(&self.w, &f.f),
            n: cross_add3(&self.v, &f.f, &cross3_fused(&self.w, &f.n)),
        }
    }

    /// `self += S s`: the joint's unit twist (along z) scaled by `s`.
    #[inline(always)]
    pub fn add_subspace(&mut self, jt: JointType, s: F4) {
        match jt {
            JointType::Revolute => self.w[2] += s,
            JointType::Prismatic => self.v[2] += s,
        }
    }

    /// `self × (S s)`, written out as [`crate::dynamics`] does for one state.
    #[inline(always)]
    pub fn cross_subspace(&self, jt: JointType, s: F4) -> Motion4 {
        let z = F4::zero();
        match jt {
            JointType::Revolute => Motion4 {
                v: [self.v[1] * s, -self.v[0] * s, z],
                w: [self.w[1] * s, -self.w[0] * s, z],
            },
            JointType::Prismatic => Motion4 {
                v: [self.w[1] * s, -self.w[0] * s, z],
                w: [z; 3],
            },
        }
    }
}

impl Force4 {
    /// `S^T f`: the z moment (revolute) or the z force (prismatic).
    #[inline(always)]
    pub fn project(&self, jt: JointType) -> F4 {
        match jt {
            JointType::Revolute => self.n[2],
            JointType::Prismatic => self.f[2],
        }
    }
}

/// The momentum `I m = [m v - h × w; Ibar w + h × v]` of a constant rigid-body inertia.
#[inline(always)]
pub fn inertia_mul_motion(i: &RigidInertia, m: &Motion4) -> Force4 {
    let ibar = &i.ibar;
    let w = &m.w;
    let c = |r: usize, k: usize| F4::splat(ibar[(r, k)]);
    let row = |r: usize| c(r, 2).mul_add(w[2], c(r, 1).mul_add(w[1], c(r, 0) * w[0]));
    let iw = [row(0), row(1), row(2)];
    let h = splat3(&i.h);
    Force4 {
        f: cross_add3(&m.w, &h, &scale3(&m.v, i.mass)),
        n: cross_add3(&h, &m.v, &iw),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos4_is_sin_cos_lane_by_lane() {
        let xs = [
            -3.0e5, -7.5, -0.3, 0.0, 1.2, 2.9, 4.71238898, 1.0e6, 12.0, -1e-9, 3.3, 9e5,
        ];
        for chunk in xs.chunks(4) {
            let x = F4([chunk[0], chunk[1], chunk[2], chunk[3]]);
            let (s, c) = sin_cos4(x);
            for k in 0..LANES {
                let (s0, c0) = crate::math::sin_cos(x.0[k]);
                assert_eq!(
                    (s.0[k].to_bits(), c.0[k].to_bits()),
                    (s0.to_bits(), c0.to_bits())
                );
            }
        }
    }

    #[test]
    fn gather_and_scatter_are_inverse() {
        let x: Vec<f64> = (0..12).map(f64::from).collect();
        let g = F4::gather(&x, 3, 1);
        assert_eq!(g.0, [1.0, 4.0, 7.0, 10.0]);
        let mut y = vec![0.0; 12];
        g.scatter(&mut y, 3, 1);
        assert_eq!(y[1], 1.0);
        assert_eq!(y[10], 10.0);
    }
}
