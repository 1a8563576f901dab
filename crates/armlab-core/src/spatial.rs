//! Rigid transforms (SE(3)) and spatial vectors.
//!
//! This is the only file that knows the order of spatial vectors: armlab puts the **linear part first**,
//! twist `[v; w]` and wrench `[f; n]`, as in the geometric Jacobian of Craig, Spong and Corke.
//! (Featherstone, Modern Robotics and MuJoCo put the angular part first.)

use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3, Vector6};

use crate::math::sin_cos;

/// 3-vector of f64.
pub type Vec3 = Vector3<f64>;
/// 3x3 matrix of f64.
pub type Mat3 = Matrix3<f64>;
/// 6-vector of f64 (a motion `[v; w]` or a force `[f; n]`, linear part first).
pub type Vec6 = Vector6<f64>;
/// 6x6 matrix of f64 in the linear-first block layout.
pub type Mat6 = Matrix6<f64>;

/// `a · b` with fused multiply-adds.
#[inline(always)]
pub(crate) fn dot3(a: &Vec3, b: &Vec3) -> f64 {
    a[0].mul_add(b[0], a[1].mul_add(b[1], a[2] * b[2]))
}

/// `R x` with fused multiply-adds, column by column.
#[inline(always)]
pub(crate) fn mat_vec(r: &Mat3, x: &Vec3) -> Vec3 {
    let f = |i: usize| r[(i, 2)].mul_add(x[2], r[(i, 1)].mul_add(x[1], r[(i, 0)] * x[0]));
    Vec3::new(f(0), f(1), f(2))
}

/// `R^T x` with fused multiply-adds.
#[inline(always)]
pub(crate) fn mat_tr_vec(r: &Mat3, x: &Vec3) -> Vec3 {
    let f = |j: usize| r[(2, j)].mul_add(x[2], r[(1, j)].mul_add(x[1], r[(0, j)] * x[0]));
    Vec3::new(f(0), f(1), f(2))
}

/// `c + a × b` with fused multiply-adds.
#[inline(always)]
pub(crate) fn cross_add(a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    Vec3::new(
        a[1].mul_add(b[2], (-a[2]).mul_add(b[1], c[0])),
        a[2].mul_add(b[0], (-a[0]).mul_add(b[2], c[1])),
        a[0].mul_add(b[1], (-a[1]).mul_add(b[0], c[2])),
    )
}

/// `a × b` with fused multiply-adds.
#[inline(always)]
pub(crate) fn cross3(a: &Vec3, b: &Vec3) -> Vec3 {
    Vec3::new(
        a[1].mul_add(b[2], -(a[2] * b[1])),
        a[2].mul_add(b[0], -(a[0] * b[2])),
        a[0].mul_add(b[1], -(a[1] * b[0])),
    )
}

/// A rigid transform `T_A_B`: the pose of frame B in frame A, `p_A = R p_B + p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    /// Rotation of B in A (orthonormal, det +1).
    pub r: Mat3,
    /// Origin of B in A.
    pub p: Vec3,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity transform.
    #[inline]
    pub fn identity() -> Self {
        Se3 {
            r: Mat3::identity(),
            p: Vec3::zeros(),
        }
    }

    /// From a rotation and a translation.
    #[inline]
    pub fn new(r: Mat3, p: Vec3) -> Self {
        Se3 { r, p }
    }

    /// Pure rotation about x by `angle` rad.
    #[inline]
    pub fn rot_x(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Se3::new(
            Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            Vec3::zeros(),
        )
    }

    /// Pure rotation about z by `angle` rad.
    #[inline]
    pub fn rot_z(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Se3::new(
            Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
            Vec3::zeros(),
        )
    }

    /// Pure translation.
    #[inline]
    pub fn trans(x: f64, y: f64, z: f64) -> Self {
        Se3::new(Mat3::identity(), Vec3::new(x, y, z))
    }

    /// Composition `self * other` (`T_A_C = T_A_B * T_B_C`).
    #[inline]
    pub fn mul(&self, other: &Se3) -> Se3 {
        Se3 {
            r: self.r * other.r,
            p: self.r * other.p + self.p,
        }
    }

    /// The inverse transform `T_B_A`.
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.r.transpose();
        Se3 {
            r: rt,
            p: -(rt * self.p),
        }
    }

    /// Maps a point of B into A.
    #[inline]
    pub fn transform_point(&self, x: &Vec3) -> Vec3 {
        self.r * x + self.p
    }

    /// `self * RotZ(angle)`, computed without a full matrix product.
    #[inline(always)]
    pub fn mul_rot_z(&self, angle: f64) -> Se3 {
        let (s, c) = sin_cos(angle);
        let x = self.r.column(0).into_owned();
        let y = self.r.column(1).into_owned();
        let mut r = self.r;
        r.set_column(0, &(x * c + y * s));
        r.set_column(1, &(y * c - x * s));
        Se3 { r, p: self.p }
    }

    /// `self * TransZ(d)`, computed without a full matrix product.
    #[inline(always)]
    pub fn mul_trans_z(&self, d: f64) -> Se3 {
        Se3 {
            r: self.r,
            p: self.p + self.r.column(2) * d,
        }
    }

    /// The 4x4 homogeneous matrix.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.r);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.p);
        m
    }

    /// Writes the 4x4 homogeneous matrix row-major into `out` (16 values).
    #[inline]
    pub fn write_row_major(&self, out: &mut [f64]) {
        for i in 0..3 {
            out[4 * i] = self.r[(i, 0)];
            out[4 * i + 1] = self.r[(i, 1)];
            out[4 * i + 2] = self.r[(i, 2)];
            out[4 * i + 3] = self.p[i];
        }
        out[12] = 0.0;
        out[13] = 0.0;
        out[14] = 0.0;
        out[15] = 1.0;
    }

    /// Reads a row-major 4x4 homogeneous matrix; returns `None` unless it is a rigid transform
    /// (orthonormal rotation with det +1 to `tol`, bottom row `[0 0 0 1]`, finite entries).
    pub fn from_row_major(m: &[f64], tol: f64) -> Option<Se3> {
        if m.len() != 16 || m.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let r = Mat3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
        let p = Vec3::new(m[3], m[7], m[11]);
        let bottom_ok = m[12].abs() <= tol && m[13].abs() <= tol && m[14].abs() <= tol;
        let bottom_ok = bottom_ok && (m[15] - 1.0).abs() <= tol;
        let ortho = (r.transpose() * r - Mat3::identity()).abs().max() <= tol;
        if !bottom_ok || !ortho || r.determinant() <= 0.0 {
            return None;
        }
        Some(Se3 { r, p })
    }
}

/// The skew-symmetric matrix `[x]` with `[x] y = x × y`.
#[inline]
pub fn skew(x: &Vec3) -> Mat3 {
    Mat3::new(0.0, -x[2], x[1], x[2], 0.0, -x[0], -x[1], x[0], 0.0)
}

/// `R S R^T` for a symmetric `S`, the upper half computed and mirrored (45 products, not 54).
#[inline(always)]
pub fn rotate_sym(r: &Mat3, s: &Mat3) -> Mat3 {
    let mut t = Mat3::zeros();
    for j in 0..3 {
        t.set_column(j, &mat_vec(r, &s.column(j).into_owned()));
    }
    let mut out = Mat3::zeros();
    for i in 0..3 {
        for j in i..3 {
            let x = t[(i, 2)].mul_add(
                r[(j, 2)],
                t[(i, 1)].mul_add(r[(j, 1)], t[(i, 0)] * r[(j, 0)]),
            );
            out[(i, j)] = x;
            out[(j, i)] = x;
        }
    }
    out
}

/// `M [p]` (two products an entry).
#[inline(always)]
pub fn mul_skew(m: &Mat3, p: &Vec3) -> Mat3 {
    // [p] columns: (0, p2, -p1), (-p2, 0, p0), (p1, -p0, 0).
    let mut out = Mat3::zeros();
    for i in 0..3 {
        out[(i, 0)] = m[(i, 1)] * p[2] - m[(i, 2)] * p[1];
        out[(i, 1)] = m[(i, 2)] * p[0] - m[(i, 0)] * p[2];
        out[(i, 2)] = m[(i, 0)] * p[1] - m[(i, 1)] * p[0];
    }
    out
}

/// `[p] M` (two products an entry): each column is `p × m_j`.
#[inline(always)]
pub fn skew_mul(p: &Vec3, m: &Mat3) -> Mat3 {
    let mut out = Mat3::zeros();
    for j in 0..3 {
        let (x, y, z) = (m[(0, j)], m[(1, j)], m[(2, j)]);
        out[(0, j)] = p[1] * z - p[2] * y;
        out[(1, j)] = p[2] * x - p[0] * z;
        out[(2, j)] = p[0] * y - p[1] * x;
    }
    out
}

/// The rotation vector (axis times angle, rad) of a rotation matrix: the matrix logarithm of SO(3).
/// Accurate near 0 and near pi.
pub fn log_so3(r: &Mat3) -> Vec3 {
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let w = Vec3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let sin = 0.5 * w.norm();
    let angle = sin.atan2(cos);
    if angle < 1e-6 {
        // First-order: log R = vee(R - R^T)/2 (1 + angle^2/6).
        return w * (0.5 * (1.0 + angle * angle / 6.0));
    }
    if std::f64::consts::PI - angle > 1e-6 {
        return w * (angle / (2.0 * sin));
    }
    // Near pi: R = 2 a a^T - I + O(eps); take the largest diagonal for the axis.
    let b = (r + Mat3::identity()) * 0.5;
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let mut a = b.column(k).into_owned() / b[(k, k)].max(1e-300).sqrt();
    // The sign of the axis is fixed by the small antisymmetric part.
    if a.dot(&w) < 0.0 {
        a = -a;
    }
    a.normalize() * angle
}

/// A spatial motion vector (twist), linear part first: `[v; w]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Linear velocity (of the point at the frame origin), m/s.
    pub v: Vec3,
    /// Angular velocity, rad/s.
    pub w: Vec3,
}

/// A spatial force vector (wrench), linear part first: `[f; n]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Force, N.
    pub f: Vec3,
    /// Moment about the frame origin, N m.
    pub n: Vec3,
}

impl Motion {
    /// The spatial cross product `self × m` of two motions (Featherstone 2008, sec. 2.9,
    /// reordered linear first): `[w × m.v + v × m.w; w × m.w]`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
            w: self.w.cross(&m.w),
        }
    }

    /// The spatial cross product `self ×* f` of a motion and a force (Featherstone 2008, sec. 2.9,
    /// reordered linear first): `[w × f.f; w × f.n + v × f.f]`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            f: cross3(&self.w, &f.f),
            n: cross_add(&self.v, &f.f, &cross3(&self.w, &f.n)),
        }
    }

    /// The power (scalar product) of this motion with a force: `v · f + w · n`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.v[0].mul_add(
            f.f[0],
            self.v[1].mul_add(f.f[1], self.v[2].mul_add(f.f[2], dot3(&self.w, &f.n))),
        )
    }

    /// The 6x6 matrix of `m -> self × m` (`crm`), linear-first blocks `[[w], [v]; 0, [w]]`.
    pub fn cross_motion_matrix(&self) -> Mat6 {
        let mut x = Mat6::zeros();
        let sw = skew(&self.w);
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&sw);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&self.v));
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&sw);
        x
    }

    /// The 6x6 matrix of `f -> self ×* f` (`crf = -crm^T`), linear-first blocks `[[w], 0; [v], [w]]`.
    pub fn cross_force_matrix(&self) -> Mat6 {
        let mut x = Mat6::zeros();
        let sw = skew(&self.w);
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&sw);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&self.v));
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&sw);
        x
    }
}

impl Force {
    /// The 6x6 matrix of `m -> m ×* self` (Echeandia and Wensing 2021, the operator written with a
    /// bar: `f ×̄ m = m ×* f`), linear-first blocks `[0, -[f]; -[f], -[n]]`. It is skew-symmetric.
    pub fn cross_bar_matrix(&self) -> Mat6 {
        let mut x = Mat6::zeros();
        let sf = -skew(&self.f);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&sf);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&sf);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-skew(&self.n)));
        x
    }
}

/// What motions and forces share: two 3-vector parts (`$a` linear, `$b` angular), built from them,
/// from 6 values or a 6-vector and written back, and the operators of a vector space.
macro_rules! spatial_vector {
    ($t:ident, $a:ident, $b:ident, $what:literal) => {
        impl $t {
            #[doc = concat!("From the parts `", stringify!($a), "` and `", stringify!($b), "` (see the fields).")]
            #[inline]
            pub fn new($a: Vec3, $b: Vec3) -> Self {
                $t { $a, $b }
            }

            #[doc = concat!("The zero ", $what, ".")]
            #[inline]
            pub fn zero() -> Self {
                $t::default()
            }

            #[doc = concat!("Reads `[", stringify!($a), "; ", stringify!($b), "]` from 6 values.")]
            #[inline]
            pub fn from_slice(x: &[f64]) -> Self {
                $t {
                    $a: Vec3::new(x[0], x[1], x[2]),
                    $b: Vec3::new(x[3], x[4], x[5]),
                }
            }

            #[doc = concat!("Writes `[", stringify!($a), "; ", stringify!($b), "]` into `out` (6 values).")]
            #[inline]
            pub fn write(&self, out: &mut [f64]) {
                out[..3].copy_from_slice(self.$a.as_slice());
                out[3..6].copy_from_slice(self.$b.as_slice());
            }

            #[doc = concat!("`[", stringify!($a), "; ", stringify!($b), "]` as a 6-vector.")]
            #[inline]
            pub fn to_vec6(&self) -> Vec6 {
                let (a, b) = (&self.$a, &self.$b);
                Vec6::new(a[0], a[1], a[2], b[0], b[1], b[2])
            }

            #[doc = concat!("From a 6-vector `[", stringify!($a), "; ", stringify!($b), "]`.")]
            #[inline]
            pub fn from_vec6(x: &Vec6) -> Self {
                $t::from_slice(x.as_slice())
            }
        }

        impl Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, o: $t) -> $t {
                $t {
                    $a: self.$a + o.$a,
                    $b: self.$b + o.$b,
                }
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline]
            fn sub(self, o: $t) -> $t {
                $t {
                    $a: self.$a - o.$a,
                    $b: self.$b - o.$b,
                }
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline]
            fn neg(self) -> $t {
                $t {
                    $a: -self.$a,
                    $b: -self.$b,
                }
            }
        }
        impl Mul<f64> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, s: f64) -> $t {
                $t {
                    $a: self.$a * s,
                    $b: self.$b * s,
                }
            }
        }
        impl AddAssign for $t {
            #[inline]
            fn add_assign(&mut self, o: $t) {
                self.$a += o.$a;
                self.$b += o.$b;
            }
        }
        impl SubAssign for $t {
            #[inline]
            fn sub_assign(&mut self, o: $t) {
                self.$a -= o.$a;
                self.$b -= o.$b;
            }
        }
    };
}
spatial_vector!(Motion, v, w, "twist");
spatial_vector!(Force, f, n, "wrench");

impl Se3 {
    /// A motion given in B coordinates, expressed in A (`self = T_A_B`): `w_A = R w`,
    /// `v_A = R v + p × w_A` (Featherstone 2008, sec. 2.8, the Plücker transform `X_A_B`).
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.r * m.w;
        Motion {
            v: self.r * m.v + self.p.cross(&w),
            w,
        }
    }

    /// A motion given in A coordinates, expressed in B: `w_B = R^T w`, `v_B = R^T (v - p × w)`.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            v: mat_tr_vec(&self.r, &cross_add(&m.w, &self.p, &m.v)),
            w: mat_tr_vec(&self.r, &m.w),
        }
    }

    /// A force given in B coordinates, expressed in A: `f_A = R f`, `n_A = R n + p × f_A`
    /// (Featherstone 2008, sec. 2.8, `X*_A_B`).
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let fa = mat_vec(&self.r, &f.f);
        Force {
            f: fa,
            n: cross_add(&self.p, &fa, &mat_vec(&self.r, &f.n)),
        }
    }

    /// A force given in A coordinates, expressed in B: `f_B = R^T f`, `n_B = R^T (n - p × f)`.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force {
            f: self.r.tr_mul(&f.f),
            n: self.r.tr_mul(&(f.n - self.p.cross(&f.f))),
        }
    }

    /// A rigid-body inertia given in B coordinates, expressed in A (Featherstone 2008, sec. 2.13):
    /// with `h' = R h`, `h_A = h' + m p` and `Ibar_A = R Ibar R^T - [h'][p] - [p][h'] - m [p]^2`,
    /// evaluated as `R Ibar R^T - p h'^T - h' p^T - m p p^T + (2 h'·p + m p·p) 1` (from
    /// `[a][b] = b a^T - (a·b) 1`), the symmetric half only.
    #[inline(always)]
    pub fn act_inertia(&self, i: &RigidInertia) -> RigidInertia {
        let hr = mat_vec(&self.r, &i.h);
        let (p, m) = (&self.p, i.mass);
        let mut ibar = rotate_sym(&self.r, &i.ibar);
        let diag = m.mul_add(dot3(p, p), 2.0 * dot3(&hr, p));
        let mp = p * m;
        for r in 0..3 {
            for c in r..3 {
                let y = hr[r].mul_add(p[c], mp[r] * p[c]);
                let mut x = (-p[r]).mul_add(hr[c], ibar[(r, c)]) - y;
                if r == c {
                    x += diag;
                }
                ibar[(r, c)] = x;
                ibar[(c, r)] = x;
            }
        }
        RigidInertia {
            mass: m,
            h: hr + mp,
            ibar,
        }
    }

    /// An articulated-body inertia given in B coordinates, expressed in A: the congruence
    /// `X_B_A^T I X_B_A` in 3x3 blocks (the symmetric ones computed by halves):
    /// with `A' = R A R^T`, `B' = R B R^T`, `C' = R C R^T`, `W = A'[p]` and `K = [p] B'`,
    /// `A_A = A'`, `B_A = B' - W`, `C_A = C' + K + K^T - [p] W`.
    #[inline(always)]
    pub fn act_articulated(&self, i: &ArticulatedInertia) -> ArticulatedInertia {
        let r = &self.r;
        let a = rotate_sym(r, &i.a);
        let b = r * i.b * r.transpose();
        let c = rotate_sym(r, &i.c);
        let p = &self.p;
        let w = mul_skew(&a, p);
        let k = skew_mul(p, &b);
        let pw = skew_mul(p, &w);
        let mut c_out = c;
        for row in 0..3 {
            for col in row..3 {
                let x = c[(row, col)] + k[(row, col)] + k[(col, row)] - pw[(row, col)];
                c_out[(row, col)] = x;
                c_out[(col, row)] = x;
            }
        }
        ArticulatedInertia {
            a,
            b: b - w,
            c: c_out,
        }
    }

    /// A motion-to-force matrix given in B coordinates, expressed in A: the congruence
    /// `X_B_A^T S X_B_A` (Featherstone 2008, sec. 2.13, for any such matrix, not only rigid inertias).
    pub fn act_spatial_matrix(&self, s: &SpatialMatrix) -> SpatialMatrix {
        let r = &self.r;
        let rot = |k: usize, l: usize| -> Mat3 {
            let blk: Mat3 = s.0.fixed_view::<3, 3>(k, l).into_owned();
            r * blk * r.transpose()
        };
        // Rotate each 3x3 block into A axes.
        let (a, b, e, c) = (rot(0, 0), rot(0, 3), rot(3, 0), rot(3, 3));
        // Shift the reference point by p: [[a, b - a[p]], [[p] a + e, c + [p] b - e [p] - [p] a [p]]].
        let sp = skew(&self.p);
        let mut out = Mat6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(b - a * sp));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(sp * a + e));
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(c + sp * b - e * sp - sp * a * sp));
        SpatialMatrix(out)
    }
}

/// A rigid-body spatial inertia about a frame origin (Featherstone 2008, sec. 2.13), stored as mass
/// `m`, first moment `h = m c` and rotational inertia about the origin `Ibar = I_c - m [c]^2`.
/// It maps a twist `[v; w]` to the momentum `[m v - h × w; Ibar w + h × v]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RigidInertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment of mass `m c` about the origin, kg m.
    pub h: Vec3,
    /// Rotational inertia about the origin, kg m^2.
    pub ibar: Mat3,
}

impl RigidInertia {
    /// From mass `m` (kg), centre of mass `c` (m) and the inertia `I_c` about the centre of mass.
    #[inline]
    pub fn new(mass: f64, com: &Vec3, inertia_com: &Mat3) -> Self {
        let sc = skew(com);
        RigidInertia {
            mass,
            h: com * mass,
            ibar: inertia_com - sc * sc * mass,
        }
    }

    /// The zero inertia.
    #[inline]
    pub fn zero() -> Self {
        RigidInertia::default()
    }

    /// The momentum `I m = [m v - h × w; Ibar w + h × v]`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            f: cross_add(&m.w, &self.h, &(m.v * self.mass)),
            n: cross_add(&self.h, &m.v, &mat_vec(&self.ibar, &m.w)),
        }
    }

    /// The centre of mass `h / m`, m (the origin for zero mass).
    #[inline]
    pub fn com(&self) -> Vec3 {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vec3::zeros()
        }
    }

    /// The 6x6 matrix, linear-first blocks `[m 1, -[h]; [h], Ibar]`.
    pub fn to_matrix(&self) -> Mat6 {
        let mut x = Mat6::zeros();
        let sh = skew(&self.h);
        x.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Mat3::identity() * self.mass));
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-sh));
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&sh);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.ibar);
        x
    }
}

impl Add for RigidInertia {
    type Output = RigidInertia;
    #[inline]
    fn add(self, o: RigidInertia) -> RigidInertia {
        RigidInertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            ibar: self.ibar + o.ibar,
        }
    }
}

impl AddAssign for RigidInertia {
    #[inline]
    fn add_assign(&mut self, o: RigidInertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.ibar += o.ibar;
    }
}

/// An articulated-body inertia (Featherstone 2008, sec. 7.2): a symmetric positive semi-definite
/// map from motions to forces, in linear-first 3x3 blocks `[[a, b], [b^T, c]]` (`a`, `c`
/// symmetric), so `I [v; w] = [a v + b w; b^T v + c w]`. A rigid-body inertia is the case
/// `a = m 1`, `b = -[h]`, `c = Ibar`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArticulatedInertia {
    /// Linear-linear block (symmetric), kg.
    pub a: Mat3,
    /// Linear-angular block, kg m.
    pub b: Mat3,
    /// Angular-angular block (symmetric), kg m^2.
    pub c: Mat3,
}

impl ArticulatedInertia {
    /// The articulated inertia of a lone rigid body.
    #[inline]
    pub fn from_rigid(i: &RigidInertia) -> Self {
        ArticulatedInertia {
            a: Mat3::from_diagonal_element(i.mass),
            b: -skew(&i.h),
            c: i.ibar,
        }
    }

    /// `I m`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            f: self.a * m.v + self.b * m.w,
            n: self.b.tr_mul(&m.v) + self.c * m.w,
        }
    }

    /// `self - u u^T / d` for `u = [u1; u2]` (the rank-one update of the ABA).
    #[inline]
    pub fn sub_outer(&self, u: &Force, d: f64) -> ArticulatedInertia {
        let (u1, u2) = (u.f / d, u.n);
        let mut out = *self;
        for r in 0..3 {
            for c in 0..3 {
                out.b[(r, c)] -= u1[r] * u2[c];
            }
            for c in r..3 {
                let x = self.a[(r, c)] - u1[r] * u.f[c];
                out.a[(r, c)] = x;
                out.a[(c, r)] = x;
                let y = self.c[(r, c)] - u2[r] * u2[c] / d;
                out.c[(r, c)] = y;
                out.c[(c, r)] = y;
            }
        }
        out
    }

    /// The 6x6 matrix, linear-first blocks.
    pub fn to_matrix(&self) -> Mat6 {
        let mut x = Mat6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.a);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&self.b);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&self.b.transpose());
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.c);
        x
    }
}

impl AddAssign for ArticulatedInertia {
    #[inline]
    fn add_assign(&mut self, o: ArticulatedInertia) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
    }
}

/// A general linear map from motions to forces, 6x6 in linear-first blocks: an articulated-body
/// inertia (Featherstone 2008, sec. 7.2) or a Coriolis factor `B(I, v)` (Echeandia and Wensing 2021).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialMatrix(pub Mat6);

impl Default for SpatialMatrix {
    fn default() -> Self {
        SpatialMatrix(Mat6::zeros())
    }
}

impl SpatialMatrix {
    /// The zero map.
    #[inline]
    pub fn zero() -> Self {
        Self::default()
    }

    /// The matrix of a rigid-body inertia.
    #[inline]
    pub fn from_inertia(i: &RigidInertia) -> Self {
        SpatialMatrix(i.to_matrix())
    }

    /// `S m`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force::from_vec6(&(self.0 * m.to_vec6()))
    }

    /// `S^T m` (the transpose applied to a motion, read as a force: `m' · (S^T m) = m · (S m')`).
    #[inline]
    pub fn tr_mul_motion(&self, m: &Motion) -> Force {
        Force::from_vec6(&self.0.tr_mul(&m.to_vec6()))
    }

    /// `self - u u^T / d`: the rank-one update of the articulated-body algorithm (Featherstone 2008,
    /// Table 7.1, `I^a = I^A - U D^-1 U^T`).
    #[inline]
    pub fn sub_outer(&self, u: &Force, d: f64) -> SpatialMatrix {
        let x = u.to_vec6();
        SpatialMatrix(self.0 - x * x.transpose() / d)
    }

    /// The Coriolis factor of one body with inertia `i` moving with twist `v`, all in one frame
    /// (Echeandia and Wensing 2021): `B = 1/2 (v×* I - I v× + (I v)×̄)`. It satisfies
    /// `B v = v ×* I v` and `B + B^T = d/dt I = v×* I - I v×`.
    pub fn coriolis_factor(i: &RigidInertia, v: &Motion) -> SpatialMatrix {
        let im = i.to_matrix();
        let x = v.cross_force_matrix() * im - im * v.cross_motion_matrix()
            + i.mul_motion(v).cross_bar_matrix();
        SpatialMatrix(x * 0.5)
    }
}

impl Add for SpatialMatrix {
    type Output = SpatialMatrix;
    #[inline]
    fn add(self, o: SpatialMatrix) -> SpatialMatrix {
        SpatialMatrix(self.0 + o.0)
    }
}

impl AddAssign for SpatialMatrix {
    #[inline]
    fn add_assign(&mut self, o: SpatialMatrix) {
        self.0 += o.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mul_rot_z_matches_product() {
        let t = Se3::rot_x(0.3).mul(&Se3::trans(1.0, 2.0, 3.0));
        let a = t.mul_rot_z(0.7);
        let b = t.mul(&Se3::rot_z(0.7));
        assert!((a.r - b.r).abs().max() < 1e-15);
        assert!((a.p - b.p).abs().max() < 1e-15);
        let c = t.mul_trans_z(0.4);
        let d = t.mul(&Se3::trans(0.0, 0.0, 0.4));
        assert!((c.p - d.p).abs().max() < 1e-15);
    }

    fn sample_inertia() -> RigidInertia {
        let ic = Mat3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.2);
        RigidInertia::new(2.5, &Vec3::new(0.1, -0.2, 0.3), &ic)
    }

    fn sample_transform() -> Se3 {
        Se3::rot_x(0.7)
            .mul(&Se3::rot_z(-1.3))
            .mul(&Se3::trans(0.4, -0.5, 0.9))
    }

    #[test]
    fn act_inertia_matches_6x6_congruence() {
        let (i, x) = (sample_inertia(), sample_transform());
        let fast = x.act_inertia(&i).to_matrix();
        let full = x.act_spatial_matrix(&SpatialMatrix::from_inertia(&i)).0;
        assert!((fast - full).abs().max() < 1e-14, "{fast} vs {full}");
    }

    #[test]
    fn articulated_blocks_match_6x6_algebra() {
        let (i, x) = (sample_inertia(), sample_transform());
        let mut ai = ArticulatedInertia::from_rigid(&i);
        assert!((ai.to_matrix() - i.to_matrix()).abs().max() < 1e-15);
        // A general symmetric articulated inertia: a rigid one minus a rank-one update.
        let u = Force::new(Vec3::new(0.3, -0.1, 0.2), Vec3::new(0.05, 0.2, -0.4));
        ai = ai.sub_outer(&u, 7.0);
        let uv = u.to_vec6();
        let six = i.to_matrix() - uv * uv.transpose() / 7.0;
        assert!((ai.to_matrix() - six).abs().max() < 1e-15);
        let moved = x.act_articulated(&ai).to_matrix();
        let full = x.act_spatial_matrix(&SpatialMatrix(six)).0;
        assert!((moved - full).abs().max() < 1e-14, "{moved} vs {full}");
        let m = Motion::new(Vec3::new(0.1, 0.2, -0.3), Vec3::new(-0.5, 0.4, 0.6));
        let f = ai.mul_motion(&m).to_vec6();
        assert!((f - six * m.to_vec6()).abs().max() < 1e-15);
    }

    #[test]
    fn inverse_roundtrip() {
        let t = Se3::rot_x(0.3)
            .mul(&Se3::rot_z(-1.1))
            .mul(&Se3::trans(1.0, -2.0, 0.5));
        let i = t.mul(&t.inverse());
        assert!((i.r - Mat3::identity()).abs().max() < 1e-15);
        assert!(i.p.norm() < 1e-15);
    }

    #[test]
    fn log_so3_angles() {
        for &angle in &[0.0, 1e-9, 1e-4, 0.5, 2.0, 3.0, std::f64::consts::PI - 1e-9] {
            let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
            let r =
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
            let w = log_so3(r.matrix());
            assert!((w - axis * angle).norm() < 1e-7, "angle {angle}: {w:?}");
        }
    }
}
