//! Procedural content for examples, tests and benchmarks: a branching skeleton of any size in
//! level order, looping clips of swinging joints, and a skinned mesh around the bones. Plain
//! arrays and plain f64 math, so that nothing here depends on the crate it helps to test.

use core::f64::consts::PI;

/// The parent of a root joint.
pub const NO_PARENT: u16 = u16::MAX;

/// A skeleton: parents in level order (roots first, then depth 1, …), names, and the rest
/// pose as TRS rows `[tx, ty, tz, qx, qy, qz, qw, sx, sy, sz]`.
#[derive(Clone, Debug)]
pub struct Skeleton {
    /// Parent of each joint, or [`NO_PARENT`].
    pub parents: Vec<u16>,
    /// Joint names.
    pub names: Vec<String>,
    /// Rest pose, one TRS row per joint.
    pub rest: Vec<[f32; 10]>,
}

/// A clip with keys shared by every joint: `keys[k][j]` is joint `j`'s TRS row at
/// `times[k]`; the last key equals the first so the clip loops.
#[derive(Clone, Debug)]
pub struct Clip {
    /// Key times in seconds, increasing, from 0 to the duration.
    pub times: Vec<f32>,
    /// One TRS row per joint per key.
    pub keys: Vec<Vec<[f32; 10]>>,
}

/// A skinned mesh: positions and normals in the rest pose's model space, up to four joint
/// influences per vertex with weights summing to 1.
#[derive(Clone, Debug)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit vertex normals.
    pub normals: Vec<[f32; 3]>,
    /// Joint indices per vertex.
    pub joints: Vec<[u16; 4]>,
    /// Weights per vertex (sum 1, largest first).
    pub weights: Vec<[f32; 4]>,
}

/// A small deterministic generator (SplitMix64).
#[derive(Clone, Debug)]
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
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
}

/// A creature of `joints` joints (at least 1): a spine from the root, limbs of six joints
/// branching off it, and the rest filled breadth-first with smaller branches (fingers,
/// tails, facial joints). Returned in breadth-first level order.
pub fn skeleton(joints: usize, seed: u64) -> Skeleton {
    let mut rng = Rng(seed);
    let n = joints.max(1);
    // Build depth-first as a tree, then reorder breadth first.
    let mut parent: Vec<Option<usize>> = vec![None];
    let spine = 6.min(n - 1);
    for i in 0..spine {
        parent.push(Some(i));
    }
    let mut attach = 1usize;
    while parent.len() < n {
        // A branch of 2–6 joints hanging from an existing joint.
        let base = if attach <= spine { attach } else { (rng.next_u64() as usize) % parent.len() };
        attach += 1;
        let len = 2 + (rng.next_u64() % 5) as usize;
        let mut p = base;
        for _ in 0..len {
            if parent.len() == n {
                break;
            }
            parent.push(Some(p));
            p = parent.len() - 1;
        }
    }
    // Breadth first: each level's joints grouped by parent, in the parents' order.
    let mut children = vec![Vec::new(); n];
    let mut order: Vec<usize> = Vec::with_capacity(n);
    for (j, p) in parent.iter().enumerate() {
        match p {
            Some(p) => children[*p].push(j),
            None => order.push(j),
        }
    }
    let mut next = 0;
    while next < order.len() {
        let j = order[next];
        order.extend_from_slice(&children[j]);
        next += 1;
    }
    let mut new_index = vec![0usize; n];
    for (new, old) in order.iter().enumerate() {
        new_index[*old] = new;
    }
    let parents =
        order.iter().map(|old| parent[*old].map_or(NO_PARENT, |p| new_index[p] as u16)).collect();
    let names = order.iter().map(|old| format!("joint{old}")).collect();
    let rest = order
        .iter()
        .map(|old| {
            if parent[*old].is_none() {
                return [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0];
            }
            // Bones 5–20 cm long in a random direction, turned a little.
            let len = rng.uniform(0.05, 0.2);
            let dir = unit(&mut rng);
            let q = axis_angle(unit(&mut rng), rng.uniform(-0.5, 0.5));
            [
                (dir[0] * len) as f32,
                (dir[1] * len) as f32,
                (dir[2] * len) as f32,
                q[0] as f32,
                q[1] as f32,
                q[2] as f32,
                q[3] as f32,
                1.0,
                1.0,
                1.0,
            ]
        })
        .collect();
    Skeleton { parents, names, rest }
}

/// A looping clip: every joint swings about its own random axis around its rest rotation,
/// `keys` keys over `duration` seconds (the last key repeats the first).
pub fn clip(skeleton: &Skeleton, keys: usize, duration: f32, seed: u64) -> Clip {
    let mut rng = Rng(seed);
    let keys = keys.max(2);
    let swings: Vec<([f64; 3], f64, f64)> = skeleton
        .rest
        .iter()
        .map(|_| (unit(&mut rng), rng.uniform(0.1, 0.8), rng.uniform(0.0, 2.0 * PI)))
        .collect();
    let times: Vec<f32> = (0..keys).map(|k| duration * k as f32 / (keys - 1) as f32).collect();
    let keys = (0..keys)
        .map(|k| {
            let phase = 2.0 * PI * k as f64 / (keys - 1) as f64;
            skeleton
                .rest
                .iter()
                .zip(&swings)
                .map(|(r, (axis, amp, off))| {
                    let swing = axis_angle(*axis, amp * (phase + off).sin());
                    let rest = [r[3], r[4], r[5], r[6]].map(f64::from);
                    let q = quat_mul(rest, swing);
                    let mut row = *r;
                    for (d, s) in row[3..7].iter_mut().zip(q) {
                        *d = s as f32;
                    }
                    row
                })
                .collect()
        })
        .collect();
    Clip { times, keys }
}

/// The rest pose's model-space transforms as (rotation `[x, y, z, w]`, translation), scale
/// taken as 1.
pub fn rest_models(skeleton: &Skeleton) -> Vec<([f64; 4], [f64; 3])> {
    let mut out: Vec<([f64; 4], [f64; 3])> = Vec::with_capacity(skeleton.rest.len());
    for (j, r) in skeleton.rest.iter().enumerate() {
        let q = [r[3], r[4], r[5], r[6]].map(f64::from);
        let t = [r[0], r[1], r[2]].map(f64::from);
        let m = match skeleton.parents.get(j).copied().filter(|p| *p != NO_PARENT) {
            None => (q, t),
            Some(p) => {
                let (pq, pt) = out[usize::from(p)];
                let rt = rotate(pq, t);
                (quat_mul(pq, q), [pt[0] + rt[0], pt[1] + rt[1], pt[2] + rt[2]])
            }
        };
        out.push(m);
    }
    out
}

/// Inverse bind matrices of the rest pose, column-major 3×4 (`[A | t]`, 12 floats).
pub fn inverse_binds(skeleton: &Skeleton) -> Vec<[f32; 12]> {
    rest_models(skeleton)
        .into_iter()
        .map(|(q, t)| {
            let inv = [-q[0], -q[1], -q[2], q[3]];
            let it = rotate(inv, t);
            let c = |v: [f64; 3]| rotate(inv, v);
            let (x, y, z) = (c([1.0, 0.0, 0.0]), c([0.0, 1.0, 0.0]), c([0.0, 0.0, 1.0]));
            [x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2], -it[0], -it[1], -it[2]]
                .map(|v| v as f32)
        })
        .collect()
}

/// A mesh of `vertices` vertices scattered along the bones of the rest pose, each weighted
/// to its four nearest joints (inverse-distance weights, largest first, summing to 1).
pub fn mesh(skeleton: &Skeleton, vertices: usize, seed: u64) -> Mesh {
    let mut rng = Rng(seed);
    let models = rest_models(skeleton);
    let n = models.len();
    let mut m = Mesh {
        positions: Vec::with_capacity(vertices),
        normals: Vec::with_capacity(vertices),
        joints: Vec::with_capacity(vertices),
        weights: Vec::with_capacity(vertices),
    };
    for _ in 0..vertices {
        let j = (rng.next_u64() as usize) % n;
        let p = skeleton.parents[j];
        let a = models[j].1;
        let b = if p == NO_PARENT { a } else { models[usize::from(p)].1 };
        let s = rng.uniform(0.0, 1.0);
        let normal = unit(&mut rng);
        let r = 0.03;
        let pos = [0, 1, 2].map(|i| a[i] + s * (b[i] - a[i]) + r * normal[i]);
        let mut near: Vec<(f64, usize)> = models
            .iter()
            .enumerate()
            .map(|(k, (_, t))| ((0..3).map(|i| (t[i] - pos[i]).powi(2)).sum::<f64>().sqrt(), k))
            .collect();
        near.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut joints = [0u16; 4];
        let mut w = [0.0f64; 4];
        for (slot, (d, k)) in near.iter().take(4).enumerate() {
            joints[slot] = *k as u16;
            w[slot] = 1.0 / (d + 1e-3);
        }
        let sum: f64 = w.iter().sum();
        m.positions.push(pos.map(|v| v as f32));
        m.normals.push(normal.map(|v| v as f32));
        m.joints.push(joints);
        m.weights.push(w.map(|v| (v / sum) as f32));
    }
    m
}

fn unit(rng: &mut Rng) -> [f64; 3] {
    loop {
        let v = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if n > 0.1 && n <= 1.0 {
            return v.map(|c| c / n);
        }
    }
}

fn axis_angle(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let (s, c) = (angle / 2.0).sin_cos();
    [axis[0] * s, axis[1] * s, axis[2] * s, c]
}

fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
        a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
        a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
        a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2],
    ]
}

fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let u = [q[0], q[1], q[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    };
    let t = cross(u, v).map(|c| 2.0 * c);
    let ut = cross(u, t);
    [0, 1, 2].map(|i| v[i] + q[3] * t[i] + ut[i])
}
