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
    use quatlanes::{Kernels, Mat4Buf, QuatBuf, Vec3Buf};

    #[test]
    fn components_are_aligned_padded_and_staggered() {
        for len in [0usize, 1, 15, 16, 17, 1024, 4096] {
            let mut b = QuatBuf::zeros(len);
            let v = b.view();
            let starts: Vec<usize> = v.components().iter().map(|c| c.as_ptr() as usize).collect();
            for (k, c) in v.components().iter().enumerate() {
                assert_eq!(c.len(), len);
                assert_eq!(starts[k] % 64, 0, "component {k} of {len} is 64-byte aligned");
            }
            for w in starts.windows(2) {
                // Padded to 16 lanes, then one cache line of stagger.
                assert_eq!(w[1] - w[0], (len.div_ceil(16) + 1) * 64);
                assert_ne!((w[1] - w[0]) % 4096, 0, "no 4 KiB aliasing between components");
            }
            let m = b.view_mut();
            assert_eq!(m.len(), len);
        }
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
