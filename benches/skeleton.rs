//! The skeleton jobs at realistic sizes beside glam 0.34 done the straightforward way, in
//! joints (or vertices) per second.
//!
//! `cargo bench --bench skeleton -- local_to_model/` runs one group.

mod common;

use common::{group, variants, variants_with_fast};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use quatlanes::TrsBuf;
use quatlanes::skeleton::{CrowdLocalToModelJob, LocalToModelJob, Skeleton};
use quatlanes::{AffineBuf, Kernels};
use quatlanes_assets::procedural;
use std::hint::black_box;

/// A pose of `characters` copies of a clip's key `k`, each at its own key, joint-major.
fn crowd_pose(s: &procedural::Skeleton, clip: &procedural::Clip, characters: usize) -> TrsBuf {
    let joints = s.parents.len();
    let mut rows = vec![[0.0f32; 10]; joints * characters];
    for c in 0..characters {
        let key = &clip.keys[c % clip.keys.len()];
        for j in 0..joints {
            rows[j * characters + c] = key[j];
        }
    }
    TrsBuf::from_rows(&rows)
}

fn glam_locals(rows: &[[f32; 10]]) -> Vec<(glam::Vec3, glam::Quat, glam::Vec3)> {
    rows.iter()
        .map(|r| {
            (
                glam::Vec3::new(r[0], r[1], r[2]),
                glam::Quat::from_xyzw(r[3], r[4], r[5], r[6]),
                glam::Vec3::new(r[7], r[8], r[9]),
            )
        })
        .collect()
}

fn local_to_model(c: &mut Criterion) {
    let mut g = group(c, "local_to_model");
    let vars = variants_with_fast();
    for joints in [64usize, 256, 1024] {
        let s = procedural::skeleton(joints, 7);
        let clip = procedural::clip(&s, 16, 1.0, 8);
        let sk = Skeleton::new(&s.parents).unwrap();
        let locals = TrsBuf::from_rows(&clip.keys[3]);
        let mut models = AffineBuf::zeros(joints);
        g.throughput(Throughput::Elements(joints as u64));
        for (label, k) in &vars {
            g.bench_function(BenchmarkId::new(label.as_str(), joints), |b| {
                b.iter(|| {
                    LocalToModelJob::new(&sk, locals.view(), models.view_mut())
                        .run_with(black_box(*k))
                        .unwrap()
                })
            });
        }
        let gl = glam_locals(&clip.keys[3]);
        let mut gm = vec![glam::Affine3A::IDENTITY; joints];
        g.bench_function(BenchmarkId::new("glam", joints), |b| {
            b.iter(|| {
                for (j, (t, r, sc)) in gl.iter().enumerate() {
                    let local = glam::Affine3A::from_scale_rotation_translation(*sc, *r, *t);
                    gm[j] = match s.parents[j] {
                        procedural::NO_PARENT => local,
                        p => gm[usize::from(p)] * local,
                    };
                }
                black_box(&mut gm);
            })
        });
    }
    g.finish();
}

fn crowd_local_to_model(c: &mut Criterion) {
    let mut g = group(c, "crowd_local_to_model");
    let vars = variants();
    let s = procedural::skeleton(64, 7);
    let clip = procedural::clip(&s, 16, 1.0, 8);
    let sk = Skeleton::new(&s.parents).unwrap();
    for characters in [64usize, 1000] {
        let locals = crowd_pose(&s, &clip, characters);
        let mut models = AffineBuf::zeros(64 * characters);
        g.throughput(Throughput::Elements((64 * characters) as u64));
        for (label, k) in &vars {
            g.bench_function(BenchmarkId::new(label.as_str(), characters), |b| {
                b.iter(|| {
                    CrowdLocalToModelJob {
                        skeleton: &sk,
                        characters,
                        locals: locals.view(),
                        models: models.view_mut(),
                    }
                    .run_with(black_box(*k))
                    .unwrap()
                })
            });
        }
        let gl: Vec<_> =
            (0..characters).map(|c| glam_locals(&clip.keys[c % clip.keys.len()])).collect();
        let mut gm = vec![glam::Affine3A::IDENTITY; 64 * characters];
        g.bench_function(BenchmarkId::new("glam", characters), |b| {
            b.iter(|| {
                for (c, locals) in gl.iter().enumerate() {
                    let out = &mut gm[c * 64..(c + 1) * 64];
                    for (j, (t, r, sc)) in locals.iter().enumerate() {
                        let local = glam::Affine3A::from_scale_rotation_translation(*sc, *r, *t);
                        out[j] = match s.parents[j] {
                            procedural::NO_PARENT => local,
                            p => out[usize::from(p)] * local,
                        };
                    }
                }
                black_box(&mut gm);
            })
        });
    }
    let _ = Kernels::new();
    g.finish();
}

criterion_group!(benches, local_to_model, crowd_local_to_model);
criterion_main!(benches);
