//! The SoA views and owned containers: lengths, alignment, padding, glam round trips.

use quatlanes::{Error, Kernels, Quats, Vec3s};

#[test]
fn views_check_their_component_lengths() {
    let a = [0.0f32; 4];
    let b = [0.0f32; 3];
    assert!(Vec3s::new(&a, &a, &a).is_ok());
    let e = Vec3s::new(&a, &b, &a).unwrap_err();
    assert_eq!(e, Error::LengthMismatch { what: "vector components", expected: 4, found: 3 });
    assert!(e.to_string().contains("length 3, expected 4"));
    assert!(Quats::new(&[], &[], &[], &[]).unwrap().is_empty());
}

#[cfg(feature = "alloc")]
mod owned {
    use quatlanes::{AffineBuf, Kernels, Mat3Buf, Mat4Buf, QuatBuf, TrsBuf, Vec2Buf, Vec3Buf};

    /// Component start addresses of one batch: each 64-byte aligned, padded to 16 lanes plus
    /// at least one line of stagger, and no two a multiple of 4 KiB apart.
    fn check_layout(what: &str, len: usize, starts: &[usize]) {
        for (k, s) in starts.iter().enumerate() {
            assert_eq!(s % 64, 0, "{what}: component {k} of {len} is 64-byte aligned");
        }
        for w in starts.windows(2) {
            let stride = w[1] - w[0];
            let padded = len.div_ceil(16) * 64;
            assert!(stride > padded, "{what} of {len}: padded to 16 lanes, then staggered");
            assert!(stride <= padded + 2 * 64, "{what} of {len}: at most two lines of stagger");
        }
        for (i, a) in starts.iter().enumerate() {
            for (j, b) in starts.iter().enumerate().skip(i + 1) {
                assert_ne!((b - a) % 4096, 0, "{what} of {len}: components {i} and {j} alias");
            }
        }
    }

    #[test]
    fn components_are_aligned_padded_and_staggered() {
        // 1 000, 2 032 and 4 080 elements are 63 lines modulo 64, where one line of stagger
        // alone put every component at the same address modulo 4 KiB; at 496 and 1 520 it
        // put every second component there, at 240 and 750 every fourth.
        let lens = [0usize, 1, 15, 16, 17, 240, 496, 750, 1000, 1008, 1024, 1520, 2032, 4080, 4096];
        macro_rules! check {
            ($($Buf:ident),+) => {$(
                for len in lens {
                    let mut b = $Buf::zeros(len);
                    let v = b.view();
                    let starts: Vec<usize> =
                        v.components().iter().map(|c| c.as_ptr() as usize).collect();
                    assert!(v.components().iter().all(|c| c.len() == len));
                    check_layout(stringify!($Buf), len, &starts);
                    assert_eq!(b.view_mut().len(), len);
                }
            )+};
        }
        check!(QuatBuf, Vec3Buf, Vec2Buf, Mat3Buf, AffineBuf, Mat4Buf, TrsBuf);
    }

    #[test]
    fn rows_round_trip_and_kernels_take_the_views() {
        let rows = [[0.0, 0.0, 0.0, 2.0], [3.0, 0.0, 4.0, 0.0], [0.0, 1.0, 0.0, 0.0]];
        let q = QuatBuf::from_rows(&rows);
        assert_eq!(q.len(), 3);
        assert_eq!(q.row(1), Some(rows[1]));
        assert_eq!(q.row(3), None);
        let mut out = QuatBuf::zeros(3);
        Kernels::new().quat_normalize(q.view(), out.view_mut()).unwrap();
        assert_eq!(out.row(0), Some([0.0, 0.0, 0.0, 1.0]));
        assert_eq!(out.row(1), Some([0.6, 0.0, 0.8, 0.0]));
        let v = Vec3Buf::zeros(5);
        assert!(v.view().components().iter().all(|c| c.iter().all(|x| *x == 0.0)));
        let m = Mat4Buf::zeros(2);
        assert_eq!(m.view().components().len(), 16);
    }

    #[cfg(feature = "glam")]
    #[test]
    fn glam_round_trips() {
        use quatlanes::{AffineBuf, Mat3Buf};
        let qs: Vec<glam::Quat> = (0..37)
            .map(|i| glam::Quat::from_euler(glam::EulerRot::XYZ, i as f32, 0.5 * i as f32, 1.0))
            .collect();
        let b = QuatBuf::from_glam(&qs);
        assert_eq!(b.to_glam(), qs);
        assert_eq!(b.row(3), Some(qs[3].to_array()));
        let ms: Vec<glam::Mat3> = qs.iter().map(|q| glam::Mat3::from_quat(*q)).collect();
        assert_eq!(Mat3Buf::from_glam(&ms).to_glam(), ms);
        let afs: Vec<glam::Affine3A> = qs
            .iter()
            .map(|q| glam::Affine3A::from_rotation_translation(*q, glam::Vec3::new(1.0, 2.0, 3.0)))
            .collect();
        let ab = AffineBuf::from_glam(&afs);
        assert_eq!(ab.to_glam(), afs);
        assert_eq!(ab.row(0).unwrap()[9..], [1.0, 2.0, 3.0]);
        let mut short = vec![glam::Quat::IDENTITY; 2];
        assert!(b.view().write_glam(&mut short).is_err());
    }
}

#[test]
fn forcing_an_unavailable_backend_is_an_error() {
    for b in quatlanes::Backend::ALL {
        assert_eq!(Kernels::with_backend(b).is_ok(), b.is_available());
    }
    assert!(quatlanes::Backend::Scalar.is_available());
    assert!(quatlanes::Backend::available().any(|b| b == quatlanes::Backend::best()));
}

/// Misaligned buffers: every kernel reads its input streams from slices starting 1 to 3
/// floats (4 to 12 bytes) into their allocation (which the allocator aligns to 16 bytes on
/// x86-64 and aarch64, so no chunk load there is 16-, 32- or 64-byte aligned), for lengths
/// covering whole chunks and every kind of tail, and must give the bits
/// of the run on the same data at the start of its allocation, on every backend and mode.
/// The outputs of a few kernels (one of each output shape: quaternions, 3×3 and 3×4
/// matrices, vectors, plain slices, Euler angles with flags) are offset the same way.
mod misaligned {
    use crate::common::catalogue::{EULER_KERNELS, entries, euler_run};
    use crate::common::soa::{Rng, canonical_bits, every_backend_and_mode};
    use quatlanes::{
        AffinesMut, EulerOrder, Kernels, Mat3s, Mat3sMut, Quats, QuatsMut, Vec3s, Vec3sMut,
    };

    const LENGTHS: [usize; 8] = [0, 1, 3, 7, 16, 17, 33, 49];
    const OFFSETS: [usize; 3] = [1, 2, 3];

    /// `streams` streams of `off + n` values (unit-range, a few edge values), the first
    /// `off` of each being padding.
    fn data(rng: &mut Rng, streams: usize, off: usize, n: usize) -> Vec<Vec<f32>> {
        (0..streams)
            .map(|_| {
                (0..off + n)
                    .map(|i| match i % 13 {
                        5 => 0.0,
                        11 => 1e-30,
                        _ => rng.uniform(-1.0, 1.0) as f32,
                    })
                    .collect()
            })
            .collect()
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| canonical_bits(*x)).collect()
    }

    /// A kernel call over input and output streams, as the catalogue's entries make them.
    type Call<'a> = &'a dyn Fn(Kernels, &[&[f32]], &mut [Vec<f32>]) -> Result<(), quatlanes::Error>;

    /// Runs `run` on the streams at `off` and at 0 (the same values) and compares.
    fn check_inputs(name: &str, inputs: usize, outputs: usize, run: Call<'_>) {
        let mut rng = Rng(0x5eed);
        for k in every_backend_and_mode() {
            for n in LENGTHS {
                for off in OFFSETS {
                    let padded = data(&mut rng, inputs, off, n);
                    let aligned: Vec<Vec<f32>> = padded.iter().map(|v| v[off..].to_vec()).collect();
                    let shifted: Vec<&[f32]> = padded.iter().map(|v| &v[off..]).collect();
                    let plain: Vec<&[f32]> = aligned.iter().map(|v| v.as_slice()).collect();
                    let mut want = vec![vec![0.0f32; n]; outputs];
                    let mut got = vec![vec![f32::NAN; n]; outputs];
                    run(k, &plain, &mut want).unwrap();
                    run(k, &shifted, &mut got).unwrap();
                    for (o, (g, w)) in got.iter().zip(&want).enumerate() {
                        assert_eq!(bits(g), bits(w), "{name} {k:?} n={n} offset {off}: output {o}");
                    }
                }
            }
        }
    }

    // Not under miri (which runs this file for its containers): there the fast mode's
    // estimate instructions return randomised approximations, so two runs of one input
    // differ, and the lengths × offsets × kernels take ten minutes; the offset loads and
    // stores are the unaligned ones tests/miri.rs checks with exactly sized buffers.
    #[test]
    #[cfg_attr(miri, ignore)]
    fn kernels_read_offset_input_slices_as_aligned_ones() {
        for e in entries() {
            check_inputs(e.name, e.inputs, e.outputs, &e.run);
        }
        for order in [EulerOrder::ALL[0], EulerOrder::ALL[23]] {
            for (which, (name, i, o)) in EULER_KERNELS.iter().enumerate() {
                check_inputs(name, *i, *o, &|k, s, out| euler_run(which, order, k, s, out));
            }
        }
    }

    /// Runs one kernel of each output shape with inputs and outputs starting `off` floats
    /// into their allocations; returns the outputs without their padding.
    fn run_shapes(k: Kernels, input: &[Vec<f32>], off: usize) -> Vec<Vec<f32>> {
        let n = input[0].len() - off;
        let s: Vec<&[f32]> = input.iter().map(|v| &v[off..]).collect();
        let q = Quats::new(s[0], s[1], s[2], s[3]).unwrap();
        let m = Mat3s::new(s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], s[8]).unwrap();
        let v = Vec3s::new(s[9], s[10], s[11]).unwrap();
        fn new<const C: usize>(len: usize) -> [Vec<f32>; C] {
            core::array::from_fn(|_| vec![f32::NAN; len])
        }
        let (mut qo, mut mo, mut ao) = (new::<4>(off + n), new::<9>(off + n), new::<12>(off + n));
        let (mut vo, mut so) = (new::<3>(off + n), new::<3>(off + n));
        let mut flags = vec![false; off + n];
        {
            let [x, y, z, w] = qo.each_mut().map(|v| &mut v[off..]);
            k.quat_mul(q, q, QuatsMut::new(x, y, z, w).unwrap()).unwrap();
        }
        {
            let o: [&mut [f32]; 9] = mo.each_mut().map(|v| &mut v[off..]);
            let [a, b, c, d, e, f, g, h, i] = o;
            k.quat_to_mat3(q, Mat3sMut::new(a, b, c, d, e, f, g, h, i).unwrap()).unwrap();
        }
        {
            let o: [&mut [f32]; 12] = ao.each_mut().map(|v| &mut v[off..]);
            let [a, b, c, d, e, f, g, h, i, j, kk, l] = o;
            let out = AffinesMut::new(a, b, c, d, e, f, g, h, i, j, kk, l).unwrap();
            k.trs_to_affine(v, q, v, out).unwrap();
        }
        {
            let [x, y, z] = vo.each_mut().map(|v| &mut v[off..]);
            k.mat3_to_euler(
                EulerOrder::ALL[0],
                m,
                Vec3sMut::new(x, y, z).unwrap(),
                &mut flags[off..],
            )
            .unwrap();
        }
        {
            let [sin, cos, dot] = so.each_mut().map(|v| &mut v[off..]);
            k.sin_cos(s[12], sin, cos).unwrap();
            k.quat_dot(q, q, dot).unwrap();
        }
        let mut out: Vec<Vec<f32>> =
            qo.into_iter().chain(mo).chain(ao).chain(vo).chain(so).collect();
        out.push(flags.iter().map(|f| if *f { 1.0 } else { 0.0 }).collect());
        out.into_iter().map(|v| v[off..].to_vec()).collect()
    }

    #[test]
    #[cfg_attr(miri, ignore)] // as above
    fn kernels_write_offset_output_slices_as_aligned_ones() {
        let mut rng = Rng(0xa119);
        for k in every_backend_and_mode() {
            for n in LENGTHS {
                for off in OFFSETS {
                    let padded = data(&mut rng, 13, off, n);
                    let aligned: Vec<Vec<f32>> = padded.iter().map(|v| v[off..].to_vec()).collect();
                    let want = run_shapes(k, &aligned, 0);
                    let got = run_shapes(k, &padded, off);
                    for (o, (g, w)) in got.iter().zip(&want).enumerate() {
                        assert_eq!(bits(g), bits(w), "{k:?} n={n} offset {off}: output {o}");
                    }
                }
            }
        }
    }
}
