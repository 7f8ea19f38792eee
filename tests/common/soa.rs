//! SoA test buffers and backend iteration for the kernel tests.

use quatlanes::{
    Affines, AffinesMut, Backend, Kernels, Mat3s, Mat3sMut, Mat4s, Mat4sMut, Mode, Quats, QuatsMut,
    Vec2s, Vec2sMut, Vec3s, Vec3sMut,
};

/// Every length from 0 to 3 × 16 + 1, so that every tail of every backend is exercised.
pub const LENGTHS: core::ops::RangeInclusive<usize> = 0..=49;

/// A handle for every backend this machine runs, in the deterministic mode.
pub fn every_backend() -> Vec<Kernels> {
    Backend::available().map(|b| Kernels::with_backend(b).unwrap()).collect()
}

/// A handle for every backend this machine runs, in both modes.
pub fn every_backend_and_mode() -> Vec<Kernels> {
    every_backend().into_iter().flat_map(|k| [k, k.mode(Mode::Fast)]).collect()
}

/// `K` owned component streams of one length.
#[derive(Clone, Debug, PartialEq)]
pub struct Soa<const K: usize> {
    pub c: [Vec<f32>; K],
}

impl<const K: usize> Soa<K> {
    /// `n` elements, all zero.
    pub fn zeros(n: usize) -> Self {
        Soa { c: core::array::from_fn(|_| vec![0.0; n]) }
    }
    /// `n` elements, all NaN (so unwritten outputs show).
    pub fn nans(n: usize) -> Self {
        Soa { c: core::array::from_fn(|_| vec![f32::NAN; n]) }
    }
    /// From AoS rows.
    pub fn from_rows(rows: &[[f32; K]]) -> Self {
        Soa { c: core::array::from_fn(|k| rows.iter().map(|r| r[k]).collect()) }
    }
    /// Element `i` as an AoS row.
    pub fn row(&self, i: usize) -> [f32; K] {
        core::array::from_fn(|k| self.c[k][i])
    }
    /// The number of elements.
    pub fn len(&self) -> usize {
        self.c[0].len()
    }
    fn refs(&self) -> [&[f32]; K] {
        self.c.each_ref().map(|v| v.as_slice())
    }
    fn muts(&mut self) -> [&mut [f32]; K] {
        self.c.each_mut().map(|v| v.as_mut_slice())
    }
}

impl Soa<2> {
    pub fn vec2s(&self) -> Vec2s<'_> {
        let [x, y] = self.refs();
        Vec2s::new(x, y).unwrap()
    }
    pub fn vec2s_mut(&mut self) -> Vec2sMut<'_> {
        let [x, y] = self.muts();
        Vec2sMut::new(x, y).unwrap()
    }
}

impl Soa<3> {
    pub fn vec3s(&self) -> Vec3s<'_> {
        let [x, y, z] = self.refs();
        Vec3s::new(x, y, z).unwrap()
    }
    pub fn vec3s_mut(&mut self) -> Vec3sMut<'_> {
        let [x, y, z] = self.muts();
        Vec3sMut::new(x, y, z).unwrap()
    }
}

impl Soa<4> {
    pub fn quats(&self) -> Quats<'_> {
        let [x, y, z, w] = self.refs();
        Quats::new(x, y, z, w).unwrap()
    }
    pub fn quats_mut(&mut self) -> QuatsMut<'_> {
        let [x, y, z, w] = self.muts();
        QuatsMut::new(x, y, z, w).unwrap()
    }
}

impl Soa<9> {
    pub fn mat3s(&self) -> Mat3s<'_> {
        let [a, b, c, d, e, f, g, h, i] = self.refs();
        Mat3s::new(a, b, c, d, e, f, g, h, i).unwrap()
    }
    pub fn mat3s_mut(&mut self) -> Mat3sMut<'_> {
        let [a, b, c, d, e, f, g, h, i] = self.muts();
        Mat3sMut::new(a, b, c, d, e, f, g, h, i).unwrap()
    }
}

impl Soa<12> {
    pub fn affines(&self) -> Affines<'_> {
        let [a, b, c, d, e, f, g, h, i, j, k, l] = self.refs();
        Affines::new(a, b, c, d, e, f, g, h, i, j, k, l).unwrap()
    }
    pub fn affines_mut(&mut self) -> AffinesMut<'_> {
        let [a, b, c, d, e, f, g, h, i, j, k, l] = self.muts();
        AffinesMut::new(a, b, c, d, e, f, g, h, i, j, k, l).unwrap()
    }
}

impl Soa<16> {
    pub fn mat4s(&self) -> Mat4s<'_> {
        let [a, b, c, d, e, f, g, h, i, j, k, l, m, n, o, p] = self.refs();
        Mat4s::new(a, b, c, d, e, f, g, h, i, j, k, l, m, n, o, p).unwrap()
    }
    pub fn mat4s_mut(&mut self) -> Mat4sMut<'_> {
        let [a, b, c, d, e, f, g, h, i, j, k, l, m, n, o, p] = self.muts();
        Mat4sMut::new(a, b, c, d, e, f, g, h, i, j, k, l, m, n, o, p).unwrap()
    }
}

/// The bits of a value, with every NaN mapped to one pattern (NaN payloads differ by ISA).
pub fn canonical_bits(x: f32) -> u32 {
    if x.is_nan() { 0x7fc0_0000 } else { x.to_bits() }
}

/// Panics unless the two batches hold the same bits (NaNs compared as one value).
pub fn assert_bit_identical<const K: usize>(a: &Soa<K>, b: &Soa<K>, what: &str) {
    for k in 0..K {
        for (i, (x, y)) in a.c[k].iter().zip(&b.c[k]).enumerate() {
            assert_eq!(
                canonical_bits(*x),
                canonical_bits(*y),
                "{what}: component {k} of element {i} differs: {x:e} vs {y:e}"
            );
        }
    }
}

/// A small deterministic generator (SplitMix64), for inputs too many for proptest.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A unit quaternion `[x, y, z, w]`, uniform on the 3-sphere, in f64.
    pub fn unit_quat(&mut self) -> [f64; 4] {
        loop {
            let q = [0; 4].map(|_| self.uniform(-1.0, 1.0));
            let n2: f64 = q.iter().map(|c| c * c).sum();
            if n2 > 1e-4 && n2 <= 1.0 {
                let n = n2.sqrt();
                return q.map(|c| c / n);
            }
        }
    }
}
