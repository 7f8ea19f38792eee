//! Shared set-up for the criterion benchmarks: batch sizes, backend variants, random inputs,
//! the same inputs as the reference path's, glam's and ultraviolet's AoS types, one group
//! driver for the batched kernels and the copy floor measured beside every kernel.
#![allow(dead_code)]

#[macro_use]
pub mod cpu_time;

use criterion::measurement::Measurement;
use criterion::{BenchmarkGroup, BenchmarkId, Criterion, Throughput};
use quatlanes::reference;
use quatlanes::{Backend, Error, Kernels, Mode};
use std::hint::black_box;
use std::time::Duration;
use ultraviolet::{Mat3x8, Mat4x8, Rotor3x8, Vec2x8, Vec3x8, Vec4x8, f32x8};

/// Batch sizes: L1-resident, L1-filling, L2-resident, past L2.
pub const SIZES: [usize; 4] = [64, 1024, 4096, 65536];

/// Short default timings set on the `Criterion` itself, so that `--warm-up-time`,
/// `--measurement-time` and `--sample-size` on the command line still override them (a
/// group's own settings would win over the command line).
pub fn config<M: Measurement>(m: M) -> Criterion<M> {
    Criterion::default()
        .with_measurement(m)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1200))
        .sample_size(20)
}

/// A group with short, fixed timings so that the whole suite runs in minutes. These fixed
/// timings take precedence over the command line's; [`kernel_group`] leaves them to
/// [`config`] instead.
pub fn group<'a, M: Measurement>(c: &'a mut Criterion<M>, name: &str) -> BenchmarkGroup<'a, M> {
    let mut g = c.benchmark_group(name);
    g.warm_up_time(Duration::from_millis(300));
    g.measurement_time(Duration::from_millis(1200));
    g.sample_size(20);
    g
}

/// Every backend this CPU runs, then the dispatched handle, each deterministic.
pub fn variants() -> Vec<(String, Kernels)> {
    let mut v: Vec<(String, Kernels)> = Backend::available()
        .map(|b| (b.name().to_string(), Kernels::with_backend(b).unwrap()))
        .collect();
    v.push(("dispatched".to_string(), Kernels::new()));
    v
}

/// The deterministic variants, plus the dispatched handle in fast mode.
pub fn variants_with_fast() -> Vec<(String, Kernels)> {
    let mut v = variants();
    v.push(("dispatched-fast".to_string(), Kernels::new().mode(Mode::Fast)));
    v
}

/// Runs `f` for every variant at batch size `n`, reporting elements per second.
pub fn bench_variants<M: Measurement>(
    g: &mut BenchmarkGroup<'_, M>,
    n: usize,
    variants: &[(String, Kernels)],
    mut f: impl FnMut(Kernels),
) {
    g.throughput(Throughput::Elements(n as u64));
    for (label, k) in variants {
        g.bench_function(BenchmarkId::new(label.as_str(), n), |b| b.iter(|| f(black_box(*k))));
    }
}

/// A plain copy of `bytes_per_element · n` bytes: the memory floor a kernel with that much
/// traffic cannot beat (`read` bytes per element read, `written` written, like a kernel's
/// inputs and outputs).
pub fn bench_copy_floor<M: Measurement>(
    g: &mut BenchmarkGroup<'_, M>,
    n: usize,
    read: usize,
    written: usize,
) {
    let src = vec![1.0f32; (n * read).div_ceil(4)];
    let mut dst = vec![0.0f32; (n * written).div_ceil(4)];
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function(BenchmarkId::new("copy-floor", n), |b| {
        b.iter(|| {
            let s = black_box(&src);
            // Read everything (one load per 64-byte line, into sixteen independent sums, so
            // that the line fetches and not one chain of additions set the pace), write
            // everything: the same traffic as the kernel.
            let mut acc = [0.0f32; 16];
            let mut blocks = s.chunks_exact(256);
            for block in &mut blocks {
                for (k, a) in acc.iter_mut().enumerate() {
                    *a += block[16 * k];
                }
            }
            for (a, line) in acc.iter_mut().zip(blocks.remainder().chunks(16)) {
                *a += line[0];
            }
            let fill = dst.len().min(s.len());
            dst[..fill].copy_from_slice(&s[..fill]);
            dst[fill..].fill(acc.iter().sum());
            black_box(&mut dst);
        })
    });
}

/// Which variants of the crate a kernel group measures.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Modes {
    /// Deterministic only: the fast mode runs the same instructions.
    Deterministic,
    /// Deterministic, plus the dispatched handle in fast mode (FMA, estimates).
    WithFast,
}

/// One kernel's benchmark group at one batch size: the crate's variants on SoA buffers and
/// plain loops over AoS values (the reference path, glam, ultraviolet's wide types), all on
/// the same random rows.
pub struct AtSize<'a, 'c, M: Measurement> {
    g: &'a mut BenchmarkGroup<'c, M>,
    /// The batch size.
    pub n: usize,
    /// The generator for this group's inputs (fresh, distinct rows at every size).
    pub rng: &'a mut Rng,
    vars: &'a [(String, Kernels)],
}

impl<M: Measurement> AtSize<'_, '_, M> {
    /// Every backend forced and the dispatched handle (and its fast mode where the group
    /// asks for it), each running `f`.
    pub fn kernels(&mut self, f: impl FnMut(Kernels)) {
        bench_variants(self.g, self.n, self.vars, f)
    }

    /// `out[i] = f(&inputs[i])` in a plain loop, the output allocated before timing.
    pub fn aos<I, O: Clone>(&mut self, label: &str, inputs: &[I], f: impl Fn(&I) -> O) {
        let Some(first) = inputs.first() else { return };
        let mut out = vec![f(first); inputs.len()];
        self.g.bench_function(BenchmarkId::new(label, self.n), |b| {
            b.iter(|| {
                for (o, i) in out.iter_mut().zip(black_box(inputs)) {
                    *o = f(i);
                }
                black_box(&mut out);
            })
        });
    }

    /// The f32 instance of the reference path, one element at a time.
    pub fn reference<T: Row, O: Clone>(&mut self, rows: &[T], f: impl Fn(&T::Ref) -> O) {
        let v: Vec<T::Ref> = rows.iter().map(|r| r.to_ref()).collect();
        self.aos("reference", &v, f)
    }

    /// glam 0.34's AoS types, one element at a time.
    pub fn glam<T: Row, O: Clone>(&mut self, rows: &[T], f: impl Fn(&T::Glam) -> O) {
        let v: Vec<T::Glam> = rows.iter().map(|r| r.to_glam()).collect();
        self.aos("glam", &v, f)
    }

    /// ultraviolet's `…x8` types, eight elements at a time (`n` is a multiple of 8).
    pub fn ultraviolet<T: Row, O: Clone>(&mut self, rows: &[T], f: impl Fn(&T::Wide) -> O) {
        let (chunks, _) = rows.as_chunks::<8>();
        let v: Vec<T::Wide> = chunks.iter().map(T::to_wide).collect();
        self.aos("ultraviolet-x8", &v, f)
    }
}

/// The group `name`: for every size in [`SIZES`], `body` (which builds fresh random inputs
/// and registers the variants), then a copy of `read + written` bytes per element, the
/// kernel's own traffic. Throughput is in elements per second.
pub fn kernel_group<M: Measurement>(
    c: &mut Criterion<M>,
    name: &str,
    modes: Modes,
    (read, written): (usize, usize),
    mut body: impl FnMut(&mut AtSize<'_, '_, M>),
) {
    let mut g = c.benchmark_group(name);
    let vars = match modes {
        Modes::Deterministic => variants(),
        Modes::WithFast => variants_with_fast(),
    };
    // A seed per group (FNV-1a of the name), so that groups do not share inputs.
    let seed = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    let mut rng = Rng(seed);
    for n in SIZES {
        g.throughput(Throughput::Elements(n as u64));
        body(&mut AtSize { g: &mut g, n, rng: &mut rng, vars: &vars });
        bench_copy_floor(&mut g, n, read, written);
    }
    g.finish();
}

/// The group `name` for one batched kernel: at every size, fresh random `inputs` rows,
/// stored as the SoA batch `I` for the crate's variants (`kernel` runs one batch into the
/// output batch `O`) and handed to `baselines` for the AoS plain loops; `bytes` is the
/// (read, written) traffic per element for the copy floor.
pub fn bench_kernel<I: Input, O: Output, M: Measurement>(
    c: &mut Criterion<M>,
    name: &str,
    modes: Modes,
    bytes: (usize, usize),
    inputs: impl Fn(&mut Rng, usize) -> Vec<I::Row>,
    kernel: impl Fn(Kernels, I::View<'_>, O::ViewMut<'_>) -> Result<(), Error>,
    baselines: impl Fn(&mut AtSize<'_, '_, M>, &[I::Row]),
) {
    kernel_group(c, name, modes, bytes, |s| {
        let rows = inputs(s.rng, s.n);
        let input = I::from_rows(&rows);
        let mut out = O::zeros(s.n);
        s.kernels(|k| kernel(k, input.view(), out.view_mut()).unwrap());
        baselines(s, &rows);
    });
}

/// Caller-owned SoA storage for a kernel's input, built from AoS rows.
pub trait Input {
    /// One element.
    type Row: Row;
    /// The borrowed view a kernel takes.
    type View<'a>
    where
        Self: 'a;
    /// The batch of these rows.
    fn from_rows(rows: &[Self::Row]) -> Self;
    /// Its view.
    fn view(&self) -> Self::View<'_>;
}

/// Caller-owned SoA storage for a kernel's output.
pub trait Output {
    /// The mutable view a kernel writes.
    type ViewMut<'a>
    where
        Self: 'a;
    /// `n` zeroed elements.
    fn zeros(n: usize) -> Self;
    /// Its mutable view.
    fn view_mut(&mut self) -> Self::ViewMut<'_>;
}

macro_rules! soa_batch {
    ($($Buf:ident: [f32; $K:literal] => $View:ident, $Mut:ident;)+) => {$(
        impl Input for quatlanes::$Buf {
            type Row = [f32; $K];
            type View<'a> = quatlanes::$View<'a>;
            fn from_rows(rows: &[[f32; $K]]) -> Self {
                quatlanes::$Buf::from_rows(rows)
            }
            fn view(&self) -> quatlanes::$View<'_> {
                quatlanes::$Buf::view(self)
            }
        }
        impl Output for quatlanes::$Buf {
            type ViewMut<'a> = quatlanes::$Mut<'a>;
            fn zeros(n: usize) -> Self {
                quatlanes::$Buf::zeros(n)
            }
            fn view_mut(&mut self) -> quatlanes::$Mut<'_> {
                quatlanes::$Buf::view_mut(self)
            }
        }
    )+};
}

soa_batch! {
    Vec2Buf: [f32; 2] => Vec2s, Vec2sMut;
    Vec3Buf: [f32; 3] => Vec3s, Vec3sMut;
    QuatBuf: [f32; 4] => Quats, QuatsMut;
    Mat3Buf: [f32; 9] => Mat3s, Mat3sMut;
    AffineBuf: [f32; 12] => Affines, AffinesMut;
    Mat4Buf: [f32; 16] => Mat4s, Mat4sMut;
}

/// Scalars (angles, interpolation parameters) are plain slices.
impl Input for Vec<f32> {
    type Row = f32;
    type View<'a> = &'a [f32];
    fn from_rows(rows: &[f32]) -> Self {
        rows.to_vec()
    }
    fn view(&self) -> &[f32] {
        self
    }
}

impl<T: Clone + Default> Output for Vec<T> {
    type ViewMut<'a>
        = &'a mut [T]
    where
        T: 'a;
    fn zeros(n: usize) -> Self {
        vec![T::default(); n]
    }
    fn view_mut(&mut self) -> &mut [T] {
        self
    }
}

/// Several inputs: the rows are tuples, each part its own batch.
impl<A: Input, B: Input> Input for (A, B) {
    type Row = (A::Row, B::Row);
    type View<'a>
        = (A::View<'a>, B::View<'a>)
    where
        Self: 'a;
    fn from_rows(rows: &[Self::Row]) -> Self {
        (A::from_rows(&part(rows, |r| r.0)), B::from_rows(&part(rows, |r| r.1)))
    }
    fn view(&self) -> Self::View<'_> {
        (self.0.view(), self.1.view())
    }
}

impl<A: Input, B: Input, C: Input> Input for (A, B, C) {
    type Row = (A::Row, B::Row, C::Row);
    type View<'a>
        = (A::View<'a>, B::View<'a>, C::View<'a>)
    where
        Self: 'a;
    fn from_rows(rows: &[Self::Row]) -> Self {
        (
            A::from_rows(&part(rows, |r| r.0)),
            B::from_rows(&part(rows, |r| r.1)),
            C::from_rows(&part(rows, |r| r.2)),
        )
    }
    fn view(&self) -> Self::View<'_> {
        (self.0.view(), self.1.view(), self.2.view())
    }
}

/// Several outputs.
impl<A: Output, B: Output> Output for (A, B) {
    type ViewMut<'a>
        = (A::ViewMut<'a>, B::ViewMut<'a>)
    where
        Self: 'a;
    fn zeros(n: usize) -> Self {
        (A::zeros(n), B::zeros(n))
    }
    fn view_mut(&mut self) -> Self::ViewMut<'_> {
        (self.0.view_mut(), self.1.view_mut())
    }
}

fn part<T, P>(rows: &[T], f: impl Fn(&T) -> P) -> Vec<P> {
    rows.iter().map(f).collect()
}

/// One input element in the crate's AoS interop layout (quaternions `[x, y, z, w]`, matrices
/// column-major), and the same value as the reference path's, glam's and ultraviolet's
/// types. Tuples of rows are rows, for kernels with several inputs.
pub trait Row: Copy {
    /// The reference path's f32 type.
    type Ref: Clone;
    /// glam 0.34's type.
    type Glam: Clone;
    /// ultraviolet's eight-wide type (`()` where it has none).
    type Wide: Clone;
    /// As the reference path's type.
    fn to_ref(&self) -> Self::Ref;
    /// As glam's type.
    fn to_glam(&self) -> Self::Glam;
    /// Eight rows as one ultraviolet wide value.
    fn to_wide(rows: &[Self; 8]) -> Self::Wide;
}

/// Component `k` of eight rows as one wide lane vector.
fn lane<const K: usize>(rows: &[[f32; K]; 8], k: usize) -> f32x8 {
    f32x8::from(rows.map(|r| r[k]))
}

/// The `K` components of eight rows as wide lane vectors.
fn lanes<const K: usize>(rows: &[[f32; K]; 8]) -> [f32x8; K] {
    core::array::from_fn(|k| lane(rows, k))
}

fn uv_vec3([x, y, z]: [f32x8; 3]) -> Vec3x8 {
    Vec3x8::new(x, y, z)
}

/// A scalar (angle, interpolation parameter).
impl Row for f32 {
    type Ref = f32;
    type Glam = f32;
    type Wide = f32x8;
    fn to_ref(&self) -> f32 {
        *self
    }
    fn to_glam(&self) -> f32 {
        *self
    }
    fn to_wide(rows: &[f32; 8]) -> f32x8 {
        f32x8::from(*rows)
    }
}

/// A 2D point or direction.
impl Row for [f32; 2] {
    type Ref = reference::Vec2<f32>;
    type Glam = glam::Vec2;
    type Wide = Vec2x8;
    fn to_ref(&self) -> Self::Ref {
        reference::Vec2::new(self[0], self[1])
    }
    fn to_glam(&self) -> glam::Vec2 {
        glam::Vec2::from_array(*self)
    }
    fn to_wide(rows: &[Self; 8]) -> Vec2x8 {
        let [x, y] = lanes(rows);
        Vec2x8::new(x, y)
    }
}

/// A 3D point, direction, axis, rotation vector or triple of Euler angles; glam's SIMD
/// `Vec3A`.
impl Row for [f32; 3] {
    type Ref = reference::Vec3<f32>;
    type Glam = glam::Vec3A;
    type Wide = Vec3x8;
    fn to_ref(&self) -> Self::Ref {
        reference::Vec3::new(self[0], self[1], self[2])
    }
    fn to_glam(&self) -> glam::Vec3A {
        glam::Vec3A::from_array(*self)
    }
    fn to_wide(rows: &[Self; 8]) -> Vec3x8 {
        uv_vec3(lanes(rows))
    }
}

/// A quaternion `[x, y, z, w]`; ultraviolet's rotor through its own quaternion conversion.
impl Row for [f32; 4] {
    type Ref = reference::Quat<f32>;
    type Glam = glam::Quat;
    type Wide = Rotor3x8;
    fn to_ref(&self) -> Self::Ref {
        reference::Quat::from_xyzw(*self)
    }
    fn to_glam(&self) -> glam::Quat {
        glam::Quat::from_array(*self)
    }
    fn to_wide(rows: &[Self; 8]) -> Rotor3x8 {
        Rotor3x8::from_quaternion_array(lanes(rows))
    }
}

/// A 3×3 matrix, column-major.
impl Row for [f32; 9] {
    type Ref = reference::Mat3<f32>;
    type Glam = glam::Mat3;
    type Wide = Mat3x8;
    fn to_ref(&self) -> Self::Ref {
        let c = |j: usize| [self[3 * j], self[3 * j + 1], self[3 * j + 2]];
        reference::Mat3::from_cols([c(0), c(1), c(2)])
    }
    fn to_glam(&self) -> glam::Mat3 {
        glam::Mat3::from_cols_array(self)
    }
    fn to_wide(rows: &[Self; 8]) -> Mat3x8 {
        let l = lanes(rows);
        let c = |j: usize| uv_vec3([l[3 * j], l[3 * j + 1], l[3 * j + 2]]);
        Mat3x8::new(c(0), c(1), c(2))
    }
}

/// A 3×4 affine, column-major then translation; the reference path's 4×4 with last row
/// `0 0 0 1`, glam's `Affine3A`. ultraviolet has no general affine type.
impl Row for [f32; 12] {
    type Ref = reference::Mat4<f32>;
    type Glam = glam::Affine3A;
    type Wide = ();
    fn to_ref(&self) -> Self::Ref {
        let c = |j: usize| [self[3 * j], self[3 * j + 1], self[3 * j + 2], 0.0];
        let [tx, ty, tz] = [self[9], self[10], self[11]];
        reference::Mat4::from_cols([c(0), c(1), c(2), [tx, ty, tz, 1.0]])
    }
    fn to_glam(&self) -> glam::Affine3A {
        glam::Affine3A::from_cols_array(self)
    }
    fn to_wide(_: &[Self; 8]) {}
}

/// A 4×4 matrix, column-major.
impl Row for [f32; 16] {
    type Ref = reference::Mat4<f32>;
    type Glam = glam::Mat4;
    type Wide = Mat4x8;
    fn to_ref(&self) -> Self::Ref {
        let c = |j: usize| [self[4 * j], self[4 * j + 1], self[4 * j + 2], self[4 * j + 3]];
        reference::Mat4::from_cols([c(0), c(1), c(2), c(3)])
    }
    fn to_glam(&self) -> glam::Mat4 {
        glam::Mat4::from_cols_array(self)
    }
    fn to_wide(rows: &[Self; 8]) -> Mat4x8 {
        let l = lanes(rows);
        let c = |j: usize| Vec4x8::new(l[4 * j], l[4 * j + 1], l[4 * j + 2], l[4 * j + 3]);
        Mat4x8::new(c(0), c(1), c(2), c(3))
    }
}

impl<A: Row, B: Row> Row for (A, B) {
    type Ref = (A::Ref, B::Ref);
    type Glam = (A::Glam, B::Glam);
    type Wide = (A::Wide, B::Wide);
    fn to_ref(&self) -> Self::Ref {
        (self.0.to_ref(), self.1.to_ref())
    }
    fn to_glam(&self) -> Self::Glam {
        (self.0.to_glam(), self.1.to_glam())
    }
    fn to_wide(rows: &[Self; 8]) -> Self::Wide {
        (A::to_wide(&rows.map(|r| r.0)), B::to_wide(&rows.map(|r| r.1)))
    }
}

impl<A: Row, B: Row, C: Row> Row for (A, B, C) {
    type Ref = (A::Ref, B::Ref, C::Ref);
    type Glam = (A::Glam, B::Glam, C::Glam);
    type Wide = (A::Wide, B::Wide, C::Wide);
    fn to_ref(&self) -> Self::Ref {
        (self.0.to_ref(), self.1.to_ref(), self.2.to_ref())
    }
    fn to_glam(&self) -> Self::Glam {
        (self.0.to_glam(), self.1.to_glam(), self.2.to_glam())
    }
    fn to_wide(rows: &[Self; 8]) -> Self::Wide {
        (
            A::to_wide(&rows.map(|r| r.0)),
            B::to_wide(&rows.map(|r| r.1)),
            C::to_wide(&rows.map(|r| r.2)),
        )
    }
}

/// `(a[i], b[i])` rows.
pub fn zip2<A: Copy, B: Copy>(a: &[A], b: &[B]) -> Vec<(A, B)> {
    a.iter().copied().zip(b.iter().copied()).collect()
}

/// `(a[i], b[i], c[i])` rows.
pub fn zip3<A: Copy, B: Copy, C: Copy>(a: &[A], b: &[B], c: &[C]) -> Vec<(A, B, C)> {
    a.iter().zip(b).zip(c).map(|((a, b), c)| (*a, *b, *c)).collect()
}

/// A small deterministic generator (SplitMix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    pub fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * ((self.next_u64() >> 40) as f32 / (1u64 << 24) as f32)
    }
    /// A unit vector of `K` components, uniform in direction (rejection from the cube).
    pub fn unit<const K: usize>(&mut self) -> [f32; K] {
        loop {
            let v = [0; K].map(|_| self.uniform(-1.0, 1.0));
            let n2: f32 = v.iter().map(|c| c * c).sum();
            if n2 > 1e-3 && n2 <= 1.0 {
                let n = n2.sqrt();
                return v.map(|c| c / n);
            }
        }
    }
    /// A unit quaternion `[x, y, z, w]`, uniform over rotations.
    pub fn unit_quat(&mut self) -> [f32; 4] {
        self.unit()
    }
    pub fn unit_quats(&mut self, n: usize) -> Vec<[f32; 4]> {
        (0..n).map(|_| self.unit()).collect()
    }
    /// Unit vectors, uniform in direction.
    pub fn unit_vec3s(&mut self, n: usize) -> Vec<[f32; 3]> {
        (0..n).map(|_| self.unit()).collect()
    }
    /// Unit quaternions scaled by a random factor in `[0.5, 2)`.
    pub fn scaled_quats(&mut self, n: usize) -> Vec<[f32; 4]> {
        (0..n)
            .map(|_| {
                let s = self.uniform(0.5, 2.0);
                self.unit_quat().map(|c| c * s)
            })
            .collect()
    }
    pub fn scalars(&mut self, n: usize, lo: f32, hi: f32) -> Vec<f32> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
    /// Rows of `K` components, each uniform in `[lo, hi)`.
    pub fn rows<const K: usize>(&mut self, n: usize, lo: f32, hi: f32) -> Vec<[f32; K]> {
        (0..n).map(|_| [0; K].map(|_| self.uniform(lo, hi))).collect()
    }
    pub fn vec2s(&mut self, n: usize, lo: f32, hi: f32) -> Vec<[f32; 2]> {
        self.rows(n, lo, hi)
    }
    pub fn vec3s(&mut self, n: usize, lo: f32, hi: f32) -> Vec<[f32; 3]> {
        self.rows(n, lo, hi)
    }
    /// Euler angles: the outer two uniform in `[−π, π)`, the middle one in `[lo, hi)`.
    pub fn euler_angles(&mut self, n: usize, lo: f32, hi: f32) -> Vec<[f32; 3]> {
        use core::f32::consts::PI;
        (0..n)
            .map(|_| [self.uniform(-PI, PI), self.uniform(lo, hi), self.uniform(-PI, PI)])
            .collect()
    }
    /// Rotation matrices (column-major) of uniformly random rotations, built in f64 so that
    /// they are orthonormal to f32 rounding. Every sign of the trace and every largest
    /// diagonal entry occurs, in no pattern a branch predictor could learn.
    pub fn rotations(&mut self, n: usize) -> Vec<[f32; 9]> {
        (0..n)
            .map(|_| {
                let q = reference::Quat::from_xyzw(self.unit_quat().map(f64::from));
                let cols = q.to_mat3().cast::<f32>().to_cols();
                core::array::from_fn(|i| cols[i / 3][i % 3])
            })
            .collect()
    }
    /// Rotations with every entry moved by up to `eps`: input for orthonormalisation.
    pub fn near_rotations(&mut self, n: usize, eps: f32) -> Vec<[f32; 9]> {
        let mut m = self.rotations(n);
        for e in m.iter_mut().flatten() {
            *e += self.uniform(-eps, eps);
        }
        m
    }
    /// Random entries in `[−2, 2)`: general (non-rigid) matrices or affines.
    pub fn entries<const K: usize>(&mut self, n: usize) -> Vec<[f32; K]> {
        self.rows(n, -2.0, 2.0)
    }
    /// Projective 4×4 matrices (column-major) whose bottom row `(m30, m31, m32, m33)` is
    /// small, small, small, in `[2, 3)`: the `w` of a point in `[−10, 10]³` stays positive.
    pub fn projective(&mut self, n: usize) -> Vec<[f32; 16]> {
        let mut m = self.entries::<16>(n);
        for r in &mut m {
            for i in [3, 7, 11] {
                r[i] *= 0.05;
            }
            r[15] = self.uniform(2.0, 3.0);
        }
        m
    }
}
