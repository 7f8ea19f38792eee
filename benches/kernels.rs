//! The batched kernels against the reference path, every backend, the dispatched handle,
//! glam 0.34's AoS types in a plain loop and ultraviolet's `…x8` wide types, at
//! N ∈ {64, 1024, 4096, 65536}, in elements per second; a plain copy of the same bytes is
//! measured beside each kernel as its memory floor.
//!
//! `cargo bench --bench kernels -- quat_mul/` runs one group.

mod common;

use common::{Rng, SIZES, bench_copy_floor, bench_variants, group, variants, variants_with_fast};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use quatlanes::QuatBuf;
use quatlanes::reference::Quat;
use std::hint::black_box;
use ultraviolet::{Rotor3x8, f32x8};

fn ref_quats(rows: &[[f32; 4]]) -> Vec<Quat<f32>> {
    rows.iter().map(|r| Quat::from_xyzw(*r)).collect()
}

fn glam_quats(rows: &[[f32; 4]]) -> Vec<glam::Quat> {
    rows.iter().map(|r| glam::Quat::from_array(*r)).collect()
}

/// Packs quaternions eight at a time into ultraviolet's wide rotors (scalar part `w`,
/// bivector `xy = z`, `xz = −y`, `yz = x`, its convention for the same rotation).
fn uv_rotors(rows: &[[f32; 4]]) -> Vec<Rotor3x8> {
    rows.chunks_exact(8)
        .map(|c| {
            let lane = |f: fn(&[f32; 4]) -> f32| {
                f32x8::from(core::array::from_fn::<f32, 8, _>(|i| f(&c[i])))
            };
            Rotor3x8::new(
                lane(|q| q[3]),
                ultraviolet::Bivec3x8::new(lane(|q| q[2]), lane(|q| -q[1]), lane(|q| q[0])),
            )
        })
        .collect()
}

fn quat_mul(c: &mut Criterion) {
    let mut g = group(c, "quat_mul");
    let mut rng = Rng(1);
    let vars = variants();
    for n in SIZES {
        let (ra, rb) = (rng.unit_quats(n), rng.unit_quats(n));
        let (a, b) = (QuatBuf::from_rows(&ra), QuatBuf::from_rows(&rb));
        let mut out = QuatBuf::zeros(n);
        bench_variants(&mut g, n, &vars, |k| {
            k.quat_mul(a.view(), b.view(), out.view_mut()).unwrap()
        });
        let (qa, qb) = (ref_quats(&ra), ref_quats(&rb));
        let mut qo = vec![Quat::identity(); n];
        g.bench_function(BenchmarkId::new("reference", n), |bch| {
            bch.iter(|| {
                for ((o, a), b) in qo.iter_mut().zip(&qa).zip(&qb) {
                    *o = *a * *b;
                }
                black_box(&mut qo);
            })
        });
        let (ga, gb) = (glam_quats(&ra), glam_quats(&rb));
        let mut go = vec![glam::Quat::IDENTITY; n];
        g.bench_function(BenchmarkId::new("glam", n), |bch| {
            bch.iter(|| {
                for ((o, a), b) in go.iter_mut().zip(&ga).zip(&gb) {
                    *o = *a * *b;
                }
                black_box(&mut go);
            })
        });
        let (ua, ub) = (uv_rotors(&ra), uv_rotors(&rb));
        let mut uo = ua.clone();
        g.bench_function(BenchmarkId::new("ultraviolet-x8", n), |bch| {
            bch.iter(|| {
                for ((o, a), b) in uo.iter_mut().zip(&ua).zip(&ub) {
                    *o = *a * *b;
                }
                black_box(&mut uo);
            })
        });
        bench_copy_floor(&mut g, n, 32, 16);
    }
    g.finish();
}

fn quat_normalize(c: &mut Criterion) {
    let mut g = group(c, "quat_normalize");
    let mut rng = Rng(2);
    let vars = variants_with_fast();
    for n in SIZES {
        let rows: Vec<[f32; 4]> =
            rng.unit_quats(n).into_iter().map(|q| q.map(|c| c * 1.7)).collect();
        let a = QuatBuf::from_rows(&rows);
        let mut out = QuatBuf::zeros(n);
        bench_variants(&mut g, n, &vars, |k| k.quat_normalize(a.view(), out.view_mut()).unwrap());
        let qa = ref_quats(&rows);
        let mut qo = vec![Quat::identity(); n];
        g.bench_function(BenchmarkId::new("reference", n), |bch| {
            bch.iter(|| {
                for (o, a) in qo.iter_mut().zip(&qa) {
                    *o = a.normalize();
                }
                black_box(&mut qo);
            })
        });
        let ga = glam_quats(&rows);
        let mut go = vec![glam::Quat::IDENTITY; n];
        g.bench_function(BenchmarkId::new("glam", n), |bch| {
            bch.iter(|| {
                for (o, a) in go.iter_mut().zip(&ga) {
                    *o = a.normalize();
                }
                black_box(&mut go);
            })
        });
        let ua = uv_rotors(&rows);
        let mut uo = ua.clone();
        g.bench_function(BenchmarkId::new("ultraviolet-x8", n), |bch| {
            bch.iter(|| {
                for (o, a) in uo.iter_mut().zip(&ua) {
                    *o = a.normalized();
                }
                black_box(&mut uo);
            })
        });
        bench_copy_floor(&mut g, n, 16, 16);
    }
    g.finish();
}

criterion_group!(benches, quat_mul, quat_normalize);
criterion_main!(benches);
