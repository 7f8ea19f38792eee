//! Conversions between the SoA views and glam 0.34's AoS types (feature `glam`).
//!
//! glam's orders are kept: quaternions `[x, y, z, w]`, matrices column-major, `Affine3A` as
//! its three axes then the translation. These need no allocation; the owned containers add
//! `from_glam` / `to_glam` on top when `alloc` is on too.

use super::{Affines, AffinesMut, Mat3s, Mat3sMut, Mat4s, Mat4sMut, Quats, QuatsMut};
use super::{Vec2s, Vec2sMut, Vec3s, Vec3sMut, expect_len};
use crate::Error;

macro_rules! glam_views {
    ($Ref:ident, $Mut:ident, $G:ty, $K:literal, |$g:ident| $to:expr, |$a:ident| $from:expr) => {
        impl $Ref<'_> {
            /// Writes the batch into glam values; `out` must have the batch's length.
            pub fn write_glam(&self, out: &mut [$G]) -> Result<(), Error> {
                expect_len("out", self.len(), out.len())?;
                for (i, o) in out.iter_mut().enumerate() {
                    let $a: [f32; $K] = self.c.map(|c| c.get(i).copied().unwrap_or_default());
                    *o = $from;
                }
                Ok(())
            }
        }

        impl $Mut<'_> {
            /// Reads glam values into the batch; `src` must have the batch's length.
            pub fn read_glam(&mut self, src: &[$G]) -> Result<(), Error> {
                expect_len("src", self.len(), src.len())?;
                for (i, $g) in src.iter().enumerate() {
                    let a: [f32; $K] = $to;
                    for (c, v) in self.c.iter_mut().zip(a) {
                        if let Some(d) = c.get_mut(i) {
                            *d = v;
                        }
                    }
                }
                Ok(())
            }
        }
    };
}

glam_views!(Quats, QuatsMut, glam::Quat, 4, |g| g.to_array(), |a| glam::Quat::from_array(a));
glam_views!(Vec3s, Vec3sMut, glam::Vec3, 3, |g| g.to_array(), |a| glam::Vec3::from_array(a));
glam_views!(Vec2s, Vec2sMut, glam::Vec2, 2, |g| g.to_array(), |a| glam::Vec2::from_array(a));
glam_views!(
    Mat3s,
    Mat3sMut,
    glam::Mat3,
    9,
    |g| g.to_cols_array(),
    |a| glam::Mat3::from_cols_array(&a)
);
glam_views!(Affines, AffinesMut, glam::Affine3A, 12, |g| g.to_cols_array(), |a| {
    glam::Affine3A::from_cols_array(&a)
});
glam_views!(Mat4s, Mat4sMut, glam::Mat4, 16, |g| g.to_cols_array(), |a| {
    glam::Mat4::from_cols_array(&a)
});

#[cfg(feature = "alloc")]
mod owned {
    use crate::soa::{AffineBuf, Mat3Buf, Mat4Buf, QuatBuf, Vec2Buf, Vec3Buf};
    use alloc::vec::Vec;

    macro_rules! glam_owned {
        ($Buf:ident, $G:ty) => {
            impl $Buf {
                /// A batch holding these glam values.
                pub fn from_glam(src: &[$G]) -> Self {
                    let mut b = Self::zeros(src.len());
                    // Lengths agree by construction.
                    let _ = b.view_mut().read_glam(src);
                    b
                }
                /// The batch as glam values.
                pub fn to_glam(&self) -> Vec<$G> {
                    let mut out = alloc::vec![<$G>::default(); self.len()];
                    let _ = self.view().write_glam(&mut out);
                    out
                }
            }
        };
    }
    glam_owned!(QuatBuf, glam::Quat);
    glam_owned!(Vec3Buf, glam::Vec3);
    glam_owned!(Vec2Buf, glam::Vec2);
    glam_owned!(Mat3Buf, glam::Mat3);
    glam_owned!(AffineBuf, glam::Affine3A);
    glam_owned!(Mat4Buf, glam::Mat4);
}
