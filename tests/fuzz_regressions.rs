//! Every input the cargo-fuzz targets in `fuzz/` found failing, as a plain test: the input
//! written out, the symptom in the doc comment, the documented behaviour asserted on every
//! backend and mode. A test for a crate bug that is not fixed yet is `#[ignore]`d with the
//! reason, so that it stays visible (`cargo test --test suite fuzz_regressions:: -- --ignored`).

use crate::common;

use common::soa::{every_backend, every_backend_and_mode};
use quatlanes::reference::{self, Quat};
use quatlanes::{Error, EulerOrder, Mat3s, Mat3sMut, Quats, QuatsMut, Vec3sMut};

/// `kernels` target, accuracy check of `quat_lerp`, found 2026-12-14: `a = b`, `t = 0.43132678`
/// gives `x = −0.5699650` for the exact `−0.56996495`, one ulp of the result (5.96e-8) off.
/// That is within IEEE rounding of the reference's `a·(1 − t) + b·t` (and bit-identical to
/// it), but was more than the documented "1.5 ulp of the largest term" (4.5e-8 here): when
/// both terms have one sign the sum's own rounding is half an ulp of the larger result. The
/// documentation now states `1.5·2⁻²³·(|(1 − t)·a| + |t·b|)`, asserted here.
#[test]
fn lerp_of_equal_quaternions_within_the_documented_bound() {
    let a = [-0.569_964_95f32, 0.365_471, -0.289_051_15, 0.676_772];
    let t = 0.431_326_78f32;
    let (x, y, z, w) = (vec![a[0]], vec![a[1]], vec![a[2]], vec![a[3]]);
    let q = Quats::new(&x, &y, &z, &w).unwrap();
    for k in every_backend_and_mode() {
        let mut o: [Vec<f32>; 4] = core::array::from_fn(|_| vec![f32::NAN]);
        let [ox, oy, oz, ow] = &mut o;
        k.quat_lerp(q, q, &[t], QuatsMut::new(ox, oy, oz, ow).unwrap()).unwrap();
        let tt = f64::from(t);
        for (c, a) in a.iter().enumerate() {
            let a = f64::from(*a);
            let want = a * (1.0 - tt) + a * tt;
            let bound = 1.5 * f64::from(f32::EPSILON) * (((1.0 - tt) * a).abs() + (tt * a).abs());
            let got = f64::from(o[c][0]);
            assert!((got - want).abs() <= bound, "{k:?}: component {c}: {got:e} vs {want:e}");
        }
        if k.precision() == quatlanes::Mode::Deterministic {
            let r = reference::quat_lerp(Quat::from_xyzw(a), Quat::from_xyzw(a), t).to_xyzw();
            assert_eq!(o.each_ref().map(|c| c[0].to_bits()), r.map(f32::to_bits), "{k:?}");
        }
    }
}

/// `kernels` target, mismatched-length check, found 2026-12-14 (a harness bug, not the
/// crate's: the catalogue adapter makes the gimbal-flag slice itself). Kept as a test of the
/// documented error: a gimbal slice of the wrong length is `LengthMismatch` and nothing is
/// written, for both extractions, on every backend.
#[test]
fn euler_extraction_rejects_a_wrong_gimbal_length() {
    let one = vec![0.5f32; 12];
    let order = EulerOrder::ALL[17];
    for k in every_backend() {
        for flags_len in [11usize, 13] {
            let mut angles: [Vec<f32>; 3] = core::array::from_fn(|_| vec![f32::NAN; 12]);
            let mut flags = vec![true; flags_len];
            let [x, y, z] = &mut angles;
            let out = Vec3sMut::new(x, y, z).unwrap();
            let q = Quats::new(&one, &one, &one, &one).unwrap();
            let r = k.quat_to_euler(order, q, out, &mut flags);
            assert!(matches!(r, Err(Error::LengthMismatch { what: "gimbal", .. })), "{r:?}");
            assert!(angles.iter().flatten().all(|a| a.is_nan()) && flags.iter().all(|f| *f));
            let [x, y, z] = &mut angles;
            let out = Vec3sMut::new(x, y, z).unwrap();
            let m = Mat3s::new(&one, &one, &one, &one, &one, &one, &one, &one, &one).unwrap();
            let r = k.mat3_to_euler(order, m, out, &mut flags);
            assert!(matches!(r, Err(Error::LengthMismatch { what: "gimbal", .. })), "{r:?}");
            assert!(angles.iter().flatten().all(|a| a.is_nan()) && flags.iter().all(|f| *f));
        }
    }
}

/// `kernels` target, NaN rule of `orthonormalize`, found 2026-12-18: a first column
/// `(∞, 0.379, −∞)` gives `e0 = (NaN, 0, NaN)`: the finite component over the infinite
/// length is 0, not NaN as the documentation then said ("±∞ input gives NaN output"). The
/// kernel is right (it is the reference's arithmetic); the documentation now states the
/// rule asserted here: NaN in the infinite entries of `e0`, ±0 in its finite ones, NaN in
/// all of `e1` and `e2` (in the fast mode the finite entries of `e0` may be NaN too).
#[test]
fn orthonormalize_of_an_infinite_first_column() {
    let m = [
        f32::INFINITY,
        0.378_723_14,
        f32::NEG_INFINITY,
        -1.569_702_1,
        0.652_343_75,
        0.0,
        1.0,
        1.0,
        1.0,
    ];
    let col = |c: usize| vec![m[c]];
    let c: [Vec<f32>; 9] = core::array::from_fn(col);
    let input = Mat3s::new(&c[0], &c[1], &c[2], &c[3], &c[4], &c[5], &c[6], &c[7], &c[8]).unwrap();
    for k in every_backend_and_mode() {
        let mut o: [Vec<f32>; 9] = core::array::from_fn(|_| vec![7.0]);
        let [a, b, c, d, e, f, g, h, i] = &mut o;
        k.orthonormalize(input, Mat3sMut::new(a, b, c, d, e, f, g, h, i).unwrap()).unwrap();
        let got: Vec<f32> = o.iter().map(|v| v[0]).collect();
        assert!(got[0].is_nan() && got[2].is_nan(), "{k:?}: {got:?}");
        // ±0 in the deterministic mode; the fast mode's refined 1/√∞ estimate is NaN.
        if k.precision() == quatlanes::Mode::Deterministic {
            assert_eq!(got[1], 0.0, "{k:?}: {got:?}");
        } else {
            assert!(got[1] == 0.0 || got[1].is_nan(), "{k:?}: {got:?}");
        }
        assert!(got[3..].iter().all(|x| x.is_nan()), "{k:?}: {got:?}");
    }
}
