//! Rotation converter: CSV rows on stdin, CSV rows on stdout, batch by batch through the
//! dispatched kernels.
//!
//! ```text
//! cargo run --release --example convert -- --from REP --to REP [--degrees]
//! printf '0,0,0.7071068,0.7071068\n' | cargo run --release -q --example convert -- \
//!     --from quat --to euler:XYZ --degrees            # prints 0,0,90
//! ```
//!
//! One row is one rotation: its numbers separated by commas (spaces around them allowed), no
//! header. REP is one of
//!
//! | REP          | fields | meaning                                                     |
//! |--------------|--------|-------------------------------------------------------------|
//! | `quat`       | 4      | `x, y, z, w` (glam's and scipy's order); normalised on input |
//! | `matrix`     | 9      | the 3×3 rotation matrix, row by row                          |
//! | `rotvec`     | 3      | rotation vector `θ·u` (shortest on output: `θ ∈ [0, π]`)     |
//! | `axis-angle` | 4      | `x, y, z, θ`; any non-zero axis length; `θ ∈ [0, π]` on output |
//! | `euler:SEQ`  | 3      | Euler angles, scipy's names: `XYZ` intrinsic, `xyz` extrinsic |
//!
//! SEQ is any of the 12 sequences (`xyz xzy yxz yzx zxy zyx xyx xzx yxy yzy zxz zyz`) in
//! lower case (extrinsic, `xyz` = `Rz(c)·Ry(b)·Rx(a)`) or upper case (intrinsic, `XYZ` =
//! `Rx(a)·Ry(b)·Rz(c)`): scipy's `Rotation.from_euler`/`as_euler` meaning. `--degrees`
//! applies to Euler angles, the axis-angle angle and the rotation vector (scaled as a whole,
//! like scipy's `from_rotvec(degrees=True)`); otherwise radians.
//!
//! Every conversion goes through the quaternion (REP → quat → REP) with the batched kernels
//! of `Kernels::new()`. Output numbers are the shortest decimal that reads back to the same
//! `f32` (Rust's `{}`; `{:e}` for magnitudes below 1e-4 or from 1e9, also shortest).
//!
//! Errors: a malformed row (wrong field count, a field that is not a number, an empty line
//! before more rows, invalid UTF-8) stops the run with `convert: line N: …` on stderr and
//! exit status 1. Batches are written only once every row of theirs has parsed, so the output
//! is then the complete rows of the batches before the bad one, never a partial row. Bad
//! arguments print the usage on stderr, exit status 2. Empty lines at the very end are ignored.
//!
//! Numbers: `nan`, `inf` and `-inf` are read (any case) and pass through the kernels'
//! documented NaN-in/NaN-out rules: a NaN or infinite component gives NaN in every output
//! field that depends on it (an infinite quaternion component or matrix entry gives NaN, an
//! infinite angle NaN). The zero quaternion gives NaN (it has no direction), a zero axis the
//! identity. A matrix is not checked for orthogonality: the quaternion of a slightly
//! non-orthogonal one is normalised (scipy's `from_matrix` does the same). At gimbal lock the
//! third Euler angle is 0 and the first carries the whole rotation (as scipy); a warning on
//! stderr counts such rows.

use quatlanes::{EulerOrder, Kernels, Mat3s, Mat3sMut, Quats, QuatsMut, Vec3s, Vec3sMut};
use std::fmt::Write as _;
use std::io::{self, BufRead, Write};
use std::process::ExitCode;

/// Rows per batch: 4096 rows fill L2 with room to spare and amortise the dispatch.
const BATCH: usize = 4096;

/// Longest field quoted back in an error message.
const QUOTE_MAX: usize = 40;

const USAGE: &str = "\
usage: convert --from REP --to REP [--degrees]
  Reads CSV rows on stdin (one rotation per row, no header), writes CSV on stdout.
  REP: quat        x,y,z,w
       matrix      9 values, row-major
       rotvec      x,y,z  (angle times unit axis)
       axis-angle  x,y,z,angle
       euler:SEQ   3 angles; SEQ as in scipy: XYZ intrinsic, xyz extrinsic,
                   any of xyz xzy yxz yzx zxy zyx xyx xzx yxy yzy zxz zyz
  --degrees  Euler angles, the axis-angle angle and the rotation vector in degrees";

// ---------------------------------------------------------------------------------------
// Representations and arguments

/// A rotation representation, one CSV row each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Rep {
    Quat,
    Matrix,
    Rotvec,
    AxisAngle,
    Euler(EulerOrder),
}

impl Rep {
    fn parse(name: &str) -> Option<Rep> {
        match name {
            "quat" => Some(Rep::Quat),
            "matrix" => Some(Rep::Matrix),
            "rotvec" => Some(Rep::Rotvec),
            "axis-angle" => Some(Rep::AxisAngle),
            _ => name.strip_prefix("euler:").and_then(EulerOrder::from_scipy).map(Rep::Euler),
        }
    }

    /// Numbers per row.
    fn width(self) -> usize {
        match self {
            Rep::Quat | Rep::AxisAngle => 4,
            Rep::Matrix => 9,
            Rep::Rotvec | Rep::Euler(_) => 3,
        }
    }

    /// What a row holds, for error messages.
    fn fields(self) -> &'static str {
        match self {
            Rep::Quat => "x,y,z,w",
            Rep::Matrix => "a 3x3 matrix row by row",
            Rep::Rotvec => "x,y,z",
            Rep::AxisAngle => "x,y,z,angle",
            Rep::Euler(_) => "three angles",
        }
    }

    /// True if CSV field `k` is an angle (or, for `rotvec`, angle-scaled), which
    /// `--degrees` converts.
    fn is_angle(self, k: usize) -> bool {
        match self {
            Rep::Quat | Rep::Matrix => false,
            Rep::Rotvec | Rep::Euler(_) => true,
            Rep::AxisAngle => k == 3,
        }
    }

    /// The SoA component that holds CSV field `k`. A matrix row is row-major (`m00 m01 m02
    /// m10 …`), `Mat3s` column-major (`m00 m10 m20 m01 …`): field `3r + c` is component
    /// `3c + r`. Everything else is in order.
    fn slot(self, k: usize) -> usize {
        match self {
            Rep::Matrix => (k % 3) * 3 + k / 3,
            _ => k,
        }
    }
}

/// What the command line asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Options {
    from: Rep,
    to: Rep,
    degrees: bool,
}

/// The outcome of reading the arguments.
#[derive(Debug, PartialEq, Eq)]
enum Command {
    Run(Options),
    Help,
}

fn parse_args<I: IntoIterator<Item = String>>(args: I) -> Result<Command, String> {
    let (mut from, mut to, mut degrees) = (None, None, false);
    let mut it = args.into_iter();
    while let Some(flag) = it.next() {
        let slot = match flag.as_str() {
            "--from" => &mut from,
            "--to" => &mut to,
            "--degrees" if !degrees => {
                degrees = true;
                continue;
            }
            "--degrees" => return Err("--degrees given twice".into()),
            "-h" | "--help" => return Ok(Command::Help),
            _ => return Err(format!("unknown argument {}", quote(&flag))),
        };
        if slot.is_some() {
            return Err(format!("{flag} given twice"));
        }
        let name = it.next().ok_or_else(|| format!("{flag} needs a representation"))?;
        *slot = Some(
            Rep::parse(&name)
                .ok_or_else(|| format!("{flag}: unknown representation {}", quote(&name)))?,
        );
    }
    match (from, to) {
        (Some(from), Some(to)) => Ok(Command::Run(Options { from, to, degrees })),
        (None, _) => Err("--from is required".into()),
        (_, None) => Err("--to is required".into()),
    }
}

/// `s` in quotes, cut to [`QUOTE_MAX`] characters.
fn quote(s: &str) -> String {
    match s.char_indices().nth(QUOTE_MAX) {
        Some((cut, _)) => format!("{:?}…", &s[..cut]),
        None => format!("{s:?}"),
    }
}

// ---------------------------------------------------------------------------------------
// Rows: parsing and printing

/// Reads one CSV row of `rep` (already stripped of its line ending) in CSV field order, or
/// says what is wrong with it.
fn parse_row(text: &str, rep: Rep) -> Result<[f32; 9], String> {
    let width = rep.width();
    let count = text.split(',').count();
    if count != width {
        return Err(format!("expected {width} numbers ({}), found {count} fields", rep.fields()));
    }
    let mut row = [0.0f32; 9];
    for (k, (v, field)) in row.iter_mut().zip(text.split(',')).enumerate() {
        let field = field.trim();
        *v = field
            .parse()
            .map_err(|_| format!("field {} is not a number: {}", k + 1, quote(field)))?;
    }
    Ok(row)
}

/// Appends `v` in the shortest form that reads back to the same `f32`: `{}` in the usual
/// range, `{:e}` (also shortest) where `{}` would print long runs of zeros.
fn push_f32(out: &mut String, v: f32) {
    let a = v.abs();
    // Writing to a String cannot fail.
    let _ = if a == 0.0 || !a.is_finite() || (1e-4..1e9).contains(&a) {
        write!(out, "{v}")
    } else {
        write!(out, "{v:e}")
    };
}

/// Degrees → radians with one rounding (through f64).
fn to_radians(v: f32) -> f32 {
    f64::from(v).to_radians() as f32
}

/// Radians → degrees with one rounding (through f64).
fn to_degrees(v: f32) -> f32 {
    f64::from(v).to_degrees() as f32
}

// ---------------------------------------------------------------------------------------
// One batch through the kernels

/// The batch buffers, in SoA form, reused from batch to batch.
struct Converter {
    k: Kernels,
    opts: Options,
    /// The parsed rows, one column per SoA component of `from` (matrices column-major).
    input: [Vec<f32>; 9],
    /// The quaternions every conversion goes through.
    quat: [Vec<f32>; 4],
    /// Quaternions flipped to `w ≥ 0` (axis-angle output).
    flipped: [Vec<f32>; 4],
    /// The results, one column per SoA component of `to` (unused for `to = quat`).
    output: [Vec<f32>; 9],
    gimbal: Vec<bool>,
    /// The input line of each row of the batch (for warnings).
    lines: Vec<u64>,
    /// Rows at gimbal lock so far, and the first one's line.
    locked: u64,
    first_locked: Option<u64>,
}

impl Converter {
    fn new(k: Kernels, opts: Options) -> Converter {
        Converter {
            k,
            opts,
            input: Default::default(),
            quat: Default::default(),
            flipped: Default::default(),
            output: Default::default(),
            gimbal: Vec::new(),
            lines: Vec::new(),
            locked: 0,
            first_locked: None,
        }
    }

    fn len(&self) -> usize {
        self.lines.len()
    }

    fn clear(&mut self) {
        self.input.iter_mut().for_each(Vec::clear);
        self.lines.clear();
    }

    /// Adds a parsed row (CSV field order), angles converted to radians.
    fn push(&mut self, row: &[f32; 9], line: u64) {
        let rep = self.opts.from;
        for (k, &v) in row.iter().enumerate().take(rep.width()) {
            let v = if self.opts.degrees && rep.is_angle(k) { to_radians(v) } else { v };
            self.input[rep.slot(k)].push(v);
        }
        self.lines.push(line);
    }

    /// `from` → quaternion → `to`, for every row of the batch.
    fn convert(&mut self) -> Result<(), quatlanes::Error> {
        let n = self.len();
        for c in self.quat.iter_mut().chain(&mut self.output).chain(&mut self.flipped) {
            c.resize(n, 0.0);
        }
        self.gimbal.resize(n, false);
        self.decode()?;
        self.encode()?;
        if matches!(self.opts.to, Rep::Euler(_)) {
            for (&locked, &line) in self.gimbal.iter().zip(&self.lines) {
                if locked {
                    self.locked += 1;
                    self.first_locked.get_or_insert(line);
                }
            }
        }
        Ok(())
    }

    /// `from` → quaternion.
    fn decode(&mut self) -> Result<(), quatlanes::Error> {
        let k = self.k;
        let [a, b, c, d, e, f, g, h, i] = &self.input;
        let [x, y, z, w] = &mut self.quat;
        let q = QuatsMut::new(x, y, z, w)?;
        match self.opts.from {
            Rep::Quat => k.quat_normalize(Quats::new(a, b, c, d)?, q),
            Rep::Matrix => k.mat3_to_quat(Mat3s::new(a, b, c, d, e, f, g, h, i)?, q),
            Rep::Rotvec => k.rotvec_to_quat(Vec3s::new(a, b, c)?, q),
            Rep::AxisAngle => k.axis_angle_to_quat(Vec3s::new(a, b, c)?, d, q),
            Rep::Euler(order) => k.euler_to_quat(order, Vec3s::new(a, b, c)?, q),
        }
    }

    /// Quaternion → `to`.
    fn encode(&mut self) -> Result<(), quatlanes::Error> {
        let k = self.k;
        let [x, y, z, w] = &self.quat;
        let q = Quats::new(x, y, z, w)?;
        let [a, b, c, d, e, f, g, h, i] = &mut self.output;
        match self.opts.to {
            Rep::Quat => Ok(()),
            Rep::Matrix => k.quat_to_mat3(q, Mat3sMut::new(a, b, c, d, e, f, g, h, i)?),
            Rep::Rotvec => k.quat_to_rotvec(q, Vec3sMut::new(a, b, c)?),
            Rep::AxisAngle => {
                // The kernel's angle is in [0, 2π]; from w ≥ 0 it is in [0, π] (w = −0 is
                // flipped too, else the identity would come out as a turn by 2π).
                let [fx, fy, fz, fw] = &mut self.flipped;
                for r in 0..x.len() {
                    let s = if w[r].is_sign_negative() { -1.0 } else { 1.0 };
                    (fx[r], fy[r], fz[r], fw[r]) = (s * x[r], s * y[r], s * z[r], s * w[r]);
                }
                let flipped = Quats::new(fx, fy, fz, fw)?;
                k.quat_to_axis_angle(flipped, Vec3sMut::new(a, b, c)?, d)
            }
            Rep::Euler(order) => {
                k.quat_to_euler(order, q, Vec3sMut::new(a, b, c)?, &mut self.gimbal)
            }
        }
    }

    /// Appends the batch's rows as CSV to `out`.
    fn write_rows(&self, out: &mut String) {
        let rep = self.opts.to;
        let cols = if rep == Rep::Quat { &self.quat[..] } else { &self.output[..] };
        // The columns in CSV field order, each with whether `--degrees` converts it.
        let fields: Vec<(&[f32], bool)> = (0..rep.width())
            .map(|k| (&cols[rep.slot(k)][..], self.opts.degrees && rep.is_angle(k)))
            .collect();
        for r in 0..self.len() {
            for (k, &(col, degrees)) in fields.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                push_f32(out, if degrees { to_degrees(col[r]) } else { col[r] });
            }
            out.push('\n');
        }
    }
}

// ---------------------------------------------------------------------------------------
// The run

/// Why a run stopped early.
#[derive(Debug)]
enum Failure {
    /// A malformed row (1-based line number).
    Input { line: u64, message: String },
    /// Reading or writing failed.
    Io(io::Error),
    /// A batch view was inconsistent (a bug: the buffers are sized together).
    Kernel(quatlanes::Error),
}

impl From<io::Error> for Failure {
    fn from(e: io::Error) -> Failure {
        Failure::Io(e)
    }
}

impl From<quatlanes::Error> for Failure {
    fn from(e: quatlanes::Error) -> Failure {
        Failure::Kernel(e)
    }
}

/// Converts every row of `input` to `output` in batches of `batch` rows (at least 1),
/// writing a batch only once all of its rows have parsed; warnings go to `warn`.
fn run(
    k: Kernels,
    opts: Options,
    batch: usize,
    mut input: impl BufRead,
    mut output: impl Write,
    mut warn: impl Write,
) -> Result<(), Failure> {
    let batch = batch.max(1);
    let mut conv = Converter::new(k, opts);
    let mut bytes = Vec::new();
    let mut text = String::new();
    let mut line = 0u64;
    // The first of a run of blank lines: an error only if another row follows.
    let mut blank: Option<u64> = None;
    let mut eof = false;
    while !eof {
        conv.clear();
        while conv.len() < batch {
            bytes.clear();
            if input.read_until(b'\n', &mut bytes)? == 0 {
                eof = true;
                break;
            }
            line += 1;
            let Ok(row) = std::str::from_utf8(&bytes) else {
                return Err(Failure::Input { line, message: "not valid UTF-8".into() });
            };
            let row = row.trim_end_matches(['\n', '\r']);
            if row.trim().is_empty() {
                blank.get_or_insert(line);
                continue;
            }
            if let Some(line) = blank {
                return Err(Failure::Input { line, message: "empty line".into() });
            }
            let values =
                parse_row(row, opts.from).map_err(|message| Failure::Input { line, message })?;
            conv.push(&values, line);
        }
        if conv.len() > 0 {
            conv.convert()?;
            text.clear();
            conv.write_rows(&mut text);
            output.write_all(text.as_bytes())?;
            output.flush()?;
        }
    }
    if let Some(first) = conv.first_locked {
        let n = conv.locked;
        writeln!(
            warn,
            "convert: warning: {n} row{} at gimbal lock (first on line {first}): third angle set to 0",
            if n == 1 { "" } else { "s" }
        )?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let opts = match parse_args(std::env::args().skip(1)) {
        Ok(Command::Run(opts)) => opts,
        Ok(Command::Help) => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(message) => {
            eprintln!("convert: {message}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let result =
        run(Kernels::new(), opts, BATCH, io::stdin().lock(), io::stdout().lock(), io::stderr());
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A closed pipe (`| head`) is the reader's choice, not an error.
        Err(Failure::Io(e)) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(Failure::Input { line, message }) => {
            eprintln!("convert: line {line}: {message}");
            ExitCode::FAILURE
        }
        Err(Failure::Io(e)) => {
            eprintln!("convert: {e}");
            ExitCode::FAILURE
        }
        Err(Failure::Kernel(e)) => {
            eprintln!("convert: internal error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quatlanes::reference::{Mat3, rotation_x, rotation_y, rotation_z};
    use quatlanes::{Backend, Frame};
    use std::f64::consts::FRAC_1_SQRT_2;

    /// A small deterministic generator (xorshift64*).
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }
        /// Uniform in [lo, hi).
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn opts(from: &str, to: &str, degrees: bool) -> Options {
        let mut args = vec!["--from".to_string(), from.into(), "--to".into(), to.into()];
        if degrees {
            args.push("--degrees".into());
        }
        match parse_args(args) {
            Ok(Command::Run(o)) => o,
            other => panic!("{from} -> {to}: {other:?}"),
        }
    }

    /// Runs the converter on `input`: the result, stdout and stderr.
    fn convert_with(
        k: Kernels,
        o: Options,
        batch: usize,
        input: &str,
    ) -> (Result<(), Failure>, String, String) {
        let (mut out, mut warn) = (Vec::new(), Vec::new());
        let r = run(k, o, batch, input.as_bytes(), &mut out, &mut warn);
        (r, String::from_utf8(out).unwrap(), String::from_utf8(warn).unwrap())
    }

    fn convert(o: Options, batch: usize, input: &str) -> (Result<(), Failure>, String, String) {
        convert_with(Kernels::new(), o, batch, input)
    }

    /// Converts `input`, which must succeed, and returns the output rows.
    fn ok_rows(o: Options, input: &str) -> Vec<Vec<f32>> {
        let (r, out, _) = convert(o, BATCH, input);
        assert!(r.is_ok(), "{o:?}: {r:?}");
        parse_output(&out)
    }

    fn parse_output(out: &str) -> Vec<Vec<f32>> {
        assert!(out.is_empty() || out.ends_with('\n'), "partial row in {out:?}");
        out.lines().map(|l| l.split(',').map(|f| f.parse().unwrap()).collect()).collect()
    }

    fn csv(rows: &[Vec<f32>]) -> String {
        let mut s = String::new();
        for row in rows {
            for (k, &v) in row.iter().enumerate() {
                if k > 0 {
                    s.push(',');
                }
                push_f32(&mut s, v);
            }
            s.push('\n');
        }
        s
    }

    fn max_diff(a: &[f32], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter().zip(b).map(|(&x, &y)| (f64::from(x) - y).abs()).fold(0.0, f64::max)
    }

    /// Distance between quaternions as rotations: `q` and `−q` are the same.
    fn quat_dist(a: &[f32], b: &[f64]) -> f64 {
        let neg: Vec<f64> = b.iter().map(|v| -v).collect();
        max_diff(a, b).min(max_diff(a, &neg))
    }

    /// Random unit quaternions plus the awkward ones: identity, its negative, turns by π
    /// (w = 0), and gimbal-lock rotations of the XYZ and ZXZ families.
    fn test_quats(n: usize) -> Vec<Vec<f32>> {
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let mut qs = vec![
            vec![0.0, 0.0, 0.0, 1.0],
            vec![0.0, 0.0, 0.0, -1.0],
            vec![1.0, 0.0, 0.0, 0.0],
            vec![0.0, 1.0, 0.0, 0.0],
            vec![0.0, 0.0, 1.0, 0.0],
            vec![0.0, h, 0.0, h],
            vec![0.0, -h, 0.0, h],
            vec![0.5, 0.5, 0.5, 0.5],
            vec![0.0, 0.0, h, -h],
        ];
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        while qs.len() < n {
            let q: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm > 0.1 && norm <= 1.0 {
                qs.push(q.iter().map(|v| (v / norm) as f32).collect());
            }
        }
        qs
    }

    /// Every scipy Euler name: the 12 sequences (no neighbour repeated) in both cases.
    fn scipy_names() -> Vec<String> {
        let mut names = Vec::new();
        for a in ['x', 'y', 'z'] {
            for b in ['x', 'y', 'z'] {
                for c in ['x', 'y', 'z'] {
                    if a != b && b != c {
                        let s: String = [a, b, c].iter().collect();
                        names.push(s.clone());
                        names.push(s.to_uppercase());
                    }
                }
            }
        }
        names
    }

    /// scipy's definition, written from the name alone: `R_a(α)` per letter; lower case
    /// (extrinsic) multiplies left to right in reverse, upper case (intrinsic) in order.
    fn scipy_matrix(name: &str, angles: [f64; 3]) -> Mat3<f64> {
        let r = |axis: char, t: f64| match axis.to_ascii_lowercase() {
            'x' => rotation_x(t),
            'y' => rotation_y(t),
            _ => rotation_z(t),
        };
        let ch: Vec<char> = name.chars().collect();
        let [m0, m1, m2] = [0, 1, 2].map(|i| r(ch[i], angles[i]));
        if name.chars().all(|c| c.is_ascii_lowercase()) { m2 * m1 * m0 } else { m0 * m1 * m2 }
    }

    fn row_major(m: &Mat3<f64>) -> Vec<f64> {
        m.m.iter().flatten().copied().collect()
    }

    // --- arguments -------------------------------------------------------------------

    #[test]
    fn representations_parse() {
        assert_eq!(Rep::parse("quat"), Some(Rep::Quat));
        assert_eq!(Rep::parse("matrix"), Some(Rep::Matrix));
        assert_eq!(Rep::parse("rotvec"), Some(Rep::Rotvec));
        assert_eq!(Rep::parse("axis-angle"), Some(Rep::AxisAngle));
        for bad in [
            "",
            "Quat",
            "quaternion",
            "euler",
            "euler:",
            "euler:xy",
            "euler:xyzx",
            "axis_angle",
            " quat",
        ] {
            assert_eq!(Rep::parse(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn the_24_euler_names_and_no_others() {
        let names = scipy_names();
        assert_eq!(names.len(), 24);
        let mut orders = Vec::new();
        for name in &names {
            let Some(Rep::Euler(order)) = Rep::parse(&format!("euler:{name}")) else {
                panic!("euler:{name} rejected");
            };
            let frame = if name.chars().all(|c| c.is_ascii_lowercase()) {
                Frame::Extrinsic
            } else {
                Frame::Intrinsic
            };
            assert_eq!(order.frame, frame, "{name}");
            assert_eq!(order.sequence.name(), name.to_uppercase(), "{name}");
            assert_eq!(order.scipy_name(), name, "{name}");
            orders.push(order);
        }
        // All distinct, and together every convention of the crate.
        for o in EulerOrder::ALL {
            assert_eq!(orders.iter().filter(|&&p| p == o).count(), 1, "{o}");
        }
        // Of all 216 three-letter strings over xyzXYZ, exactly the 24 are accepted: mixed
        // case and repeated neighbours are not.
        let letters = ['x', 'y', 'z', 'X', 'Y', 'Z'];
        let mut accepted = 0;
        for a in letters {
            for b in letters {
                for c in letters {
                    let s: String = [a, b, c].iter().collect();
                    if Rep::parse(&format!("euler:{s}")).is_some() {
                        assert!(names.contains(&s), "{s} accepted");
                        accepted += 1;
                    }
                }
            }
        }
        assert_eq!(accepted, 24);
    }

    #[test]
    fn arguments() {
        let args = |s: &str| parse_args(s.split_whitespace().map(String::from));
        assert_eq!(
            args("--from quat --to euler:ZYX --degrees"),
            Ok(Command::Run(Options {
                from: Rep::Quat,
                to: Rep::Euler(EulerOrder::from_scipy("ZYX").unwrap()),
                degrees: true
            }))
        );
        assert_eq!(
            args("--degrees --to quat --from matrix"),
            Ok(Command::Run(Options { from: Rep::Matrix, to: Rep::Quat, degrees: true }))
        );
        assert_eq!(args("--from quat --help"), Ok(Command::Help));
        for (bad, says) in [
            ("", "--from is required"),
            ("--from quat", "--to is required"),
            ("--to quat", "--from is required"),
            ("--from quat --to", "--to needs a representation"),
            ("--from quat --to quat --from quat", "--from given twice"),
            ("--from quat --to quat --degrees --degrees", "--degrees given twice"),
            ("--from quat --to euler:xYz", "unknown representation \"euler:xYz\""),
            ("--from quat --to quat -x", "unknown argument \"-x\""),
        ] {
            match args(bad) {
                Err(m) => assert!(m.contains(says), "{bad:?}: {m}"),
                ok => panic!("{bad:?} accepted: {ok:?}"),
            }
        }
    }

    // --- rows --------------------------------------------------------------------------

    #[test]
    fn rows_parse() {
        assert_eq!(
            parse_row("1,-2.5, 3e2 ,\t0.25", Rep::Quat).unwrap()[..4],
            [1.0, -2.5, 300.0, 0.25]
        );
        let m = parse_row("1,2,3,4,5,6,7,8,9", Rep::Matrix).unwrap();
        assert_eq!(m, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        let r = parse_row("nan,inf,-Infinity", Rep::Rotvec).unwrap();
        assert!(r[0].is_nan() && r[1] == f32::INFINITY && r[2] == f32::NEG_INFINITY);
        for (bad, says) in [
            ("1,2,3", "expected 4 numbers (x,y,z,w), found 3 fields"),
            ("1,2,3,4,5", "found 5 fields"),
            ("1,2,x,4", "field 3 is not a number: \"x\""),
            ("1,,3,4", "field 2 is not a number: \"\""),
            ("1;2;3;4", "found 1 fields"),
            ("1,2,3,4,", "found 5 fields"),
            ("0x1,2,3,4", "field 1 is not a number"),
        ] {
            match parse_row(bad, Rep::Quat) {
                Err(m) => assert!(m.contains(says), "{bad:?}: {m}"),
                Ok(r) => panic!("{bad:?} parsed as {r:?}"),
            }
        }
        // Long fields are cut in the message.
        let long = format!("1,2,3,{}", "9".repeat(50) + "x");
        let m = parse_row(&long, Rep::Quat).unwrap_err();
        assert!(m.len() < 100 && m.ends_with("…"), "{m}");
    }

    #[test]
    fn printed_f32_reads_back_to_the_same_bits() {
        let mut rng = Rng(12345);
        let specials = [
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            0.1,
            f32::MIN_POSITIVE,
            1e-45,
            f32::MAX,
            f32::MIN,
            1e-4,
            9.999999e-5,
            1e9,
            999999940.0,
            f32::EPSILON,
            std::f32::consts::PI,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        let randoms = (0..200_000).map(|_| f32::from_bits(rng.next_u64() as u32));
        for v in specials.into_iter().chain(randoms) {
            let mut s = String::new();
            push_f32(&mut s, v);
            let back: f32 = s.parse().unwrap();
            if v.is_nan() {
                assert!(back.is_nan(), "{s}");
            } else {
                assert_eq!(back.to_bits(), v.to_bits(), "{v:?} printed as {s}");
            }
            assert!(s.len() <= 15, "{v:?} printed as {s}");
        }
        let show = |v: f32| {
            let mut s = String::new();
            push_f32(&mut s, v);
            s
        };
        assert_eq!(show(0.1), "0.1");
        assert_eq!(show(90.0), "90");
        assert_eq!(show(-0.0), "-0");
        assert_eq!(show(4.371139e-8), "4.371139e-8");
        assert_eq!(show(f32::NAN), "NaN");
        assert_eq!(show(f32::NEG_INFINITY), "-inf");
    }

    // --- conversions -------------------------------------------------------------------

    /// quat → REP → quat, for every REP, in radians and degrees, in batches that leave tails:
    /// the same rotation within 1e-6 per component (up to sign).
    #[test]
    fn every_rep_round_trips() {
        let qs = test_quats(3000);
        let input = csv(&qs);
        let mut reps: Vec<String> =
            ["quat", "matrix", "rotvec", "axis-angle"].map(String::from).to_vec();
        reps.extend(scipy_names().iter().map(|n| format!("euler:{n}")));
        for rep in &reps {
            for degrees in [false, true] {
                for batch in [BATCH, 7] {
                    let (r, there, _) = convert(opts("quat", rep, degrees), batch, &input);
                    assert!(r.is_ok(), "{rep}: {r:?}");
                    let (r, back, _) = convert(opts(rep, "quat", degrees), batch, &there);
                    assert!(r.is_ok(), "{rep}: {r:?}");
                    let back = parse_output(&back);
                    assert_eq!(back.len(), qs.len());
                    let mut worst = (0.0, 0);
                    for (i, (q, b)) in qs.iter().zip(&back).enumerate() {
                        let d = quat_dist(b, &q.iter().map(|&v| f64::from(v)).collect::<Vec<_>>());
                        if d > worst.0 {
                            worst = (d, i);
                        }
                    }
                    assert!(
                        worst.0 <= 1e-6,
                        "{rep} degrees={degrees}: {} at {:?} -> {:?}",
                        worst.0,
                        qs[worst.1],
                        back[worst.1]
                    );
                }
            }
        }
    }

    /// Every Euler name means what scipy's definition says, in both directions: the matrix
    /// (row-major) of random angles matches the product of `Rx`, `Ry`, `Rz` built from the
    /// letters, and angles extracted from that matrix rebuild it.
    #[test]
    fn euler_names_follow_scipy() {
        let mut rng = Rng(777);
        for name in scipy_names() {
            let proper = name.as_bytes()[0] == name.as_bytes()[2];
            let angles: Vec<[f64; 3]> = (0..200)
                .map(|_| {
                    let pi = std::f64::consts::PI;
                    let mid =
                        if proper { rng.uniform(0.05, pi - 0.05) } else { rng.uniform(-1.5, 1.5) };
                    [rng.uniform(-pi, pi), mid, rng.uniform(-pi, pi)]
                })
                .collect();
            let rows: Vec<Vec<f32>> =
                angles.iter().map(|a| a.iter().map(|&v| v as f32).collect()).collect();
            let got = ok_rows(opts(&format!("euler:{name}"), "matrix", false), &csv(&rows));
            for (g, (row, a)) in got.iter().zip(rows.iter().zip(&angles)) {
                let exact = [0, 1, 2].map(|i| f64::from(row[i]));
                let want = row_major(&scipy_matrix(&name, exact));
                assert!(max_diff(g, &want) <= 2e-6, "{name} {a:?}: {g:?} vs {want:?}");
            }
            // Back: matrix → angles → the same matrix, angles in scipy's ranges.
            let back = ok_rows(opts("matrix", &format!("euler:{name}"), false), &csv(&got));
            for (b, g) in back.iter().zip(&got) {
                let pi = std::f32::consts::PI;
                let mid_ok =
                    if proper { (0.0..=pi).contains(&b[1]) } else { b[1].abs() <= pi / 2.0 };
                assert!(mid_ok && b[0].abs() <= pi && b[2].abs() <= pi, "{name}: {b:?}");
                let m = row_major(&scipy_matrix(&name, [0, 1, 2].map(|i| f64::from(b[i]))));
                assert!(max_diff(g, &m) <= 3e-6, "{name}: {g:?} -> {b:?}");
            }
        }
    }

    /// Values printed by scipy 1.17.1 (`scipy.spatial.transform.Rotation`).
    #[test]
    fn scipy_known_values() {
        // from_euler('xyz', [90, 0, 0], degrees=True) is Rx(90°).
        let q = ok_rows(opts("euler:xyz", "quat", true), "90,0,0\n");
        assert!(quat_dist(&q[0], &[FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2]) < 1e-6, "{q:?}");
        let m = ok_rows(opts("euler:xyz", "matrix", true), "90,0,0\n");
        assert!(max_diff(&m[0], &[1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0]) < 1e-6, "{m:?}");
        // from_euler('XYZ', [10, 20, 30], degrees=True).as_matrix() = Rx·Ry·Rz.
        let m = ok_rows(opts("euler:XYZ", "matrix", true), "10,20,30\n");
        let want = [
            0.8137976813493737,
            -0.46984631039295416,
            0.3420201433256686,
            0.5438381424823255,
            0.8231729446455008,
            -0.1631759111665348,
            -0.2048741287028621,
            0.3187957775971678,
            0.9254165783983233,
        ];
        assert!(max_diff(&m[0], &want) < 1e-6, "{m:?}");
        // from_euler('xyz', [10, 20, 30], degrees=True).as_matrix() = Rz·Ry·Rx.
        let m = ok_rows(opts("euler:xyz", "matrix", true), "10,20,30\n");
        let want = [
            0.8137976813493736,
            -0.44096961052988237,
            0.37852230636979245,
            0.4698463103929541,
            0.8825641192593854,
            0.018028311236297265,
            -0.34202014332566866,
            0.1631759111665348,
            0.9254165783983233,
        ];
        assert!(max_diff(&m[0], &want) < 1e-6, "{m:?}");
        let q = ok_rows(opts("euler:zxz", "quat", true), "30,40,50\n");
        assert!(
            quat_dist(
                &q[0],
                &[0.33682408883346515, 0.05939117461388474, 0.6040227735550537, 0.7198463103929542]
            ) < 1e-6,
            "{q:?}"
        );
        let q = ok_rows(opts("euler:YZY", "quat", true), "-70,120,15\n");
        assert!(
            quat_dist(
                &q[0],
                &[
                    -0.5850782823431647,
                    -0.23087430661751698,
                    0.6385009033121032,
                    0.44350541658911097
                ]
            ) < 1e-6,
            "{q:?}"
        );
        // from_rotvec([10, 20, 30], degrees=True).as_quat()
        let q = ok_rows(opts("rotvec", "quat", true), "10,20,30\n");
        assert!(
            quat_dist(
                &q[0],
                &[0.0857240396843734, 0.1714480793687468, 0.25717211905312015, 0.9471638962094616]
            ) < 1e-6,
            "{q:?}"
        );

        // r = from_quat([0.1, 0.2, 0.3, 0.9]) (normalised by scipy, and here).
        let r = "0.1,0.2,0.3,0.9\n";
        let q = ok_rows(opts("quat", "quat", false), r);
        assert!(
            quat_dist(
                &q[0],
                &[0.10259783520851541, 0.20519567041703082, 0.3077935056255462, 0.9233805168766387]
            ) < 1e-6
        );
        let m = ok_rows(opts("quat", "matrix", false), r);
        let want = [
            0.7263157894736842,
            -0.5263157894736842,
            0.4421052631578947,
            0.6105263157894737,
            0.7894736842105263,
            -0.06315789473684214,
            -0.31578947368421056,
            0.3157894736842105,
            0.8947368421052632,
        ];
        assert!(max_diff(&m[0], &want) < 1e-6, "{m:?}");
        for (rep, want) in [
            ("euler:zyx", [35.92850242282284, 26.23828254432893, 4.037710620977123]),
            ("euler:ZYX", [40.049727765708255, 18.40848017058584, 19.44003482817619]),
            ("euler:XZX", [-27.349875780069883, 43.421583660783384, 40.030259271889705]),
            ("euler:yxy", [84.0938588862295, 37.86364636173036, -59.03624346792648]),
            ("rotvec", [12.06662909875113, 24.13325819750226, 36.19988729625339]),
        ] {
            let got = ok_rows(opts("quat", rep, true), r);
            assert!(max_diff(&got[0], &want) < 1e-4, "{rep}: {got:?}");
        }
        let got = ok_rows(opts("quat", "rotvec", false), r);
        assert!(
            max_diff(&got[0], &[0.21060240739016323, 0.42120481478032645, 0.6318072221704896])
                < 1e-6
        );
        // Gimbal lock: from_euler('xyz', [10, 90, 20], degrees=True).as_euler('xyz',
        // degrees=True) = [-10, 90, 0] with a warning; same for the proper 'ZXZ' at 0.
        let (res, out, warn) =
            convert(opts("euler:xyz", "euler:xyz", true), BATCH, "1,2,3\n10,90,20\n");
        assert!(res.is_ok());
        let got = parse_output(&out);
        assert!(max_diff(&got[1], &[-10.0, 90.0, 0.0]) < 1e-3, "{got:?}");
        assert!(got[1][2] == 0.0);
        assert!(warn.contains("1 row at gimbal lock (first on line 2)"), "{warn}");
        let got = ok_rows(opts("euler:ZXZ", "euler:ZXZ", true), "10,0,20\n");
        assert!(max_diff(&got[0], &[30.0, 0.0, 0.0]) < 1e-4, "{got:?}");
    }

    /// The CSV matrix is row-major: Rz(90°) has `-1` in its first row.
    #[test]
    fn matrix_rows_are_rows() {
        let (h, h64) = (std::f32::consts::FRAC_1_SQRT_2, FRAC_1_SQRT_2);
        let m = ok_rows(opts("quat", "matrix", false), &format!("0,0,{h},{h}\n"));
        assert!(max_diff(&m[0], &[0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]) < 1e-6, "{m:?}");
        let q = ok_rows(opts("matrix", "quat", false), "0,-1,0,1,0,0,0,0,1\n");
        // +90° about +z, not −90° (which the transposed reading would give).
        assert!(quat_dist(&q[0], &[0.0, 0.0, h64, h64]) < 1e-6, "{q:?}");
        assert!(q[0][2] * q[0][3] > 0.0);
    }

    /// Axis-angle output: angle in [0, π], axis +x for the identity.
    #[test]
    fn axis_angle_output_is_canonical() {
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let input = format!("0,0,0,1\n0,0,0,-1\n0,0,-0,-0\n0,0,{h},{h}\n0,0,-{h},-{h}\n");
        let got = ok_rows(opts("quat", "axis-angle", true), &input.replace("-0\n", "-1\n"));
        assert_eq!(got[0], [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(got[1][3], 0.0);
        for row in &got[3..] {
            assert!(max_diff(row, &[0.0, 0.0, 1.0, 90.0]) < 1e-4, "{row:?}");
        }
        // Unnormalised axis, angle in degrees.
        let q = ok_rows(opts("axis-angle", "quat", true), "0,0,5,180\n0,0,0,45\n");
        assert!(quat_dist(&q[0], &[0.0, 0.0, 1.0, 0.0]) < 1e-6, "{q:?}");
        assert!(quat_dist(&q[1], &[0.0, 0.0, 0.0, 1.0]) < 1e-6, "zero axis: {q:?}");
    }

    /// Every backend this CPU runs prints the same bytes (the deterministic mode).
    #[test]
    fn every_backend_prints_the_same() {
        let input = csv(&test_quats(200));
        for to in ["matrix", "rotvec", "axis-angle", "euler:ZYX", "euler:zxz"] {
            let o = opts("quat", to, false);
            let (_, want, _) =
                convert_with(Kernels::with_backend(Backend::Scalar).unwrap(), o, 13, &input);
            for b in Backend::available() {
                let (r, got, _) = convert_with(Kernels::with_backend(b).unwrap(), o, 13, &input);
                assert!(r.is_ok());
                assert_eq!(got, want, "{to} on {}", b.name());
            }
        }
    }

    // --- bad input ---------------------------------------------------------------------

    fn failure(o: Options, batch: usize, input: &[u8]) -> (u64, String, String) {
        let mut out = Vec::new();
        match run(Kernels::new(), o, batch, input, &mut out, io::sink()) {
            Err(Failure::Input { line, message }) => {
                (line, message, String::from_utf8(out).unwrap())
            }
            other => panic!("{input:?}: {other:?}"),
        }
    }

    #[test]
    fn malformed_rows_stop_with_the_line_number() {
        let q = opts("quat", "rotvec", false);
        let good = "0,0,0,1\n";
        for (bad, says) in [
            ("0,0,1\n", "expected 4 numbers"),
            ("0,0,0,1,0\n", "found 5 fields"),
            ("0,zero,0,1\n", "field 2 is not a number: \"zero\""),
            ("0,0,0,\n", "field 4 is not a number"),
            ("\n0,0,0,1\n", "empty line"),
            ("  \t\r\n0,0,0,1\n", "empty line"),
        ] {
            let input = format!("{good}{good}{bad}");
            let (line, message, out) = failure(q, BATCH, input.as_bytes());
            assert_eq!(line, 3, "{bad:?}");
            assert!(message.contains(says), "{bad:?}: {message}");
            assert_eq!(out, "", "the failing batch is not written");
        }
        let (line, message, _) = failure(q, BATCH, b"0,0,0,1\n0,0,\xff,1\n");
        assert_eq!((line, message.as_str()), (2, "not valid UTF-8"));
        // The first of several empty lines is named.
        let (line, _, _) = failure(q, BATCH, b"0,0,0,1\n\n\n\n0,0,0,1\n");
        assert_eq!(line, 2);
    }

    /// Rows of completed batches are written, the batch holding the bad row is not, and no
    /// row is cut.
    #[test]
    fn only_complete_batches_are_written() {
        let o = opts("quat", "matrix", false);
        let rows = test_quats(9);
        for bad_line in 1..=9u64 {
            let mut input = String::new();
            for (i, q) in rows.iter().enumerate() {
                if i as u64 + 1 == bad_line {
                    input.push_str("1,2,3\n");
                } else {
                    input.push_str(&csv(std::slice::from_ref(q)));
                }
            }
            let (line, _, out) = failure(o, 3, input.as_bytes());
            assert_eq!(line, bad_line);
            let written = (bad_line - 1) / 3 * 3;
            let prefix = csv(&rows[..written as usize]);
            let (r, want, _) = convert(o, 3, &prefix);
            assert!(r.is_ok());
            assert_eq!(out, want, "bad line {bad_line}");
            assert_eq!(out.lines().count() as u64, written);
        }
    }

    #[test]
    fn lenient_on_layout() {
        let o = opts("quat", "quat", false);
        // CRLF, spaces, a missing final newline, trailing blank lines, empty input.
        let got = ok_rows(o, "0, 0, 0, 2\r\n 0,0,3,0 \n\n\r\n");
        assert_eq!(got, [vec![0.0, 0.0, 0.0, 1.0], vec![0.0, 0.0, 1.0, 0.0]]);
        assert_eq!(ok_rows(o, "0,0,0,1"), [vec![0.0, 0.0, 0.0, 1.0]]);
        assert_eq!(ok_rows(o, ""), Vec::<Vec<f32>>::new());
        assert_eq!(ok_rows(o, "\n\n"), Vec::<Vec<f32>>::new());
    }

    /// NaN and infinities pass through as NaN rows without disturbing their neighbours; the
    /// zero quaternion gives NaN.
    #[test]
    fn non_finite_rows() {
        for to in ["matrix", "rotvec", "axis-angle", "euler:XYZ", "euler:zyz", "quat"] {
            let o = opts("quat", to, false);
            let alone = ok_rows(o, "0.1,0.2,0.3,0.9\n");
            let got = ok_rows(o, "nan,0,0,1\n0.1,0.2,0.3,0.9\ninf,0,0,1\n0,0,0,0\n");
            assert_eq!(got[1], alone[0], "{to}");
            for row in [&got[0], &got[2], &got[3]] {
                assert!(row.iter().any(|v| v.is_nan()), "{to}: {row:?}");
            }
        }
        let got = ok_rows(opts("euler:XYZ", "quat", false), "nan,0,0\n0,inf,0\n");
        assert!(got.iter().flatten().all(|v| v.is_nan()), "{got:?}");
    }

    /// Arbitrary bytes never panic: each run either converts or names a line.
    #[test]
    fn garbage_never_panics() {
        let mut rng = Rng(4242);
        let alphabet = b"0123456789,,,,..--e+ \n\n\rnaifNx\xff";
        let reps = ["quat", "matrix", "rotvec", "axis-angle", "euler:zxz", "euler:XYZ"];
        for i in 0..3000 {
            let len = (rng.next_u64() % 80) as usize;
            let input: Vec<u8> = (0..len)
                .map(|_| alphabet[(rng.next_u64() % alphabet.len() as u64) as usize])
                .collect();
            let o = opts(reps[i % reps.len()], reps[(i / reps.len()) % reps.len()], i % 2 == 0);
            let mut out = Vec::new();
            match run(Kernels::new(), o, 1 + i % 4, &input[..], &mut out, io::sink()) {
                Ok(()) | Err(Failure::Input { .. }) => {}
                Err(e) => panic!("{input:?}: {e:?}"),
            }
            let out = String::from_utf8(out).unwrap();
            let width = o.to.width();
            assert!(out.is_empty() || out.ends_with('\n'));
            for line in out.lines() {
                assert_eq!(line.split(',').count(), width, "{line}");
                assert!(line.split(',').all(|f| f.parse::<f32>().is_ok()), "{line}");
            }
        }
    }
}
