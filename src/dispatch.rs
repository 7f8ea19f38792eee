//! Layer 4: picks the backend once, caches it, and runs kernels on it.
//!
//! [`Kernels`] is the handle every public batched operation hangs off: it names a backend
//! and a precision [`Mode`]. [`Kernels::new`] takes the best backend this CPU runs (detected
//! once through `cpufeatures`, which needs no std, and skipped entirely when the build's
//! target features already guarantee the backend); [`Kernels::with_backend`] forces one, as
//! tests and benchmarks do.

// No reachable panic in the public entry points (issue 5): these lints prove it.
#![deny(clippy::panic, clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use crate::Error;
use crate::lanes::{self, Exact, Fast, Precision, Simd, WithSimd};
use core::marker::PhantomData;
use core::sync::atomic::{AtomicU8, Ordering};

/// A SIMD backend: an instruction set and its lane count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Plain scalar `f32`, one lane; every target. The model the others match bit for bit.
    Scalar,
    /// x86-64 SSE2, 4 lanes; every x86-64 CPU.
    Sse2,
    /// x86-64 AVX2 with FMA, 8 lanes; detected at run time.
    Avx2,
    /// x86-64 AVX-512F, 16 lanes; detected at run time.
    Avx512,
    /// aarch64 NEON, 4 lanes; every aarch64 CPU.
    Neon,
    /// wasm32 simd128, 4 lanes; builds with `-C target-feature=+simd128`.
    Simd128,
}

impl Backend {
    /// Every backend, narrowest first.
    pub const ALL: [Backend; 6] = [
        Backend::Scalar,
        Backend::Sse2,
        Backend::Neon,
        Backend::Simd128,
        Backend::Avx2,
        Backend::Avx512,
    ];

    /// Lanes per vector.
    pub const fn lanes(self) -> usize {
        match self {
            Backend::Scalar => 1,
            Backend::Sse2 | Backend::Neon | Backend::Simd128 => 4,
            Backend::Avx2 => 8,
            Backend::Avx512 => 16,
        }
    }

    /// A short lower-case name (`"avx512"`).
    pub const fn name(self) -> &'static str {
        match self {
            Backend::Scalar => "scalar",
            Backend::Sse2 => "sse2",
            Backend::Avx2 => "avx2",
            Backend::Avx512 => "avx512",
            Backend::Neon => "neon",
            Backend::Simd128 => "simd128",
        }
    }

    /// True if this CPU (and build) can run the backend.
    pub fn is_available(self) -> bool {
        match self {
            Backend::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Backend::Sse2 => lanes::Sse2::new().is_some(),
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2 => lanes::Avx2::new().is_some(),
            #[cfg(target_arch = "x86_64")]
            Backend::Avx512 => lanes::Avx512::new().is_some(),
            #[cfg(target_arch = "aarch64")]
            Backend::Neon => lanes::Neon::new().is_some(),
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            Backend::Simd128 => lanes::Simd128::new().is_some(),
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }

    /// The backends this CPU runs, narrowest first (the scalar one is always there).
    pub fn available() -> impl Iterator<Item = Backend> {
        Backend::ALL.into_iter().filter(|b| b.is_available())
    }

    /// The widest backend this CPU runs, detected on the first call and cached.
    pub fn best() -> Backend {
        static BEST: AtomicU8 = AtomicU8::new(u8::MAX);
        let cached = BEST.load(Ordering::Relaxed);
        if let Some(b) = Backend::ALL.get(usize::from(cached)) {
            return *b;
        }
        let best = Backend::available().last().unwrap_or(Backend::Scalar);
        let index = Backend::ALL.iter().position(|b| *b == best).unwrap_or(0);
        BEST.store(index as u8, Ordering::Relaxed);
        best
    }
}

/// How kernels trade reproducibility against speed. Chosen at the call site, never by a
/// Cargo feature, so that one crate's choice cannot change another's results.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Mode {
    /// The default: every backend gives bit-identical results for the same finite input
    /// (no FMA, correctly rounded square root and division, the crate's own polynomials).
    #[default]
    Deterministic,
    /// FMA and refined hardware estimates where the backend has them; within each kernel's
    /// stated error bound of the reference, but the bits may differ between ISAs.
    Fast,
}

/// The handle for batched operations: a backend and a precision mode.
///
/// ```
/// use quatlanes::{Backend, Kernels, Mode};
/// let k = Kernels::new(); // best backend, deterministic
/// assert!(k.backend().is_available());
/// let scalar = Kernels::with_backend(Backend::Scalar).unwrap().mode(Mode::Fast);
/// assert_eq!(scalar.backend(), Backend::Scalar);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Kernels {
    backend: Backend,
    mode: Mode,
}

impl Default for Kernels {
    fn default() -> Self {
        Kernels::new()
    }
}

impl Kernels {
    /// The best backend this CPU runs, in the deterministic mode.
    pub fn new() -> Kernels {
        Kernels { backend: Backend::best(), mode: Mode::Deterministic }
    }

    /// A forced backend, or [`Error::BackendUnavailable`] if this CPU or build cannot run it.
    pub fn with_backend(backend: Backend) -> Result<Kernels, Error> {
        if backend.is_available() {
            Ok(Kernels { backend, mode: Mode::Deterministic })
        } else {
            Err(Error::BackendUnavailable { backend: backend.name() })
        }
    }

    /// The same backend in another mode.
    pub fn mode(self, mode: Mode) -> Kernels {
        Kernels { mode, ..self }
    }

    /// The backend kernels run on.
    pub fn backend(self) -> Backend {
        self.backend
    }

    /// The precision mode.
    pub fn precision(self) -> Mode {
        self.mode
    }

    /// Runs a kernel on this handle's backend and mode.
    #[inline]
    pub(crate) fn run<K: Kernel>(self, k: K) -> K::Output {
        match self.mode {
            Mode::Deterministic => self.run_in::<K, Exact>(k),
            Mode::Fast => self.run_in::<K, Fast>(k),
        }
    }

    #[inline]
    fn run_in<K: Kernel, P: Precision>(self, k: K) -> K::Output {
        let w = InMode::<K, P>(k, PhantomData);
        match self.backend {
            #[cfg(target_arch = "x86_64")]
            Backend::Sse2 => {
                if let Some(s) = lanes::Sse2::new() {
                    return s.vectorize(w);
                }
            }
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2 => {
                if let Some(s) = lanes::Avx2::new() {
                    return s.vectorize(w);
                }
            }
            #[cfg(target_arch = "x86_64")]
            Backend::Avx512 => {
                if let Some(s) = lanes::Avx512::new() {
                    return s.vectorize(w);
                }
            }
            #[cfg(target_arch = "aarch64")]
            Backend::Neon => {
                if let Some(s) = lanes::Neon::new() {
                    return s.vectorize(w);
                }
            }
            #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
            Backend::Simd128 => {
                if let Some(s) = lanes::Simd128::new() {
                    return s.vectorize(w);
                }
            }
            _ => {}
        }
        // A `Kernels` only names an available backend, so this is the scalar one.
        lanes::Scalar.vectorize(w)
    }
}

/// A batched operation written once over the backend and the precision.
pub(crate) trait Kernel {
    /// What it returns.
    type Output;
    /// The body; `#[inline(always)]` so that it compiles inside the backend's
    /// target-feature function.
    fn run<S: Simd, P: Precision>(self, s: S) -> Self::Output;
}

struct InMode<K, P>(K, PhantomData<P>);

impl<K: Kernel, P: Precision> WithSimd for InMode<K, P> {
    type Output = K::Output;
    #[inline(always)]
    fn with_simd<S: Simd>(self, s: S) -> K::Output {
        self.0.run::<S, P>(s)
    }
}
