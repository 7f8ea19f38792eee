//! Every batched kernel behind one uniform signature, for the tests that run all of them the
//! same way (the cross-architecture determinism digest) and for the fuzzer, which includes
//! this file. An entry takes its input component streams and writes its output streams.

use quatlanes::{
    Affines, AffinesMut, Error, EulerOrder, Kernels, Mat3s, Mat3sMut, Mat4s, Quats, QuatsMut,
    Vec2s, Vec2sMut, Vec3s, Vec3sMut,
};

/// A kernel call over input streams and output streams.
pub type Run = fn(Kernels, &[&[f32]], &mut [Vec<f32>]) -> Result<(), Error>;

/// One kernel: its name, how many `f32` input and output streams it takes, and the call.
pub struct Entry {
    pub name: &'static str,
    pub inputs: usize,
    pub outputs: usize,
    pub run: Run,
}

macro_rules! view {
    (quat, $s:expr, $at:expr) => {
        Quats::new($s[$at], $s[$at + 1], $s[$at + 2], $s[$at + 3])?
    };
    (vec3, $s:expr, $at:expr) => {
        Vec3s::new($s[$at], $s[$at + 1], $s[$at + 2])?
    };
    (vec2, $s:expr, $at:expr) => {
        Vec2s::new($s[$at], $s[$at + 1])?
    };
    (mat3, $s:expr, $at:expr) => {
        Mat3s::new(
            $s[$at],
            $s[$at + 1],
            $s[$at + 2],
            $s[$at + 3],
            $s[$at + 4],
            $s[$at + 5],
            $s[$at + 6],
            $s[$at + 7],
            $s[$at + 8],
        )?
    };
    (affine, $s:expr, $at:expr) => {
        Affines::new(
            $s[$at],
            $s[$at + 1],
            $s[$at + 2],
            $s[$at + 3],
            $s[$at + 4],
            $s[$at + 5],
            $s[$at + 6],
            $s[$at + 7],
            $s[$at + 8],
            $s[$at + 9],
            $s[$at + 10],
            $s[$at + 11],
        )?
    };
    (mat4, $s:expr, $at:expr) => {
        Mat4s::new(
            $s[$at],
            $s[$at + 1],
            $s[$at + 2],
            $s[$at + 3],
            $s[$at + 4],
            $s[$at + 5],
            $s[$at + 6],
            $s[$at + 7],
            $s[$at + 8],
            $s[$at + 9],
            $s[$at + 10],
            $s[$at + 11],
            $s[$at + 12],
            $s[$at + 13],
            $s[$at + 14],
            $s[$at + 15],
        )?
    };
}

macro_rules! out {
    (quat, $o:expr) => {{
        let [x, y, z, w, ..] = $o else { unreachable!() };
        QuatsMut::new(x, y, z, w)?
    }};
    (vec3, $o:expr) => {{
        let [x, y, z, ..] = $o else { unreachable!() };
        Vec3sMut::new(x, y, z)?
    }};
    (vec2, $o:expr) => {{
        let [x, y, ..] = $o else { unreachable!() };
        Vec2sMut::new(x, y)?
    }};
    (mat3, $o:expr) => {{
        let [a, b, c, d, e, f, g, h, i, ..] = $o else { unreachable!() };
        Mat3sMut::new(a, b, c, d, e, f, g, h, i)?
    }};
    (affine, $o:expr) => {{
        let [a, b, c, d, e, f, g, h, i, j, k, l, ..] = $o else { unreachable!() };
        AffinesMut::new(a, b, c, d, e, f, g, h, i, j, k, l)?
    }};
}

/// Output vectors as the mutable slices the views take.
fn slices(o: &mut [Vec<f32>]) -> Vec<&mut [f32]> {
    o.iter_mut().map(|v| v.as_mut_slice()).collect()
}

macro_rules! entry {
    ($name:literal, $i:expr, $o:expr, |$k:ident, $s:ident, $out:ident| $body:expr) => {
        Entry {
            name: $name,
            inputs: $i,
            outputs: $o,
            run: |$k: Kernels, $s: &[&[f32]], o: &mut [Vec<f32>]| {
                let mut $out = slices(o);
                let $out = &mut $out[..];
                $body
            },
        }
    };
}

/// Every kernel except the Euler ones (see [`euler_entries`]).
pub fn entries() -> Vec<Entry> {
    vec![
        entry!("quat_mul", 8, 4, |k, s, o| k.quat_mul(
            view!(quat, s, 0),
            view!(quat, s, 4),
            out!(quat, o)
        )),
        entry!("quat_conjugate", 4, 4, |k, s, o| k
            .quat_conjugate(view!(quat, s, 0), out!(quat, o))),
        entry!("quat_inverse", 4, 4, |k, s, o| k.quat_inverse(view!(quat, s, 0), out!(quat, o))),
        entry!("quat_normalize", 4, 4, |k, s, o| k
            .quat_normalize(view!(quat, s, 0), out!(quat, o))),
        entry!("quat_dot", 8, 1, |k, s, o| k.quat_dot(view!(quat, s, 0), view!(quat, s, 4), o[0])),
        entry!("quat_length", 4, 1, |k, s, o| k.quat_length(view!(quat, s, 0), o[0])),
        entry!("quat_to_mat3", 4, 9, |k, s, o| k.quat_to_mat3(view!(quat, s, 0), out!(mat3, o))),
        entry!("quat_to_affine", 4, 12, |k, s, o| k
            .quat_to_affine(view!(quat, s, 0), out!(affine, o))),
        entry!("mat3_to_quat", 9, 4, |k, s, o| k.mat3_to_quat(view!(mat3, s, 0), out!(quat, o))),
        entry!("rotate_vec3", 7, 3, |k, s, o| k.rotate_vec3(
            view!(quat, s, 0),
            view!(vec3, s, 4),
            out!(vec3, o)
        )),
        entry!("inverse_rotate_vec3", 7, 3, |k, s, o| {
            k.inverse_rotate_vec3(view!(quat, s, 0), view!(vec3, s, 4), out!(vec3, o))
        }),
        entry!("axis_angle_to_quat", 4, 4, |k, s, o| {
            k.axis_angle_to_quat(view!(vec3, s, 0), s[3], out!(quat, o))
        }),
        entry!("quat_to_axis_angle", 4, 4, |k, s, o| {
            let [x, y, z, a, ..] = o else { unreachable!() };
            k.quat_to_axis_angle(view!(quat, s, 0), Vec3sMut::new(x, y, z)?, a)
        }),
        entry!("rotvec_to_quat", 3, 4, |k, s, o| k
            .rotvec_to_quat(view!(vec3, s, 0), out!(quat, o))),
        entry!("quat_to_rotvec", 4, 3, |k, s, o| k
            .quat_to_rotvec(view!(quat, s, 0), out!(vec3, o))),
        entry!("rotation_x", 1, 9, |k, s, o| k.rotation_x(s[0], out!(mat3, o))),
        entry!("rotation_y", 1, 9, |k, s, o| k.rotation_y(s[0], out!(mat3, o))),
        entry!("rotation_z", 1, 9, |k, s, o| k.rotation_z(s[0], out!(mat3, o))),
        entry!("orthonormalize", 9, 9, |k, s, o| k
            .orthonormalize(view!(mat3, s, 0), out!(mat3, o))),
        entry!("trs_to_affine", 10, 12, |k, s, o| {
            k.trs_to_affine(
                view!(vec3, s, 0),
                view!(quat, s, 3),
                view!(vec3, s, 7),
                out!(affine, o),
            )
        }),
        entry!("transform_points", 15, 3, |k, s, o| {
            k.transform_points(view!(affine, s, 0), view!(vec3, s, 12), out!(vec3, o))
        }),
        entry!("transform_directions", 15, 3, |k, s, o| {
            k.transform_directions(view!(affine, s, 0), view!(vec3, s, 12), out!(vec3, o))
        }),
        entry!("transform_points_mat4", 19, 3, |k, s, o| {
            k.transform_points_mat4(view!(mat4, s, 0), view!(vec3, s, 16), out!(vec3, o))
        }),
        entry!("transform_directions_mat4", 19, 3, |k, s, o| {
            k.transform_directions_mat4(view!(mat4, s, 0), view!(vec3, s, 16), out!(vec3, o))
        }),
        entry!("transform_points_2d", 11, 2, |k, s, o| {
            k.transform_points_2d(view!(mat3, s, 0), view!(vec2, s, 9), out!(vec2, o))
        }),
        entry!("transform_directions_2d", 11, 2, |k, s, o| {
            k.transform_directions_2d(view!(mat3, s, 0), view!(vec2, s, 9), out!(vec2, o))
        }),
        entry!("quat_lerp", 9, 4, |k, s, o| k.quat_lerp(
            view!(quat, s, 0),
            view!(quat, s, 4),
            s[8],
            out!(quat, o)
        )),
        entry!("quat_nlerp", 9, 4, |k, s, o| k.quat_nlerp(
            view!(quat, s, 0),
            view!(quat, s, 4),
            s[8],
            out!(quat, o)
        )),
        entry!("quat_slerp", 9, 4, |k, s, o| k.quat_slerp(
            view!(quat, s, 0),
            view!(quat, s, 4),
            s[8],
            out!(quat, o)
        )),
        entry!("quat_slerp_fast", 9, 4, |k, s, o| {
            k.quat_slerp_fast(view!(quat, s, 0), view!(quat, s, 4), s[8], out!(quat, o))
        }),
        entry!("sin_cos", 1, 2, |k, s, o| {
            let [a, b, ..] = o else { unreachable!() };
            k.sin_cos(s[0], a, b)
        }),
        entry!("atan2", 2, 1, |k, s, o| k.atan2(s[0], s[1], o[0])),
        entry!("asin", 1, 1, |k, s, o| k.asin(s[0], o[0])),
        entry!("acos", 1, 1, |k, s, o| k.acos(s[0], o[0])),
    ]
}

/// The four Euler kernels for one convention; the gimbal flags come out as 0.0 / 1.0 in the
/// last output stream of the extracting kernels.
pub fn euler_run(
    which: usize,
    order: EulerOrder,
    k: Kernels,
    s: &[&[f32]],
    o: &mut [Vec<f32>],
) -> Result<(), Error> {
    let n = s.first().map_or(0, |x| x.len());
    let mut flags = vec![false; n];
    let mut out = slices(o);
    let out = &mut out[..];
    match which {
        0 => k.euler_to_quat(order, view!(vec3, s, 0), out!(quat, out))?,
        1 => k.euler_to_mat3(order, view!(vec3, s, 0), out!(mat3, out))?,
        2 => k.quat_to_euler(order, view!(quat, s, 0), out!(vec3, out), &mut flags)?,
        _ => k.mat3_to_euler(order, view!(mat3, s, 0), out!(vec3, out), &mut flags)?,
    }
    if which >= 2
        && let Some(last) = o.last_mut()
    {
        for (d, f) in last.iter_mut().zip(&flags) {
            *d = if *f { 1.0 } else { 0.0 };
        }
    }
    Ok(())
}

/// `(name, inputs, outputs)` of the four Euler kernels, indexed as [`euler_run`]'s `which`.
pub const EULER_KERNELS: [(&str, usize, usize); 4] = [
    ("euler_to_quat", 3, 4),
    ("euler_to_mat3", 3, 9),
    ("quat_to_euler", 4, 4),
    ("mat3_to_euler", 9, 4),
];
