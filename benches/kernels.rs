//! Every batched kernel of issue 3 against the reference path (its f32 instance in a plain
//! loop), every backend this CPU runs (forced), the dispatched handle (deterministic, and in
//! fast mode where the kernel differs), glam 0.34's AoS types in a plain loop where glam has
//! the operation, and ultraviolet's `…x8` wide types where it has one, at
//! N ∈ {64, 1024, 4096, 65536}, in elements per second. A plain copy of the kernel's own
//! traffic (input plus output bytes per element) is measured beside each as its memory floor
//! (`copy-floor`). Inputs are fresh random rows at every size (random rotations for the
//! matrix → quaternion and matrix → Euler groups, so that branchy baselines see every trace
//! sign in no learnable pattern); each variant of a group reads the same rows.
//!
//! Groups are named after the kernel (`quat_mul`, `rotate_vec3`, `euler_to_quat_XYZ`, …) and
//! ids are `<group>/<variant>/<N>`; variants are the backend names (`scalar`, `sse2`,
//! `avx2`, `avx512`), `dispatched`, `dispatched-fast`, `reference`, `glam`,
//! `ultraviolet-x8` and `copy-floor`. One more group, `owned_lengths/<kernel>/<N>`, runs
//! four many-stream kernels dispatched on owned batches of 1 000 to 2 048 elements, where
//! the owned containers' layout matters (see its doc comment).
//!
//! ```text
//! cargo bench --bench kernels --no-run                      # build only
//! cargo bench --bench kernels -- quat_mul/                  # one group, default timings
//! # the short mode, N = 4096 only, pinned to one core (roughly 400 benchmarks, 15-25 minutes):
//! taskset -c 1 cargo bench --bench kernels -- --warm-up-time 0.3 --measurement-time 1 '/4096'
//! python3 benches/table.py                                  # the markdown table of the results
//! ```
//!
//! Default timings (0.3 s warm-up, 1.2 s measurement, 20 samples) are set on the `Criterion`
//! configuration, so `--warm-up-time`, `--measurement-time` and `--sample-size` override them.
//! `QUATLANES_BENCH_CPU_TIME=1` measures the bench thread's CPU time instead of wall time, as
//! in the skeleton bench.

#[macro_use]
mod common;

use common::Modes::{Deterministic, WithFast};
use common::cpu_time::CpuTime;
use common::{Rng, bench_kernel, zip2, zip3};
use core::f32::consts::{FRAC_PI_2, PI};
use criterion::measurement::Measurement;
use criterion::{BenchmarkId, Criterion, Throughput};
use glam::EulerRot;
use quatlanes::reference::{self, Quat, Vec3};
use quatlanes::{AffineBuf, EulerOrder, Kernels, Mat3Buf, Mat4Buf, QuatBuf, Vec2Buf, Vec3Buf};
use std::hint::black_box;
use ultraviolet::{Bivec3x8, Lerp, Mat3x8, Rotor3x8, Slerp};

// ---------------------------------------------------------------------------------------
// Quaternion algebra

/// Two independent batches of unit quaternions.
fn quat_pairs(r: &mut Rng, n: usize) -> Vec<([f32; 4], [f32; 4])> {
    zip2(&r.unit_quats(n), &r.unit_quats(n))
}

fn quat_mul<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(QuatBuf, QuatBuf), QuatBuf, M>(
        c,
        "quat_mul",
        Deterministic,
        (32, 16),
        quat_pairs,
        |k, (a, b), out| k.quat_mul(a, b, out),
        |s, rows| {
            s.reference(rows, |&(a, b)| a * b);
            s.glam(rows, |&(a, b)| a * b);
            s.ultraviolet(rows, |&(a, b)| a * b);
        },
    );
}

fn quat_conjugate<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<QuatBuf, QuatBuf, M>(
        c,
        "quat_conjugate",
        Deterministic,
        (16, 16),
        Rng::unit_quats,
        |k, q, out| k.quat_conjugate(q, out),
        |s, rows| {
            s.reference(rows, |q| q.conjugate());
            s.glam(rows, |q| q.conjugate());
            s.ultraviolet(rows, |q| q.reversed());
        },
    );
}

fn quat_inverse<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<QuatBuf, QuatBuf, M>(
        c,
        "quat_inverse",
        WithFast,
        (16, 16),
        Rng::scaled_quats,
        |k, q, out| k.quat_inverse(q, out),
        |s, rows| {
            s.reference(rows, |q| q.inverse());
            // glam's `Quat::inverse` is the conjugate (unit inputs only): divide by |q|².
            s.glam(rows, |q| {
                glam::Quat::from_vec4(glam::Vec4::from(q.conjugate()) / q.length_squared())
            });
        },
    );
}

fn quat_normalize<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<QuatBuf, QuatBuf, M>(
        c,
        "quat_normalize",
        WithFast,
        (16, 16),
        Rng::scaled_quats,
        |k, q, out| k.quat_normalize(q, out),
        |s, rows| {
            s.reference(rows, |q| q.normalize());
            s.glam(rows, |q| q.normalize());
            s.ultraviolet(rows, |q| q.normalized());
        },
    );
}

fn quat_dot<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(QuatBuf, QuatBuf), Vec<f32>, M>(
        c,
        "quat_dot",
        Deterministic,
        (32, 4),
        quat_pairs,
        |k, (a, b), out| k.quat_dot(a, b, out),
        |s, rows| {
            s.reference(rows, |&(a, b)| a.dot(b));
            s.glam(rows, |&(a, b)| a.dot(b));
            s.ultraviolet(rows, |&(a, b)| a.dot(b));
        },
    );
}

fn quat_length<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<QuatBuf, Vec<f32>, M>(
        c,
        "quat_length",
        Deterministic,
        (16, 4),
        Rng::scaled_quats,
        |k, q, out| k.quat_length(q, out),
        |s, rows| {
            s.reference(rows, |q| q.norm());
            s.glam(rows, |q| q.length());
            s.ultraviolet(rows, |q| q.mag());
        },
    );
}

// ---------------------------------------------------------------------------------------
// Rotating vectors

/// Unit quaternions and vectors in [−10, 10]³.
fn quat_vec3s(r: &mut Rng, n: usize) -> Vec<([f32; 4], [f32; 3])> {
    zip2(&r.unit_quats(n), &r.vec3s(n, -10.0, 10.0))
}

fn rotate_vec3<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(QuatBuf, Vec3Buf), Vec3Buf, M>(
        c,
        "rotate_vec3",
        WithFast,
        (28, 12),
        quat_vec3s,
        |k, (q, v), out| k.rotate_vec3(q, v, out),
        |s, rows| {
            s.reference(rows, |&(q, v)| q.rotate_vec3(v));
            s.glam(rows, |&(q, v)| q * v);
            s.ultraviolet(rows, |&(q, v)| q * v);
        },
    );
}

fn inverse_rotate_vec3<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(QuatBuf, Vec3Buf), Vec3Buf, M>(
        c,
        "inverse_rotate_vec3",
        WithFast,
        (28, 12),
        quat_vec3s,
        |k, (q, v), out| k.inverse_rotate_vec3(q, v, out),
        |s, rows| {
            s.reference(rows, |&(q, v)| q.inverse_rotate_vec3(v));
            s.glam(rows, |&(q, v)| q.conjugate() * v);
            s.ultraviolet(rows, |&(q, v)| q.reversed() * v);
        },
    );
}

// ---------------------------------------------------------------------------------------
// Quaternion ↔ matrix

fn quat_to_mat3<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<QuatBuf, Mat3Buf, M>(
        c,
        "quat_to_mat3",
        Deterministic,
        (16, 36),
        Rng::unit_quats,
        |k, q, out| k.quat_to_mat3(q, out),
        |s, rows| {
            s.reference(rows, |q| q.to_mat3());
            s.glam(rows, |&q| glam::Mat3::from_quat(q));
            s.ultraviolet(rows, |q| q.into_matrix());
        },
    );
}

fn quat_to_affine<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<QuatBuf, AffineBuf, M>(
        c,
        "quat_to_affine",
        Deterministic,
        (16, 48),
        Rng::unit_quats,
        |k, q, out| k.quat_to_affine(q, out),
        |s, rows| {
            s.reference(rows, |q| {
                reference::affine_from_linear_translation(q.to_mat3(), Vec3::zero())
            });
            s.glam(rows, |&q| glam::Affine3A::from_quat(q));
        },
    );
}

/// Random rotations: every trace sign and largest diagonal entry, in no learnable order.
fn mat3_to_quat<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<Mat3Buf, QuatBuf, M>(
        c,
        "mat3_to_quat",
        WithFast,
        (36, 16),
        Rng::rotations,
        |k, m, out| k.mat3_to_quat(m, out),
        |s, rows| {
            s.reference(rows, Quat::from_mat3);
            s.glam(rows, glam::Quat::from_mat3);
            s.ultraviolet(rows, |m| m.into_rotor3());
        },
    );
}

// ---------------------------------------------------------------------------------------
// Axis-angle and rotation vectors

fn axis_angle_to_quat<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(Vec3Buf, Vec<f32>), QuatBuf, M>(
        c,
        "axis_angle_to_quat",
        WithFast,
        (16, 16),
        |r, n| zip2(&r.unit_vec3s(n), &r.scalars(n, -PI, PI)),
        |k, (axis, angle), out| k.axis_angle_to_quat(axis, angle, out),
        |s, rows| {
            s.reference(rows, |&(a, t)| Quat::from_axis_angle(a, t));
            // glam and ultraviolet take the unit axis as given (the others normalise it).
            s.glam(rows, |&(a, t)| glam::Quat::from_axis_angle(a.into(), t));
            s.ultraviolet(rows, |&(a, t)| {
                Rotor3x8::from_angle_plane(t, Bivec3x8::from_normalized_axis(a))
            });
        },
    );
}

fn quat_to_axis_angle<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<QuatBuf, (Vec3Buf, Vec<f32>), M>(
        c,
        "quat_to_axis_angle",
        WithFast,
        (16, 16),
        Rng::unit_quats,
        |k, q, (axis, angle)| k.quat_to_axis_angle(q, axis, angle),
        |s, rows| {
            s.reference(rows, |q| q.to_axis_angle());
            s.glam(rows, |q| q.to_axis_angle());
            s.ultraviolet(rows, |q| q.into_angle_plane());
        },
    );
}

fn rotvec_to_quat<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<Vec3Buf, QuatBuf, M>(
        c,
        "rotvec_to_quat",
        WithFast,
        (12, 16),
        |r, n| r.vec3s(n, -1.8, 1.8),
        |k, v, out| k.rotvec_to_quat(v, out),
        |s, rows| {
            s.reference(rows, |&v| reference::rotvec_to_quat(v));
            s.glam(rows, |&v| glam::Quat::from_scaled_axis(v.into()));
        },
    );
}

fn quat_to_rotvec<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<QuatBuf, Vec3Buf, M>(
        c,
        "quat_to_rotvec",
        WithFast,
        (16, 12),
        Rng::unit_quats,
        |k, q, out| k.quat_to_rotvec(q, out),
        |s, rows| {
            s.reference(rows, |&q| reference::quat_to_rotvec(q));
            s.glam(rows, |q| q.to_scaled_axis());
        },
    );
}

// ---------------------------------------------------------------------------------------
// Euler angles

/// Representative conventions (scipy's names) with glam's identical `EulerRot`: intrinsic
/// `XYZ` = `Rx·Ry·Rz` (glam `XYZ`), extrinsic `zyx` = `Rx·Ry·Rz` with the angles of z, y, x
/// (glam `ZYXEx`), proper intrinsic `ZYZ` (glam `ZYZ`). The matrix entry points use the
/// first two. Groups are `<kernel>_<convention>`.
const EULER: [(&str, EulerRot); 3] =
    [("XYZ", EulerRot::XYZ), ("zyx", EulerRot::ZYXEx), ("ZYZ", EulerRot::ZYZ)];

/// Runs `f(group name, order, glam's order)` for each of `conventions`.
fn per_convention<M: Measurement>(
    c: &mut Criterion<M>,
    kernel: &str,
    conventions: &[(&str, EulerRot)],
    mut f: impl FnMut(&mut Criterion<M>, &str, EulerOrder, EulerRot),
) {
    for &(name, rot) in conventions {
        let order = EulerOrder::from_scipy(name).unwrap();
        f(c, &format!("{kernel}_{name}"), order, rot);
    }
}

/// Angles with the middle one inside its range (Tait–Bryan or proper).
fn euler_rows(order: EulerOrder) -> impl Fn(&mut Rng, usize) -> Vec<[f32; 3]> {
    let (lo, hi) = if order.is_proper() { (0.0, PI) } else { (-FRAC_PI_2, FRAC_PI_2) };
    move |r, n| r.euler_angles(n, lo, hi)
}

fn euler_to_quat<M: Measurement>(c: &mut Criterion<M>) {
    per_convention(c, "euler_to_quat", &EULER, |c, name, order, rot| {
        bench_kernel::<Vec3Buf, QuatBuf, M>(
            c,
            name,
            WithFast,
            (12, 16),
            euler_rows(order),
            |k, e, out| k.euler_to_quat(order, e, out),
            |s, rows| {
                s.reference(rows, |e| reference::euler_to_quat(order, [e.x, e.y, e.z]));
                s.glam(rows, |e| glam::Quat::from_euler(rot, e.x, e.y, e.z));
            },
        );
    });
}

fn quat_to_euler<M: Measurement>(c: &mut Criterion<M>) {
    per_convention(c, "quat_to_euler", &EULER, |c, name, order, rot| {
        bench_kernel::<QuatBuf, (Vec3Buf, Vec<bool>), M>(
            c,
            name,
            WithFast,
            (16, 13),
            Rng::unit_quats,
            |k, q, (e, gimbal)| k.quat_to_euler(order, q, e, gimbal),
            |s, rows| {
                s.reference(rows, |&q| reference::quat_to_euler(order, q));
                s.glam(rows, |q| q.to_euler(rot));
            },
        );
    });
}

fn euler_to_mat3<M: Measurement>(c: &mut Criterion<M>) {
    per_convention(c, "euler_to_mat3", &EULER[..2], |c, name, order, rot| {
        bench_kernel::<Vec3Buf, Mat3Buf, M>(
            c,
            name,
            WithFast,
            (12, 36),
            euler_rows(order),
            |k, e, out| k.euler_to_mat3(order, e, out),
            |s, rows| {
                s.reference(rows, |e| reference::euler_to_mat3(order, [e.x, e.y, e.z]));
                s.glam(rows, |e| glam::Mat3::from_euler(rot, e.x, e.y, e.z));
            },
        );
    });
}

fn mat3_to_euler<M: Measurement>(c: &mut Criterion<M>) {
    per_convention(c, "mat3_to_euler", &EULER[..2], |c, name, order, rot| {
        bench_kernel::<Mat3Buf, (Vec3Buf, Vec<bool>), M>(
            c,
            name,
            WithFast,
            (36, 13),
            Rng::rotations,
            |k, m, (e, gimbal)| k.mat3_to_euler(order, m, e, gimbal),
            |s, rows| {
                s.reference(rows, |m| reference::mat3_to_euler(order, m));
                s.glam(rows, |m| m.to_euler(rot));
            },
        );
    });
}

// ---------------------------------------------------------------------------------------
// Rotations about the axes, orthonormalisation, TRS

fn angles(r: &mut Rng, n: usize) -> Vec<f32> {
    r.scalars(n, -PI, PI)
}

fn rotation_x<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<Vec<f32>, Mat3Buf, M>(
        c,
        "rotation_x",
        Deterministic,
        (4, 36),
        angles,
        |k, t, out| k.rotation_x(t, out),
        |s, rows| {
            s.reference(rows, |&t| reference::rotation_x(t));
            s.glam(rows, |&t| glam::Mat3::from_rotation_x(t));
            s.ultraviolet(rows, |&t| Mat3x8::from_rotation_x(t));
        },
    );
}

fn rotation_y<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<Vec<f32>, Mat3Buf, M>(
        c,
        "rotation_y",
        Deterministic,
        (4, 36),
        angles,
        |k, t, out| k.rotation_y(t, out),
        |s, rows| {
            s.reference(rows, |&t| reference::rotation_y(t));
            s.glam(rows, |&t| glam::Mat3::from_rotation_y(t));
            s.ultraviolet(rows, |&t| Mat3x8::from_rotation_y(t));
        },
    );
}

fn rotation_z<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<Vec<f32>, Mat3Buf, M>(
        c,
        "rotation_z",
        Deterministic,
        (4, 36),
        angles,
        |k, t, out| k.rotation_z(t, out),
        |s, rows| {
            s.reference(rows, |&t| reference::rotation_z(t));
            s.glam(rows, |&t| glam::Mat3::from_rotation_z(t));
            s.ultraviolet(rows, |&t| Mat3x8::from_rotation_z(t));
        },
    );
}

fn orthonormalize<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<Mat3Buf, Mat3Buf, M>(
        c,
        "orthonormalize",
        WithFast,
        (36, 36),
        |r, n| r.near_rotations(n, 0.1),
        |k, m, out| k.orthonormalize(m, out),
        |s, rows| {
            s.reference(rows, reference::orthonormalize);
            // glam has no orthonormalisation: the same Gram–Schmidt with its vector operations.
            s.glam(rows, |m| {
                let x = m.x_axis.normalize();
                let y = (m.y_axis - x * x.dot(m.y_axis)).normalize();
                glam::Mat3::from_cols(x, y, x.cross(y))
            });
        },
    );
}

fn trs_to_affine<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(Vec3Buf, QuatBuf, Vec3Buf), AffineBuf, M>(
        c,
        "trs_to_affine",
        Deterministic,
        (40, 48),
        |r, n| zip3(&r.vec3s(n, -10.0, 10.0), &r.unit_quats(n), &r.vec3s(n, 0.5, 2.0)),
        |k, (t, r, s), out| k.trs_to_affine(t, r, s, out),
        |s, rows| {
            s.reference(rows, |&(t, r, s)| reference::trs_to_affine(t, r, s));
            s.glam(rows, |&(t, r, s)| {
                glam::Affine3A::from_scale_rotation_translation(s.into(), r, t.into())
            });
        },
    );
}

// ---------------------------------------------------------------------------------------
// Transforming points and directions. The copy floors count the entries the operation needs
// (a direction needs no translation, the 2D transforms no bottom row).

/// General 3×4 affines and points in [−10, 10]³.
fn affine_points(r: &mut Rng, n: usize) -> Vec<([f32; 12], [f32; 3])> {
    zip2(&r.entries::<12>(n), &r.vec3s(n, -10.0, 10.0))
}

/// Projective 4×4 matrices (w stays positive) and points in [−10, 10]³.
fn mat4_points(r: &mut Rng, n: usize) -> Vec<([f32; 16], [f32; 3])> {
    zip2(&r.projective(n), &r.vec3s(n, -10.0, 10.0))
}

/// General homogeneous 3×3 matrices and 2D points in [−10, 10]².
fn points_2d(r: &mut Rng, n: usize) -> Vec<([f32; 9], [f32; 2])> {
    zip2(&r.entries::<9>(n), &r.vec2s(n, -10.0, 10.0))
}

fn transform_points<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(AffineBuf, Vec3Buf), Vec3Buf, M>(
        c,
        "transform_points",
        WithFast,
        (60, 12),
        affine_points,
        |k, (m, p), out| k.transform_points(m, p, out),
        |s, rows| {
            s.reference(rows, |(m, p)| reference::transform_point3(m, *p));
            s.glam(rows, |(m, p)| m.transform_point3a(*p));
        },
    );
}

fn transform_directions<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(AffineBuf, Vec3Buf), Vec3Buf, M>(
        c,
        "transform_directions",
        WithFast,
        (48, 12),
        affine_points,
        |k, (m, d), out| k.transform_directions(m, d, out),
        |s, rows| {
            s.reference(rows, |(m, d)| reference::transform_direction3(m, *d));
            s.glam(rows, |(m, d)| m.transform_vector3a(*d));
        },
    );
}

/// The 4×4 point transform divides by w (glam's `project_point3a`, ultraviolet's
/// `transform_point3`); the reference has no divide, so it is spelled out.
fn transform_points_mat4<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(Mat4Buf, Vec3Buf), Vec3Buf, M>(
        c,
        "transform_points_mat4",
        WithFast,
        (76, 12),
        mat4_points,
        |k, (m, p), out| k.transform_points_mat4(m, p, out),
        |s, rows| {
            s.reference(rows, |(m, p)| {
                let [x, y, z, w] = m.mul_array([p.x, p.y, p.z, 1.0]);
                Vec3::new(x / w, y / w, z / w)
            });
            s.glam(rows, |(m, p)| m.project_point3a(*p));
            s.ultraviolet(rows, |(m, p)| m.transform_point3(*p));
        },
    );
}

fn transform_directions_mat4<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(Mat4Buf, Vec3Buf), Vec3Buf, M>(
        c,
        "transform_directions_mat4",
        WithFast,
        (48, 12),
        mat4_points,
        |k, (m, d), out| k.transform_directions_mat4(m, d, out),
        |s, rows| {
            s.reference(rows, |(m, d)| reference::transform_direction3(m, *d));
            s.glam(rows, |(m, d)| m.transform_vector3a(*d));
            s.ultraviolet(rows, |(m, d)| m.transform_vec3(*d));
        },
    );
}

/// No perspective divide in 2D (ultraviolet's `transform_point2` divides: left out).
fn transform_points_2d<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(Mat3Buf, Vec2Buf), Vec2Buf, M>(
        c,
        "transform_points_2d",
        WithFast,
        (32, 8),
        points_2d,
        |k, (m, p), out| k.transform_points_2d(m, p, out),
        |s, rows| {
            s.reference(rows, |(m, p)| reference::transform_point2(m, *p));
            s.glam(rows, |(m, p)| m.transform_point2(*p));
        },
    );
}

fn transform_directions_2d<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(Mat3Buf, Vec2Buf), Vec2Buf, M>(
        c,
        "transform_directions_2d",
        WithFast,
        (24, 8),
        points_2d,
        |k, (m, d), out| k.transform_directions_2d(m, d, out),
        |s, rows| {
            s.reference(rows, |(m, d)| reference::transform_direction2(m, *d));
            s.glam(rows, |(m, d)| m.transform_vector2(*d));
            s.ultraviolet(rows, |(m, d)| m.transform_vec2(*d));
        },
    );
}

// ---------------------------------------------------------------------------------------
// Interpolation of unit quaternions, one parameter t ∈ [0, 1] per element

fn interpolation_rows(r: &mut Rng, n: usize) -> Vec<([f32; 4], [f32; 4], f32)> {
    zip3(&r.unit_quats(n), &r.unit_quats(n), &r.scalars(n, 0.0, 1.0))
}

fn quat_lerp<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(QuatBuf, QuatBuf, Vec<f32>), QuatBuf, M>(
        c,
        "quat_lerp",
        WithFast,
        (36, 16),
        interpolation_rows,
        |k, (a, b, t), out| k.quat_lerp(a, b, t, out),
        |s, rows| {
            s.reference(rows, |&(a, b, t)| reference::quat_lerp(a, b, t));
            s.glam(rows, |&(a, b, t)| {
                glam::Quat::from_vec4(glam::Vec4::from(a).lerp(glam::Vec4::from(b), t))
            });
            s.ultraviolet(rows, |&(a, b, t)| a.lerp(b, t));
        },
    );
}

/// glam's `Quat::lerp` is an nlerp (shortest path, normalised); ultraviolet's has no
/// shortest-path flip.
fn quat_nlerp<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(QuatBuf, QuatBuf, Vec<f32>), QuatBuf, M>(
        c,
        "quat_nlerp",
        WithFast,
        (36, 16),
        interpolation_rows,
        |k, (a, b, t), out| k.quat_nlerp(a, b, t, out),
        |s, rows| {
            s.reference(rows, |&(a, b, t)| reference::quat_nlerp(a, b, t));
            s.glam(rows, |&(a, b, t)| a.lerp(b, t));
            s.ultraviolet(rows, |&(a, b, t)| a.lerp(b, t).normalized());
        },
    );
}

fn quat_slerp<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(QuatBuf, QuatBuf, Vec<f32>), QuatBuf, M>(
        c,
        "quat_slerp",
        WithFast,
        (36, 16),
        interpolation_rows,
        |k, (a, b, t), out| k.quat_slerp(a, b, t, out),
        |s, rows| {
            s.reference(rows, |&(a, b, t)| reference::quat_slerp(a, b, t));
            s.glam(rows, |&(a, b, t)| a.slerp(b, t));
            s.ultraviolet(rows, |&(a, b, t)| a.slerp(b, t));
        },
    );
}

/// The reference of the fast slerp is the exact slerp it approximates; glam and ultraviolet
/// have no approximate slerp (compare with their exact ones in `quat_slerp`).
fn quat_slerp_fast<M: Measurement>(c: &mut Criterion<M>) {
    bench_kernel::<(QuatBuf, QuatBuf, Vec<f32>), QuatBuf, M>(
        c,
        "quat_slerp_fast",
        WithFast,
        (36, 16),
        interpolation_rows,
        |k, (a, b, t), out| k.quat_slerp_fast(a, b, t, out),
        |s, rows| s.reference(rows, |&(a, b, t)| reference::quat_slerp(a, b, t)),
    );
}

// ---------------------------------------------------------------------------------------
// Owned batches at lengths near the bench sizes

/// The dispatched handle on owned batches of 1 000, 1 024, 2 032 and 2 048 elements, for the
/// kernels with the most streams: 1 000 and 2 032 are 63 lines modulo 64 per component, the
/// lengths where one line of stagger alone would start every component at the same address
/// modulo 4 KiB (see `QuatBuf`'s layout), beside the next multiples of 16 lines.
fn owned_lengths<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("owned_lengths");
    let k = Kernels::new();
    let mut r = Rng(0x0a11_05ed);
    for n in [1000, 1024, 2032, 2048] {
        g.throughput(Throughput::Elements(n as u64));
        let (t, q, s) = (r.vec3s(n, -10.0, 10.0), r.unit_quats(n), r.vec3s(n, 0.5, 2.0));
        let (t, q, q2, s) = (
            Vec3Buf::from_rows(&t),
            QuatBuf::from_rows(&q),
            QuatBuf::from_rows(&r.unit_quats(n)),
            Vec3Buf::from_rows(&s),
        );
        let m4 = Mat4Buf::from_rows(&r.entries::<16>(n));
        let p = Vec3Buf::from_rows(&r.vec3s(n, -10.0, 10.0));
        let (mut affine, mut mat3) = (AffineBuf::zeros(n), Mat3Buf::zeros(n));
        let (mut points, mut quats) = (Vec3Buf::zeros(n), QuatBuf::zeros(n));
        g.bench_function(BenchmarkId::new("trs_to_affine", n), |b| {
            b.iter(|| k.trs_to_affine(black_box(t.view()), q.view(), s.view(), affine.view_mut()))
        });
        g.bench_function(BenchmarkId::new("transform_points_mat4", n), |b| {
            b.iter(|| k.transform_points_mat4(black_box(m4.view()), p.view(), points.view_mut()))
        });
        g.bench_function(BenchmarkId::new("quat_to_mat3", n), |b| {
            b.iter(|| k.quat_to_mat3(black_box(q.view()), mat3.view_mut()))
        });
        g.bench_function(BenchmarkId::new("quat_mul", n), |b| {
            b.iter(|| k.quat_mul(black_box(q.view()), q2.view(), quats.view_mut()))
        });
    }
    g.finish();
}

wall_or_cpu_time_main!(
    common::config;
    quat_mul, quat_conjugate, quat_inverse, quat_normalize, quat_dot, quat_length, rotate_vec3,
    inverse_rotate_vec3, quat_to_mat3, quat_to_affine, mat3_to_quat, axis_angle_to_quat,
    quat_to_axis_angle, rotvec_to_quat, quat_to_rotvec, euler_to_quat, quat_to_euler,
    euler_to_mat3, mat3_to_euler, rotation_x, rotation_y, rotation_z, orthonormalize,
    trs_to_affine, transform_points, transform_directions, transform_points_mat4,
    transform_directions_mat4, transform_points_2d, transform_directions_2d, quat_lerp,
    quat_nlerp, quat_slerp, quat_slerp_fast, owned_lengths,
);
