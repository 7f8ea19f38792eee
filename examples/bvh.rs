//! World positions of every joint of a BVH motion-capture file, computed with the batched
//! kernels, written as CSV and checked against an f64 reference.
//!
//! ```text
//! cargo run --release --example bvh -- FILE [--frames LIST] --csv OUT.csv
//! ```
//!
//! * `FILE`: a BVH file (parsed by `quatlanes_assets::bvh`: any mix of CRLF and LF, any
//!   rotation channel order per joint, degrees, zero-length bones).
//! * `--frames LIST`: the frames to compute, 0-based, as comma-separated numbers and inclusive
//!   ranges, e.g. `0,5,10-20`; rows come in the list's order (a frame listed twice is written
//!   twice). Default: every frame.
//! * `--csv OUT.csv`: where the rows go: a header `frame,joint,x,y,z`, then for each selected
//!   frame one row per joint (`ROOT` and `JOINT`s, not End Sites) in file order. `frame` is the
//!   frame's index in the file, `joint` the joint's name as the file spells it (quoted as in
//!   RFC 4180 if it holds a comma or a quote), `x,y,z` its world position in the file's units
//!   (for the CMU files, y up), printed as the shortest decimal that reads back as the same
//!   `f32`.
//!
//! How: frames are the SIMD lanes. For each joint, its rotation channels are turned into
//! quaternions for all selected frames at once by `Kernels::euler_to_quat` (BVH rotations
//! apply in the order listed, as intrinsic rotations: `Zrotation Xrotation Yrotation` is the
//! intrinsic `ZXY` convention, `Rz·Rx·Ry`); the local poses `T(OFFSET + position channels) · R`
//! go joint-major into `CrowdLocalToModelJob` with the frames as its "characters", so each
//! joint's world transforms for all frames are computed side by side; the world position is the
//! model transform's translation. Frames are processed in chunks of [`CHUNK`].
//!
//! Check: every row is compared with an f64 reference computed directly from the file:
//! `local = T(OFFSET + position) · R₁(θ₁)·R₂(θ₂)·…` with the `Rx`/`Ry`/`Rz` matrices of
//! `quatlanes::reference` in the listed order, `world = world(parent) · local`. The largest
//! deviation is printed; the example fails if it exceeds [`BOUND`] relative to the largest
//! coordinate.
//!
//! A malformed file, frame list or argument is an error naming the problem (the file and line
//! for the BVH parser's errors), never a panic.

use quatlanes::reference::{self, Mat3, Mat4, Vec3};
use quatlanes::skeleton::{CrowdLocalToModelJob, NO_PARENT, Skeleton};
use quatlanes::{AffineBuf, Axis, EulerOrder, Kernels, QuatBuf, QuatsMut, Trs, Vec3s};
use quatlanes_assets::bvh::{self, Bvh, Joint};
use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Frames per batch: bounds the memory of a long file (and keeps a batch in L2).
const CHUNK: usize = 1024;

/// The largest accepted deviation from the f64 reference, relative to `1 +` the largest
/// absolute reference coordinate.
const BOUND: f64 = 1e-5;

const USAGE: &str = "usage: bvh FILE [--frames LIST] --csv OUT.csv   (LIST like 0,5,10-20)";

/// The command line.
#[derive(Debug)]
struct Args {
    file: PathBuf,
    frames: Option<String>,
    csv: PathBuf,
}

fn parse_args(args: impl IntoIterator<Item = String>) -> Result<Args, String> {
    let (mut file, mut frames, mut csv) = (None, None, None);
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| it.next().ok_or_else(|| format!("{flag} needs a value"));
        match a.as_str() {
            "--frames" => frames = Some(value("--frames")?),
            "--csv" => csv = Some(PathBuf::from(value("--csv")?)),
            "-h" | "--help" => return Err(USAGE.into()),
            s if s.starts_with("--") => return Err(format!("unknown option {s}\n{USAGE}")),
            _ if file.is_some() => return Err(format!("a second input file {a:?}\n{USAGE}")),
            _ => file = Some(PathBuf::from(a)),
        }
    }
    let file = file.ok_or_else(|| format!("no BVH file given\n{USAGE}"))?;
    let csv = csv.ok_or_else(|| format!("--csv OUT.csv is required\n{USAGE}"))?;
    Ok(Args { file, frames, csv })
}

/// The frames of a list like `0,5,10-20` (inclusive ranges), in the list's order, each checked
/// against `frame_count`.
fn parse_frames(list: &str, frame_count: usize) -> Result<Vec<usize>, String> {
    let number = |s: &str| -> Result<usize, String> {
        let s = s.trim();
        let n: usize = s.parse().map_err(|_| {
            format!("--frames: {s:?} is not a frame number (a whole number from 0)")
        })?;
        if n >= frame_count {
            return Err(format!(
                "--frames: frame {n} does not exist (the file has {frame_count} frames, 0 to {})",
                frame_count as i128 - 1
            ));
        }
        Ok(n)
    };
    let mut frames = Vec::new();
    for item in list.split(',') {
        if item.trim().is_empty() {
            return Err(format!("--frames: empty item in {list:?}"));
        }
        match item.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (number(a)?, number(b)?);
                if a > b {
                    return Err(format!("--frames: range {a}-{b} runs backwards"));
                }
                frames.extend(a..=b);
            }
            None => frames.push(number(item)?),
        }
    }
    Ok(frames)
}

/// Reads and parses a BVH file; errors name the file (and the line, from the parser).
fn load(path: &Path) -> Result<Bvh, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    bvh::parse_bytes(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Up to three consecutive rotation channels of a joint, as one Euler rotation: the intrinsic
/// `order` and, per angle, the column of the frame row holding it (`None`: a padding axis with
/// angle 0).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Group {
    order: EulerOrder,
    columns: [Option<usize>; 3],
}

fn axis_of(c: char) -> Axis {
    match c {
        'X' => Axis::X,
        'Y' => Axis::Y,
        _ => Axis::Z,
    }
}

/// A joint's rotation `R = R₁·R₂·…` (its rotation channels in the listed order) as a product
/// of Euler rotations: greedy runs of up to three channels with no axis repeated back to
/// back (a valid Euler sequence, Tait–Bryan or proper), padded with zero-angle axes. The usual
/// three-channel lists (`Zrotation Yrotation Xrotation`) are one group; no rotation channel is
/// no group (the identity).
fn rotation_groups(joint: &Joint) -> Result<Vec<Group>, String> {
    let mut runs: Vec<Vec<(char, usize)>> = Vec::new();
    for (axis, column) in joint.rotation_channels() {
        match runs.last_mut() {
            Some(run) if run.len() < 3 && run.last().is_some_and(|l| l.0 != axis) => {
                run.push((axis, column))
            }
            _ => runs.push(vec![(axis, column)]),
        }
    }
    runs.into_iter()
        .map(|run| {
            let mut axes: Vec<char> = run.iter().map(|r| r.0).collect();
            let mut columns = [None; 3];
            for (c, r) in columns.iter_mut().zip(&run) {
                *c = Some(r.1);
            }
            while axes.len() < 3 {
                let pad = ['X', 'Y', 'Z'].into_iter().find(|a| !axes.contains(a)).unwrap_or('X');
                axes.push(pad);
            }
            let name: String = axes.iter().collect();
            let order = EulerOrder::from_scipy(&name).ok_or_else(|| {
                format!("joint `{}`: no Euler convention for rotation axes {name}", joint.name)
            })?;
            Ok(Group { order, columns })
        })
        .collect()
}

/// The world position of every joint in every frame of `frames`, frame-major
/// (`[i * joints + j]` for `frames[i]`), computed with the batched kernels on `kernels`.
fn world_positions(bvh: &Bvh, frames: &[usize], kernels: Kernels) -> Result<Vec<[f32; 3]>, String> {
    let joints = bvh.joints.len();
    if joints > quatlanes::skeleton::MAX_JOINTS {
        return Err(format!("{joints} joints: more than the {} a skeleton can hold", u16::MAX));
    }
    let parents: Vec<u16> = bvh
        .joints
        .iter()
        .map(|j| j.parent.map_or(NO_PARENT, |p| u16::try_from(p).unwrap_or(NO_PARENT)))
        .collect();
    let skeleton = Skeleton::new(&parents).map_err(|e| format!("BVH hierarchy: {e}"))?;
    let groups: Vec<Vec<Group>> =
        bvh.joints.iter().map(rotation_groups).collect::<Result<_, _>>()?;
    let err = |what: &str, e: quatlanes::Error| format!("{what}: {e}");
    let mut out = Vec::with_capacity(frames.len().saturating_mul(joints));
    for chunk in frames.chunks(CHUNK) {
        let f = chunk.len();
        let n = joints * f;
        // Joint-major local poses: element j * f + i is joint j in frame chunk[i].
        let mut c: [Vec<f32>; 10] = std::array::from_fn(|_| vec![0.0; n]);
        let mut angles: [Vec<f32>; 3] = std::array::from_fn(|_| vec![0.0; f]);
        for (j, gs) in groups.iter().enumerate() {
            let range = j * f..(j + 1) * f;
            for (i, &frame) in chunk.iter().enumerate() {
                let t = bvh.local_translation(j, frame).unwrap_or([f32::NAN; 3]);
                for (k, v) in t.into_iter().enumerate() {
                    c[k][j * f + i] = v;
                }
                for s in &mut c[7..10] {
                    s[j * f + i] = 1.0;
                }
            }
            let [_, _, _, rx, ry, rz, rw, ..] = &mut c;
            let out = [rx, ry, rz, rw].map(|v| v.get_mut(range.clone()).unwrap_or_default());
            joint_rotations(bvh, chunk, gs, &mut angles, kernels, out)?;
        }
        let [tx, ty, tz, rx, ry, rz, rw, sx, sy, sz] = c.each_ref().map(|v| v.as_slice());
        let locals =
            Trs::new(tx, ty, tz, rx, ry, rz, rw, sx, sy, sz).map_err(|e| err("locals", e))?;
        let mut models = AffineBuf::zeros(n);
        CrowdLocalToModelJob {
            skeleton: &skeleton,
            characters: f,
            locals,
            models: models.view_mut(),
        }
        .run_with(kernels)
        .map_err(|e| err("local to model", e))?;
        let m = models.view();
        let (wx, wy, wz) = (m.components()[9], m.components()[10], m.components()[11]);
        for i in 0..f {
            for j in 0..joints {
                let e = j * f + i;
                out.push([wx[e], wy[e], wz[e]]);
            }
        }
    }
    Ok(out)
}

/// One joint's rotation in every frame of `chunk`, into the four component slices `out`
/// (`x y z w`): the identity without rotation channels, else `Kernels::euler_to_quat` per group
/// across the frames and, for several groups, their product `G₁·G₂·…` by `Kernels::quat_mul`.
fn joint_rotations(
    bvh: &Bvh,
    chunk: &[usize],
    groups: &[Group],
    angles: &mut [Vec<f32>; 3],
    kernels: Kernels,
    out: [&mut [f32]; 4],
) -> Result<(), String> {
    let err = |what: &str, e: quatlanes::Error| format!("{what}: {e}");
    let f = chunk.len();
    let mut product: Option<QuatBuf> = None;
    for group in groups {
        // The group's angles for every frame of the chunk, in radians.
        for (a, column) in angles.iter_mut().zip(group.columns) {
            for (v, &frame) in a.iter_mut().zip(chunk) {
                *v = match column {
                    Some(col) => bvh
                        .frame(frame)
                        .and_then(|row| row.get(col))
                        .map_or(f32::NAN, |d| f64::from(*d).to_radians() as f32),
                    None => 0.0,
                };
            }
        }
        let a = Vec3s::new(&angles[0], &angles[1], &angles[2]).map_err(|e| err("angles", e))?;
        if groups.len() == 1 {
            let [x, y, z, w] = out;
            let out = QuatsMut::new(x, y, z, w).map_err(|e| err("rotations", e))?;
            return kernels.euler_to_quat(group.order, a, out).map_err(|e| err("euler", e));
        }
        let mut q = QuatBuf::zeros(f);
        kernels.euler_to_quat(group.order, a, q.view_mut()).map_err(|e| err("euler", e))?;
        product = Some(match product {
            None => q,
            Some(p) => {
                // The product so far, then this group (which applies first).
                let mut next = QuatBuf::zeros(f);
                kernels
                    .quat_mul(p.view(), q.view(), next.view_mut())
                    .map_err(|e| err("quat_mul", e))?;
                next
            }
        });
    }
    match product {
        Some(p) => {
            for (o, c) in out.into_iter().zip(p.view().components()) {
                o.copy_from_slice(c);
            }
        }
        None => {
            let [x, y, z, w] = out;
            for s in [x, y, z] {
                s.fill(0.0);
            }
            w.fill(1.0);
        }
    }
    Ok(())
}

/// The f64 reference: every joint's world position in `frame`, from the file's numbers with
/// the reference path's `Rx`/`Ry`/`Rz` matrices, in the listed channel order.
fn reference_positions(bvh: &Bvh, frame: usize) -> Vec<[f64; 3]> {
    let row = bvh.frame(frame).unwrap_or_default();
    let mut world: Vec<Mat4<f64>> = Vec::with_capacity(bvh.joints.len());
    for joint in &bvh.joints {
        let mut t = joint.offset.map(f64::from);
        let mut r = Mat3::<f64>::identity();
        for (channel, column) in joint.channels.iter().zip(joint.channel_range()) {
            let v = row.get(column).map_or(f64::NAN, |v| f64::from(*v));
            if channel.is_rotation() {
                r = r * reference::rotation_about(axis_of(channel.axis()), v.to_radians());
            } else {
                t[channel.axis_index()] += v;
            }
        }
        let local = reference::affine_from_linear_translation(r, Vec3::from_array(t));
        let w = match joint.parent.and_then(|p| world.get(p)) {
            Some(parent) => *parent * local,
            None => local,
        };
        world.push(w);
    }
    world.iter().map(|w| reference::affine_translation(w).to_array()).collect()
}

/// A CSV field: the text itself, or quoted (RFC 4180) if it holds a comma, a quote or a line
/// break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes the header and one row per frame of `frames` and joint.
fn write_csv(
    w: &mut impl Write,
    bvh: &Bvh,
    frames: &[usize],
    positions: &[[f32; 3]],
) -> std::io::Result<()> {
    writeln!(w, "frame,joint,x,y,z")?;
    let names: Vec<String> = bvh.joints.iter().map(|j| csv_field(&j.name)).collect();
    let mut line = String::new();
    let rows = frames.iter().flat_map(|f| names.iter().map(move |n| (f, n)));
    for ((frame, name), p) in rows.zip(positions) {
        line.clear();
        let _ = writeln!(line, "{frame},{name},{},{},{}", p[0], p[1], p[2]);
        w.write_all(line.as_bytes())?;
    }
    w.flush()
}

/// What a run did.
#[derive(Debug)]
struct Summary {
    joints: usize,
    frames: Vec<usize>,
    positions: Vec<[f32; 3]>,
    /// Largest |Δ| of a coordinate against the f64 reference.
    max_deviation: f64,
    /// Largest |coordinate| of the reference.
    extent: f64,
}

impl Summary {
    fn relative_deviation(&self) -> f64 {
        self.max_deviation / (1.0 + self.extent)
    }
}

/// Loads, computes, checks against the reference and writes the CSV.
fn run(args: &Args, kernels: Kernels) -> Result<Summary, String> {
    let bvh = load(&args.file)?;
    let frames = match &args.frames {
        Some(list) => parse_frames(list, bvh.frame_count)?,
        None => (0..bvh.frame_count).collect(),
    };
    let positions = world_positions(&bvh, &frames, kernels)?;
    let joints = bvh.joints.len();
    let (mut max_deviation, mut extent) = (0.0f64, 0.0f64);
    for (i, &frame) in frames.iter().enumerate() {
        let want = reference_positions(&bvh, frame);
        for (g, w) in positions.get(i * joints..).unwrap_or_default().iter().zip(&want) {
            for (a, b) in g.iter().zip(w) {
                let d = (f64::from(*a) - b).abs();
                // NaN counts as the worst deviation.
                max_deviation = if d.is_nan() { f64::INFINITY } else { max_deviation.max(d) };
                extent = extent.max(b.abs());
            }
        }
    }
    let file = std::fs::File::create(&args.csv)
        .map_err(|e| format!("{}: cannot create: {e}", args.csv.display()))?;
    write_csv(&mut BufWriter::new(file), &bvh, &frames, &positions)
        .map_err(|e| format!("{}: cannot write: {e}", args.csv.display()))?;
    Ok(Summary { joints, frames, positions, max_deviation, extent })
}

fn main() -> ExitCode {
    let args = match parse_args(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("bvh: {e}");
            return ExitCode::FAILURE;
        }
    };
    let kernels = Kernels::new();
    let start = std::time::Instant::now();
    match run(&args, kernels) {
        Ok(s) => {
            println!(
                "bvh: {}: {} joints × {} frames → {} rows in {} ({:.1} ms, backend {})",
                args.file.display(),
                s.joints,
                s.frames.len(),
                s.positions.len(),
                args.csv.display(),
                start.elapsed().as_secs_f64() * 1e3,
                kernels.backend().name()
            );
            let rel = s.relative_deviation();
            let ok = rel <= BOUND;
            println!(
                "  vs the f64 reference (Euler → matrix chain): max |Δ| = {:.2e} file units, \
                 {rel:.2e} relative to 1 + the largest coordinate ({:.1}) ({}, bound {BOUND:.0e})",
                s.max_deviation,
                s.extent,
                if ok { "ok" } else { "TOO LARGE" }
            );
            if ok {
                ExitCode::SUCCESS
            } else {
                eprintln!("bvh: the deviation from the reference exceeds the bound");
                ExitCode::FAILURE
            }
        }
        Err(e) => {
            eprintln!("bvh: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quatlanes::Backend;

    fn data(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/data").join(name)
    }

    /// A fresh temporary path for this test process.
    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("quatlanes-bvh-{}-{name}", std::process::id()))
    }

    /// Runs the example on `file` and returns its summary and the CSV text.
    fn run_on(file: &Path, frames: Option<&str>, tag: &str) -> Result<(Summary, String), String> {
        let csv = temp(&format!("{tag}.csv"));
        let args =
            Args { file: file.to_path_buf(), frames: frames.map(str::to_string), csv: csv.clone() };
        let result = run(&args, Kernels::new());
        let text = std::fs::read_to_string(&csv).unwrap_or_default();
        let _ = std::fs::remove_file(&csv);
        result.map(|s| (s, text))
    }

    /// Runs the example on BVH text written to a temporary file.
    fn run_text(text: &str, tag: &str) -> Result<(Summary, String), String> {
        let file = temp(&format!("{tag}.bvh"));
        std::fs::write(&file, text).unwrap();
        let r = run_on(&file, None, tag);
        let _ = std::fs::remove_file(&file);
        r
    }

    fn parse_csv(text: &str) -> Vec<(usize, String, [f32; 3])> {
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("frame,joint,x,y,z"));
        lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                assert_eq!(f.len(), 5, "row {l:?}");
                let n = |s: &str| s.parse::<f32>().unwrap();
                (f[0].parse().unwrap(), f[1].to_string(), [n(f[2]), n(f[3]), n(f[4])])
            })
            .collect()
    }

    #[test]
    fn real_files_all_frames_match_the_reference() {
        for (name, frames) in [("131_01.bvh", 994), ("131_03.bvh", 1102)] {
            let (s, text) = run_on(&data(name), None, name).unwrap();
            assert_eq!(s.joints, 31, "{name}: ROOT Hips + 30 JOINTs");
            assert_eq!(s.frames.len(), frames);
            let rows = parse_csv(&text);
            assert_eq!(rows.len(), frames * 31);
            // The CSV holds exactly the computed positions, frame-major, joints in file order.
            let bvh = load(&data(name)).unwrap();
            for (k, (frame, joint, p)) in rows.iter().enumerate() {
                assert_eq!(*frame, k / 31);
                assert_eq!(*joint, bvh.joints[k % 31].name);
                assert_eq!(p.map(f32::to_bits), s.positions[k].map(f32::to_bits));
            }
            assert_eq!(rows[0].1, "Hips");
            println!(
                "{name}: max |Δ| vs f64 reference {:.2e} (relative {:.2e})",
                s.max_deviation,
                s.relative_deviation()
            );
            assert!(s.relative_deviation() <= BOUND, "{name}: {}", s.relative_deviation());
            assert!(s.max_deviation > 0.0, "an f32 path that matches f64 exactly is suspicious");
        }
    }

    #[test]
    fn frame_zero_root_is_the_first_channels() {
        let bvh = load(&data("131_01.bvh")).unwrap();
        let row = bvh.frame(0).unwrap();
        let hips = &bvh.joints[0];
        assert_eq!(
            hips.channels[..3],
            [bvh::Channel::Xposition, bvh::Channel::Yposition, bvh::Channel::Zposition]
        );
        let (s, text) = run_on(&data("131_01.bvh"), Some("0"), "root").unwrap();
        let want = [0, 1, 2].map(|k| hips.offset[k] + row[k]);
        assert_eq!(s.positions[0], want);
        assert_eq!(hips.offset, [0.0; 3]);
        assert_eq!(s.positions[0], [row[0], row[1], row[2]]);
        let rows = parse_csv(&text);
        assert_eq!(rows.len(), 31);
        assert_eq!(rows[0], (0, "Hips".to_string(), [row[0], row[1], row[2]]));
    }

    #[test]
    fn bones_keep_their_length_in_every_frame() {
        let bvh = load(&data("131_03.bvh")).unwrap();
        let frames: Vec<usize> = (0..bvh.frame_count).collect();
        let p = world_positions(&bvh, &frames, Kernels::new()).unwrap();
        let joints = bvh.joints.len();
        let mut zero_length = 0;
        for (j, joint) in bvh.joints.iter().enumerate() {
            let Some(parent) = joint.parent else { continue };
            assert!(joint.channels.iter().all(|c| c.is_rotation()), "{}", joint.name);
            let len = joint.offset.map(f64::from).iter().map(|x| x * x).sum::<f64>().sqrt();
            zero_length += usize::from(len == 0.0);
            let mut moved = 0.0f64;
            for f in 0..frames.len() {
                let (a, b) = (p[f * joints + j], p[f * joints + parent]);
                let d = (0..3).map(|k| f64::from(a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
                assert!(
                    (d - len).abs() <= 1e-4 * (1.0 + len),
                    "{} frame {f}: bone length {d}, offset length {len}",
                    joint.name
                );
                let a0 = p[j];
                moved =
                    moved.max((0..3).map(|k| f64::from(a[k] - a0[k]).abs()).fold(0.0, f64::max));
            }
            assert!(moved > 0.1, "{} never moves", joint.name);
        }
        assert_eq!(zero_length, 10, "the zero-length bones the data README lists");
    }

    #[test]
    fn every_backend_gives_the_same_bits() {
        let bvh = load(&data("131_03.bvh")).unwrap();
        // 37 frames: a partial SIMD chunk on every backend.
        let frames: Vec<usize> = (100..137).collect();
        let scalar =
            world_positions(&bvh, &frames, Kernels::with_backend(Backend::Scalar).unwrap())
                .unwrap();
        for b in Backend::available() {
            let got = world_positions(&bvh, &frames, Kernels::with_backend(b).unwrap()).unwrap();
            let bits =
                |v: &[[f32; 3]]| v.iter().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&scalar), "{}", b.name());
        }
    }

    #[test]
    fn frame_lists() {
        assert_eq!(
            parse_frames("0,5,10-20", 100).unwrap(),
            [0, 5].into_iter().chain(10..=20).collect::<Vec<_>>()
        );
        assert_eq!(parse_frames(" 3 , 1-2 ,3", 4).unwrap(), [3, 1, 2, 3]);
        assert_eq!(parse_frames("7-7", 8).unwrap(), [7]);
        for (list, words) in [
            ("5-2", &["5-2", "backwards"][..]),
            ("abc", &["\"abc\"", "not a frame number"]),
            ("", &["empty item"]),
            ("1,,2", &["empty item"]),
            ("100", &["frame 100", "100 frames"]),
            ("0-100", &["frame 100"]),
            ("-3", &["\"\"", "not a frame number"]),
            ("1.5", &["\"1.5\""]),
        ] {
            let e = parse_frames(list, 100).unwrap_err();
            for w in words {
                assert!(e.contains(w), "{list:?}: {e:?} does not mention {w:?}");
            }
        }
        // Selected frames reach the CSV in the list's order.
        let (s, text) = run_on(&data("131_01.bvh"), Some("993,0-1"), "list").unwrap();
        assert_eq!(s.frames, [993, 0, 1]);
        let frames: Vec<usize> = parse_csv(&text).iter().map(|r| r.0).collect();
        assert_eq!(frames.len(), 93);
        assert!(frames[..31].iter().all(|&f| f == 993) && frames[31..62].iter().all(|&f| f == 0));
    }

    /// A parent with one rotation channel list and a child one unit along z.
    fn two_joints(channels: &str, values: &str) -> String {
        format!(
            "HIERARCHY\nROOT A\n{{\n OFFSET 0 0 0\n CHANNELS 3 {channels}\n JOINT B\n {{\n  OFFSET 0 0 1\n  \
             CHANNELS 3 Zrotation Yrotation Xrotation\n  End Site\n  {{\n   OFFSET 0 0 1\n  }}\n }}\n}}\n\
             MOTION\nFrames: 1\nFrame Time: 0.01\n{values} 0 0 0\n"
        )
    }

    #[test]
    fn rotation_orders_by_hand() {
        // Intrinsic, in the listed order: Zrotation Xrotation Yrotation (z, x, y) = (0, 90, 90)
        // is Rx(90°)·Ry(90°): Ry takes +z to +x, Rx keeps +x.
        let (s, _) =
            run_text(&two_joints("Zrotation Xrotation Yrotation", "0 90 90"), "zxy").unwrap();
        let b = s.positions[1];
        assert!((b[0] - 1.0).abs() < 1e-6 && b[1].abs() < 1e-6 && b[2].abs() < 1e-6, "{b:?}");
        // Zrotation Yrotation Xrotation (z, y, x) = (0, 90, 90) is Ry(90°)·Rx(90°): Rx takes +z
        // to −y, Ry keeps −y.
        let (s, _) =
            run_text(&two_joints("Zrotation Yrotation Xrotation", "0 90 90"), "zyx").unwrap();
        let b = s.positions[1];
        assert!(b[0].abs() < 1e-6 && (b[1] + 1.0).abs() < 1e-6 && b[2].abs() < 1e-6, "{b:?}");
        // Rz(90°) alone: positive about z turns +x to +y; the child (on +z) stays put, its own
        // rotation does not move it.
        let (s, _) = run_text(&two_joints("Xrotation Zrotation Yrotation", "0 90 0"), "z").unwrap();
        let b = s.positions[1];
        assert!(b[0].abs() < 1e-6 && b[1].abs() < 1e-6 && (b[2] - 1.0).abs() < 1e-6, "{b:?}");
        // Xrotation +90° takes +z to −y (right-hand rule).
        let (s, _) = run_text(&two_joints("Xrotation Zrotation Yrotation", "90 0 0"), "x").unwrap();
        let b = s.positions[1];
        assert!(b[0].abs() < 1e-6 && (b[1] + 1.0).abs() < 1e-6 && b[2].abs() < 1e-6, "{b:?}");
    }

    #[test]
    fn line_endings_do_not_matter() {
        let text = std::fs::read_to_string(data("131_01.bvh")).unwrap();
        let bare_lf = text.match_indices('\n').filter(|(i, _)| !text[..*i].ends_with('\r')).count();
        assert!(text.contains("\r\n") && bare_lf > 0, "the file mixes CRLF and LF");
        let lf = text.replace("\r\n", "\n");
        let crlf = lf.replace('\n', "\r\n");
        let (a, csv_a) = run_on(&data("131_01.bvh"), Some("0-40"), "mixed").unwrap();
        for (t, tag) in [(lf, "lf"), (crlf, "crlf")] {
            let file = temp(&format!("{tag}.bvh"));
            std::fs::write(&file, &t).unwrap();
            let (b, csv_b) = run_on(&file, Some("0-40"), tag).unwrap();
            let _ = std::fs::remove_file(&file);
            assert_eq!(a.positions, b.positions, "{tag}");
            assert_eq!(csv_a, csv_b, "{tag}");
        }
    }

    #[test]
    fn unusual_channel_lists_match_the_reference() {
        // Position channels on a non-root joint, one and two rotation channels, a proper Euler
        // run (X Y X), a repeated axis back to back, more than three rotations, no channels.
        let text = "HIERARCHY\nROOT R\n{\n OFFSET 1 2 3\n CHANNELS 6 Zrotation Xposition Yrotation Yposition Xrotation Zposition\n \
                    JOINT A\n {\n  OFFSET 0 4 0\n  CHANNELS 1 Yrotation\n  JOINT B\n  {\n   OFFSET 3 0 0\n   \
                    CHANNELS 2 Xrotation Zrotation\n   JOINT C\n   {\n    OFFSET 0 0 2\n    \
                    CHANNELS 4 Xrotation Yrotation Xrotation Zrotation\n    JOINT D\n    {\n     OFFSET 1 1 1\n     \
                    CHANNELS 5 Xposition Zrotation Zrotation Yrotation Yposition\n     JOINT E\n     {\n      \
                    OFFSET 0 1 0\n      CHANNELS 0\n      End Site\n      {\n       OFFSET 0 1 0\n      }\n     }\n    }\n   }\n  }\n }\n}\n\
                    MOTION\nFrames: 3\nFrame Time: 0.1\n";
        let mut text = text.to_string();
        let mut x = 0.37f64;
        for _ in 0..3 {
            for _ in 0..(6 + 1 + 2 + 4 + 5) {
                x = (x * 97.31 + 0.123).fract();
                text.push_str(&format!("{} ", (x * 360.0 - 180.0) as f32));
            }
            text.push('\n');
        }
        let bvh = bvh::parse(&text).unwrap();
        let groups: Vec<usize> =
            bvh.joints.iter().map(|j| rotation_groups(j).unwrap().len()).collect();
        assert_eq!(groups, [1, 1, 1, 2, 2, 0]);
        let (s, _) = run_text(&text, "unusual").unwrap();
        assert!(s.relative_deviation() < 1e-6, "{}", s.relative_deviation());
        assert_eq!(s.positions.len(), 18);
    }

    #[test]
    fn malformed_input_is_an_error_naming_the_problem() {
        let good = two_joints("Zrotation Yrotation Xrotation", "0 0 0");
        let cases = [
            (
                good.replace("CHANNELS 3 Zrotation Y", "CHANNELS 2 Zrotation Y"),
                vec!["line 5", "CHANNELS"],
            ),
            (good.replace("CHANNELS 3 Zrotation Y", "CHANNELS 4 Zrotation Y"), vec!["line"]),
            (good.replace("Xrotation\n JOINT", "Wrotation\n JOINT"), vec!["line 5", "Wrotation"]),
            (good.replace("0 0 0 0 0 0\n", "0 0 abc 0 0 0\n"), vec!["line 19", "abc"]),
            (good.replace("0 0 0 0 0 0\n", "0 0 0 0 0\n"), vec!["line 19"]),
            (good.replace("Frames: 1", "Frames: x"), vec!["line 17", "Frames"]),
            (good[..good.len() / 2].to_string(), vec!["line"]),
            (String::new(), vec!["line 1"]),
        ];
        for (i, (text, words)) in cases.iter().enumerate() {
            let tag = format!("bad{i}");
            let file = temp(&format!("{tag}.bvh"));
            let e = run_text(text, &tag).unwrap_err();
            assert!(e.contains(&*file.display().to_string()), "{e:?} does not name the file");
            println!("case {i}: {e}");
            for w in words {
                assert!(e.contains(w), "case {i}: {e:?} does not mention {w:?}");
            }
        }
        let missing = temp("does-not-exist.bvh");
        let e = run_on(&missing, None, "missing").unwrap_err();
        assert!(e.contains("does-not-exist.bvh") && e.contains("cannot read"), "{e}");
        // Truncated real files, anywhere: an error, never a panic.
        let bytes = std::fs::read(data("131_01.bvh")).unwrap();
        for cut in [10, 1000, 3000, bytes.len() / 2, bytes.len() - 7] {
            assert!(bvh::parse_bytes(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        // The frame list is checked against the file.
        let e = run_on(&data("131_01.bvh"), Some("994"), "past").unwrap_err();
        assert!(e.contains("frame 994"), "{e}");
        // Arguments.
        let args = |v: &[&str]| parse_args(v.iter().map(|s| s.to_string()));
        assert!(args(&["a.bvh"]).unwrap_err().contains("--csv"));
        assert!(args(&["--csv", "o.csv"]).unwrap_err().contains("no BVH file"));
        assert!(args(&["a.bvh", "--csv"]).unwrap_err().contains("--csv needs a value"));
        assert!(args(&["a.bvh", "--bogus"]).unwrap_err().contains("--bogus"));
        let a = args(&["a.bvh", "--frames", "1-3", "--csv", "o.csv"]).unwrap();
        assert_eq!(
            (a.file, a.frames.as_deref(), a.csv),
            ("a.bvh".into(), Some("1-3"), "o.csv".into())
        );
    }

    /// A flat BVH hierarchy of `joints` joints (a ROOT with position channels and
    /// `joints − 1` channel-less children one unit apart on x), one frame.
    fn flat(joints: usize) -> String {
        let mut s = String::from(
            "HIERARCHY\nROOT R\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n",
        );
        for j in 1..joints {
            s.push_str(&format!(" JOINT J{j}\n {{\n  OFFSET {j} 0 0\n }}\n"));
        }
        s.push_str("}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 2\n");
        s
    }

    /// Skeleton joint indices are `u16` with 65 535 meaning "no parent": a file of 65 536
    /// joints is an error saying so (the loader takes it, the skeleton cannot), 65 535 run.
    #[test]
    fn more_than_65535_joints_is_an_error() {
        let e = run_text(&flat(65_536), "too-many").unwrap_err();
        assert!(e.contains("65536 joints: more than the 65535 a skeleton can hold"), "{e}");
        let (s, text) = run_text(&flat(65_535), "most").unwrap();
        assert_eq!(s.joints, 65_535);
        assert_eq!(s.positions.len(), 65_535);
        assert_eq!(s.positions[65_534], [65_534.0, 0.0, 2.0]);
        assert_eq!(text.lines().count(), 1 + 65_535);
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("LeftHand"), "LeftHand");
        assert_eq!(csv_field("Left Hand"), "Left Hand");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    }
}
