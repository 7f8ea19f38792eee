//! BVH motion capture: a small, strict parser into plain arrays.
//!
//! ```text
//! HIERARCHY
//! ROOT Hips
//! {
//!     OFFSET 0 0 0
//!     CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
//!     JOINT Spine
//!     {
//!         OFFSET 0 5 0
//!         CHANNELS 3 Zrotation Xrotation Yrotation
//!         End Site
//!         {
//!             OFFSET 0 3 0
//!         }
//!     }
//! }
//! MOTION
//! Frames: 2
//! Frame Time: .0083333
//! 0 35 0  10 0 0  0 0 0
//! 0 35 1  11 0 0  0 5 0
//! ```
//!
//! # What is accepted
//! - Tokens are separated by any whitespace: CRLF, LF or lone CR line ends (mixed in one file
//!   is fine), tabs, spaces. A leading UTF-8 byte-order mark is skipped.
//! - Keywords are matched case-sensitively as the format spells them: `HIERARCHY`, `ROOT`,
//!   `JOINT`, `End Site`, `OFFSET`, `CHANNELS`, `MOTION`, `Frames:`, `Frame Time:`, braces.
//!   Channel names likewise (`Xposition` … `Zrotation`, see [`Channel`]).
//! - A joint name is every token on the `ROOT` / `JOINT` line up to an optional `{`, joined
//!   by single spaces (so `JOINT Left Arm` names `Left Arm`). Names need not be unique.
//! - Inside a joint, `OFFSET` (required, exactly once) and `CHANNELS` (optional, at most once;
//!   missing means no channels) come in either order, before any child `JOINT` or `End Site`.
//!   A joint has at most one `End Site`, which holds only an `OFFSET`.
//! - Several `ROOT`s are allowed; each has `parent == None`.
//! - Numbers are whatever Rust's `str::parse::<f32>` accepts (`.0083333`, `-0.0`, `1e-3`,
//!   `+2`), but must be finite (`nan`, `inf` and values beyond the `f32` range are errors).
//!   Counts (`CHANNELS n`, `Frames: n`) are non-negative integers.
//! - After `Frame Time:` come exactly `Frames × channels` numbers, in any layout (one line per
//!   frame is usual but not required).
//!
//! # Errors, never panics
//! Every malformed input gives a [`BvhError`] naming the 1-based line and the problem; no
//! input (see [`parse_bytes`] for arbitrary bytes) makes the parser panic, recurse without
//! bound or allocate much more than the input's own size:
//! - the hierarchy is walked with an explicit stack, so deep nesting costs heap, not stack;
//! - `CHANNELS n` is limited to [`MAX_CHANNELS_PER_JOINT`];
//! - `Frames:` is limited to [`MAX_FRAMES`], and `Frames × channels` must fit in what is left
//!   of the input (every number needs at least two bytes, itself and a separator, except the
//!   last), so a hostile `Frames: 999999999999` is an error before anything is allocated;
//! - errors at the end of the input (a missing `}`, too few numbers) give the line of the last
//!   token, and the message says the input ended; an input with no token at all is line 1.
//!
//! # Conventions (for the consumer)
//! Rotation channels apply in the order listed, as intrinsic rotations, in degrees:
//! `Zrotation Xrotation Yrotation` with values `(z, x, y)` is `R = Rz(z)·Rx(x)·Ry(y)`
//! (see [`Joint::euler`] and, for unusual channel lists, [`Joint::rotation_channels`]).
//! Position channels add to the offset: local = `T(OFFSET + position) · R`
//! (see [`Bvh::local_translation`]). World = parent world · local.

use std::fmt;

/// Largest `CHANNELS n` accepted for one joint. Real files have 3 or 6; this leaves room for
/// unusual but meaningful lists (repeated axes) while rejecting nonsense counts at once.
pub const MAX_CHANNELS_PER_JOINT: usize = 16;

/// Largest `Frames:` accepted: 10 million frames, 23 hours at 120 frames per second.
pub const MAX_FRAMES: usize = 10_000_000;

/// A channel of a joint, as named in the `CHANNELS` line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// `Xposition`: translation along x, in the file's units, added to the joint's OFFSET.
    Xposition,
    /// `Yposition`: translation along y.
    Yposition,
    /// `Zposition`: translation along z.
    Zposition,
    /// `Xrotation`: rotation about x, in degrees.
    Xrotation,
    /// `Yrotation`: rotation about y, in degrees.
    Yrotation,
    /// `Zrotation`: rotation about z, in degrees.
    Zrotation,
}

impl Channel {
    /// All six channels, positions then rotations, x, y, z.
    pub const ALL: [Channel; 6] = [
        Channel::Xposition,
        Channel::Yposition,
        Channel::Zposition,
        Channel::Xrotation,
        Channel::Yrotation,
        Channel::Zrotation,
    ];

    /// The channel named exactly `name` (`"Xposition"` … `"Zrotation"`, case-sensitive).
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The name as written in BVH files, e.g. `"Zrotation"`.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// The axis letter, `'X'`, `'Y'` or `'Z'`.
    pub fn axis(self) -> char {
        match self {
            Channel::Xposition | Channel::Xrotation => 'X',
            Channel::Yposition | Channel::Yrotation => 'Y',
            Channel::Zposition | Channel::Zrotation => 'Z',
        }
    }

    /// The axis as an index: x 0, y 1, z 2.
    pub fn axis_index(self) -> usize {
        match self.axis() {
            'X' => 0,
            'Y' => 1,
            _ => 2,
        }
    }

    /// Whether this is one of `Xrotation`, `Yrotation`, `Zrotation`.
    pub fn is_rotation(self) -> bool {
        matches!(self, Channel::Xrotation | Channel::Yrotation | Channel::Zrotation)
    }

    /// Whether this is one of `Xposition`, `Yposition`, `Zposition`.
    pub fn is_position(self) -> bool {
        !self.is_rotation()
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A `ROOT` or `JOINT` of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The name (tokens after `ROOT`/`JOINT` on its line, joined by single spaces).
    pub name: String,
    /// Index of the parent in [`Bvh::joints`]; `None` for a `ROOT`. Joints are in file order
    /// (depth-first), so a parent always comes before its children.
    pub parent: Option<usize>,
    /// `OFFSET`: the joint's position in its parent's frame, in the file's units.
    pub offset: [f32; 3],
    /// The `CHANNELS` list in file order (empty if the joint has none).
    pub channels: Vec<Channel>,
    /// Index in a frame row ([`Bvh::frame`]) of this joint's first channel value; its values
    /// are `first_channel .. first_channel + channels.len()`.
    pub first_channel: usize,
    /// The `End Site` OFFSET, if the joint has one (in this joint's frame).
    pub end_site: Option<[f32; 3]>,
}

/// The three rotation channels of a joint that has a proper Euler order (see [`Joint::euler`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EulerChannels {
    /// Axis letters in file order, e.g. `['Z', 'X', 'Y']` for `Zrotation Xrotation Yrotation`,
    /// meaning the intrinsic rotation `R = Rz · Rx · Ry` (glam `EulerRot::ZXY`, scipy `"ZXY"`).
    pub order: [char; 3],
    /// Index in a frame row of each of the three angles, in the same order as `order`.
    pub columns: [usize; 3],
}

impl Joint {
    /// Indices in a frame row of this joint's channel values.
    pub fn channel_range(&self) -> std::ops::Range<usize> {
        self.first_channel..self.first_channel.saturating_add(self.channels.len())
    }

    /// The rotation channels in file order, each as (axis letter, index in a frame row).
    ///
    /// This is the general rule, valid for every channel list: the joint's rotation is the
    /// product of the listed rotations in this order, `R = R_first · … · R_last` (each about
    /// its axis by its angle in degrees). No rotation channel means the identity; one or two
    /// are a product of one or two factors; repeated axes (`Xrotation Yrotation Xrotation`)
    /// simply repeat a factor. Position channels interleaved with rotations do not change it.
    pub fn rotation_channels(&self) -> impl Iterator<Item = (char, usize)> + '_ {
        self.channels
            .iter()
            .zip(self.channel_range())
            .filter(|(c, _)| c.is_rotation())
            .map(|(c, column)| (c.axis(), column))
    }

    /// The Euler order and angle columns when the joint has exactly three rotation channels
    /// about three different axes (every joint of the CMU files). `None` otherwise — zero,
    /// one, two or more than three rotation channels, or a repeated axis — and then
    /// [`Joint::rotation_channels`] gives the rotation as a plain product.
    pub fn euler(&self) -> Option<EulerChannels> {
        let mut rotations = self.rotation_channels();
        let (a, b, c) = (rotations.next()?, rotations.next()?, rotations.next()?);
        let distinct = a.0 != b.0 && a.0 != c.0 && b.0 != c.0;
        (distinct && rotations.next().is_none())
            .then_some(EulerChannels { order: [a.0, b.0, c.0], columns: [a.1, b.1, c.1] })
    }

    /// Index in a frame row of the `Xposition`, `Yposition`, `Zposition` values, if the joint
    /// has them (the first one where an axis is listed twice; see [`Bvh::local_translation`]
    /// for the rule that adds them).
    pub fn position_columns(&self) -> [Option<usize>; 3] {
        let mut columns = [None; 3];
        for (c, column) in self.channels.iter().zip(self.channel_range()) {
            if c.is_position()
                && let Some(slot) = columns.get_mut(c.axis_index())
            {
                slot.get_or_insert(column);
            }
        }
        columns
    }
}

/// A parsed BVH file: the hierarchy and the motion as one frame-major array.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// All `ROOT`s and `JOINT`s in file order (parents before children). End Sites are not
    /// joints; they are [`Joint::end_site`] of their joint.
    pub joints: Vec<Joint>,
    /// `Frame Time:` in seconds (finite, ≥ 0).
    pub frame_time: f64,
    /// `Frames:`.
    pub frame_count: usize,
    /// Channels per frame: the sum of the joints' channel counts.
    pub channel_count: usize,
    /// All values, frame-major: value `c` of frame `f` is `motion[f * channel_count + c]`;
    /// `motion.len() == frame_count * channel_count`. Angles in degrees, positions in the
    /// file's units.
    pub motion: Vec<f32>,
}

impl Bvh {
    /// The `channel_count` values of frame `index`, or `None` past the last frame.
    pub fn frame(&self, index: usize) -> Option<&[f32]> {
        if index >= self.frame_count {
            return None;
        }
        let start = index.checked_mul(self.channel_count)?;
        self.motion.get(start..start.checked_add(self.channel_count)?)
    }

    /// The values of joint `joint`'s channels in frame `frame` (in the order of
    /// [`Joint::channels`]), or `None` if either index is out of range.
    pub fn joint_channels(&self, joint: usize, frame: usize) -> Option<&[f32]> {
        self.frame(frame)?.get(self.joints.get(joint)?.channel_range())
    }

    /// The joint's local translation in frame `frame`: OFFSET plus its position channels
    /// (an axis listed twice adds both values). `None` if an index is out of range.
    pub fn local_translation(&self, joint: usize, frame: usize) -> Option<[f32; 3]> {
        let j = self.joints.get(joint)?;
        let values = self.joint_channels(joint, frame)?;
        let mut t = j.offset;
        for (c, v) in j.channels.iter().zip(values) {
            if c.is_position()
                && let Some(slot) = t.get_mut(c.axis_index())
            {
                *slot += v;
            }
        }
        Some(t)
    }

    /// The joint's rotation angles in degrees in frame `frame`, in the order of
    /// [`Joint::euler`]'s `order`; `None` if an index is out of range or the joint has no
    /// proper Euler order.
    pub fn euler_degrees(&self, joint: usize, frame: usize) -> Option<[f32; 3]> {
        let e = self.joints.get(joint)?.euler()?;
        let row = self.frame(frame)?;
        Some([*row.get(e.columns[0])?, *row.get(e.columns[1])?, *row.get(e.columns[2])?])
    }
}

/// A malformed BVH input: the line (1-based) and what is wrong.
///
/// Problems at the end of the input (a missing `}`, too few numbers) carry the line of the
/// last token, and their message says the input ended; an input without any token is line 1.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BvhError {
    /// 1-based line; lines end at LF, CRLF or a lone CR.
    pub line: usize,
    /// What is wrong, e.g. ``expected `{` after JOINT `LeftHip`, found `OFFSET` ``.
    pub message: String,
}

impl fmt::Display for BvhError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

impl std::error::Error for BvhError {}

/// Parses a BVH file held in bytes; bytes that are not UTF-8 are an error naming the line of
/// the first invalid byte. For arbitrary input (fuzzers): never panics.
pub fn parse_bytes(bytes: &[u8]) -> Result<Bvh, BvhError> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse(text),
        Err(e) => {
            let valid = bytes.get(..e.valid_up_to()).unwrap_or_default();
            Err(BvhError {
                line: 1 + count_line_breaks(valid),
                message: format!("invalid UTF-8 at byte offset {}", e.valid_up_to()),
            })
        }
    }
}

/// Parses BVH text (see the [module documentation](self) for what is accepted).
///
/// # Errors
/// A [`BvhError`] with the line and the problem: an unexpected token or end of input, a
/// missing brace, a missing or repeated `OFFSET`, a `CHANNELS` count that does not match its
/// names or exceeds [`MAX_CHANNELS_PER_JOINT`], an unknown channel name, an unparsable or
/// non-finite number, `Frames:` beyond [`MAX_FRAMES`] or beyond what the rest of the input can
/// hold, more or fewer MOTION numbers than `Frames × channels`, empty input.
///
/// # Example
/// ```
/// use quatlanes_assets::bvh;
///
/// let text = "HIERARCHY\r\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Xrotation Yrotation\n}\n\
///             MOTION\nFrames: 1\nFrame Time: .0083333\n10 20 30\n";
/// let b = bvh::parse(text)?;
/// let euler = b.joints[0].euler().expect("three distinct rotation axes");
/// assert_eq!(euler.order, ['Z', 'X', 'Y']); // R = Rz(10°) · Rx(20°) · Ry(30°)
/// assert_eq!(b.euler_degrees(0, 0), Some([10.0, 20.0, 30.0]));
///
/// let e = bvh::parse("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0\n}\n").unwrap_err();
/// assert_eq!(e.to_string(), "line 4: OFFSET of joint `Hips` has 2 number(s), expected 3 (then `}` at line 5)");
/// # Ok::<(), bvh::BvhError>(())
/// ```
pub fn parse(text: &str) -> Result<Bvh, BvhError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut p = Parser { tokens: Tokens::new(text) };
    let joints = p.hierarchy()?;
    p.motion(joints)
}

fn count_line_breaks(bytes: &[u8]) -> usize {
    let mut n = 0;
    let mut prev_cr = false;
    for &b in bytes {
        match b {
            b'\n' if prev_cr => {}
            b'\n' | b'\r' => n += 1,
            _ => {}
        }
        prev_cr = b == b'\r';
    }
    n
}

/// A token and its 1-based line.
#[derive(Clone, Copy)]
struct Token<'a> {
    text: &'a str,
    line: usize,
}

/// Whitespace-separated tokens with line numbers.
struct Tokens<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
    /// Line of the last token returned (for errors at the end of the input).
    last_line: usize,
    peeked: Option<Option<Token<'a>>>,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        Tokens { text, pos: 0, line: 1, last_line: 1, peeked: None }
    }

    /// Whether the character at byte `i` (a char boundary) is whitespace, and its length.
    fn whitespace_at(&self, i: usize) -> Option<(bool, usize)> {
        let &b = self.text.as_bytes().get(i)?;
        if b.is_ascii() {
            // ASCII fast path: the ASCII characters for which `char::is_whitespace` holds.
            return Some((matches!(b, b' ' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c), 1));
        }
        let c = self.text.get(i..)?.chars().next()?;
        Some((c.is_whitespace(), c.len_utf8()))
    }

    fn scan(&mut self) -> Option<Token<'a>> {
        let bytes = self.text.as_bytes();
        let mut i = self.pos;
        // Whitespace, counting line breaks: LF, CRLF (once) or a lone CR.
        loop {
            let Some((ws, len)) = self.whitespace_at(i) else {
                self.pos = self.text.len();
                return None;
            };
            if !ws {
                break;
            }
            match bytes.get(i) {
                Some(b'\r') => self.line += 1,
                Some(b'\n') if i == 0 || bytes.get(i - 1) != Some(&b'\r') => self.line += 1,
                _ => {}
            }
            i += len;
        }
        let start = i;
        while let Some((false, len)) = self.whitespace_at(i) {
            i += len;
        }
        self.pos = i;
        Some(Token { text: self.text.get(start..i)?, line: self.line })
    }

    fn next(&mut self) -> Option<Token<'a>> {
        let t = match self.peeked.take() {
            Some(t) => t,
            None => self.scan(),
        };
        if let Some(t) = t {
            self.last_line = t.line;
        }
        t
    }

    fn peek(&mut self) -> Option<Token<'a>> {
        if self.peeked.is_none() {
            self.peeked = Some(self.scan());
        }
        self.peeked.flatten()
    }

    /// Bytes not yet tokenised (excluding a peeked token).
    fn remaining_bytes(&self) -> usize {
        let peeked = match self.peeked {
            Some(Some(t)) => t.text.len(),
            _ => 0,
        };
        self.text.len().saturating_sub(self.pos).saturating_add(peeked)
    }
}

/// A token for an error message: quoted, escaped, at most 40 characters.
fn show(token: &str) -> String {
    const MAX: usize = 40;
    let mut s = String::from("`");
    for (i, c) in token.chars().enumerate() {
        if i == MAX {
            s.push('…');
            break;
        }
        s.extend(c.escape_debug());
    }
    s.push('`');
    s
}

fn error(line: usize, message: String) -> BvhError {
    BvhError { line, message }
}

/// A joint whose `}` has not been read yet.
struct Open {
    joint: usize,
    /// "joint `name`", for error messages.
    context: String,
    line: usize,
    has_offset: bool,
    has_channels: bool,
    has_children: bool,
}

struct Parser<'a> {
    tokens: Tokens<'a>,
}

impl<'a> Parser<'a> {
    fn eof(&self, expected: &str) -> BvhError {
        error(self.tokens.last_line, format!("unexpected end of input: expected {expected}"))
    }

    fn next(&mut self, expected: &str) -> Result<Token<'a>, BvhError> {
        self.tokens.next().ok_or_else(|| self.eof(expected))
    }

    /// The next token, which must be `keyword`; `context` (only formatted for an error) says
    /// where, e.g. "after MOTION".
    fn expect(
        &mut self,
        keyword: &str,
        context: impl Fn() -> String,
    ) -> Result<Token<'a>, BvhError> {
        let Some(t) = self.tokens.next() else {
            return Err(self.eof(&format!("`{keyword}` {}", context())));
        };
        if t.text == keyword {
            Ok(t)
        } else {
            Err(error(
                t.line,
                format!("expected `{keyword}` {}, found {}", context(), show(t.text)),
            ))
        }
    }

    fn count(&mut self, what: impl Fn() -> String) -> Result<(usize, Token<'a>), BvhError> {
        let Some(t) = self.tokens.next() else {
            return Err(self.eof(&format!("a count ({})", what())));
        };
        match t.text.parse::<usize>() {
            Ok(n) => Ok((n, t)),
            Err(_) if !t.text.is_empty() && t.text.bytes().all(|b| b.is_ascii_digit()) => {
                Err(error(t.line, format!("{} {} is too large", what(), show(t.text))))
            }
            Err(_) => Err(error(
                t.line,
                format!("expected a non-negative integer ({}), found {}", what(), show(t.text)),
            )),
        }
    }

    /// The three numbers after the `OFFSET` keyword `keyword`.
    fn offset(&mut self, keyword: Token<'a>, context: &str) -> Result<[f32; 3], BvhError> {
        let mut v = [0.0; 3];
        for (k, slot) in v.iter_mut().enumerate() {
            let Some(t) = self.tokens.next() else {
                return Err(self.eof(&format!("OFFSET value {} of 3 of {context}", k + 1)));
            };
            if is_keyword(t.text) || Channel::from_name(t.text).is_some() {
                return Err(error(
                    keyword.line,
                    format!(
                        "OFFSET of {context} has {k} number(s), expected 3 (then {} at line {})",
                        show(t.text),
                        t.line
                    ),
                ));
            }
            *slot = parse_f32(t, || format!("OFFSET of {context}"))?;
        }
        Ok(v)
    }

    /// The name after `ROOT`/`JOINT` (tokens on the keyword's line up to `{`), then the `{`.
    fn joint_header(&mut self, keyword: Token<'a>) -> Result<String, BvhError> {
        let mut name = String::new();
        while let Some(t) = self.tokens.peek() {
            if t.line != keyword.line || t.text == "{" {
                break;
            }
            self.tokens.next();
            if !name.is_empty() {
                name.push(' ');
            }
            name.push_str(t.text);
        }
        if name.is_empty() {
            return Err(error(keyword.line, format!("{} without a name", keyword.text)));
        }
        self.expect("{", || format!("after {} {}", keyword.text, show(&name)))?;
        Ok(name)
    }

    fn hierarchy(&mut self) -> Result<Vec<Joint>, BvhError> {
        match self.tokens.next() {
            None => return Err(error(1, "empty input: expected `HIERARCHY`".into())),
            Some(t) if t.text != "HIERARCHY" => {
                return Err(error(
                    t.line,
                    format!("expected `HIERARCHY` at the start, found {}", show(t.text)),
                ));
            }
            Some(_) => {}
        }
        let mut joints: Vec<Joint> = Vec::new();
        let mut channel_count = 0usize;
        let mut stack: Vec<Open> = Vec::new();
        loop {
            let t = self.next("`ROOT` or `MOTION`")?;
            match t.text {
                "ROOT" => {}
                "MOTION" if !joints.is_empty() => return Ok(joints),
                "MOTION" => return Err(error(t.line, "MOTION before any ROOT".into())),
                _ => {
                    return Err(error(
                        t.line,
                        format!("expected `ROOT` or `MOTION`, found {}", show(t.text)),
                    ));
                }
            }
            let name = self.joint_header(t)?;
            stack.push(Open {
                joint: joints.len(),
                context: format!("joint {}", show(&name)),
                line: t.line,
                has_offset: false,
                has_channels: false,
                has_children: false,
            });
            joints.push(Joint {
                name,
                parent: None,
                offset: [0.0; 3],
                channels: Vec::new(),
                first_channel: channel_count,
                end_site: None,
            });
            while let Some(open) = stack.last_mut() {
                let context = open.context.as_str();
                let Some(t) = self.tokens.next() else {
                    return Err(
                        self.eof(&format!("`}}` closing {context} (opened at line {})", open.line))
                    );
                };
                match t.text {
                    "OFFSET" => {
                        if open.has_offset {
                            return Err(error(t.line, format!("second OFFSET in {context}")));
                        }
                        // (An OFFSET after a child is always a second one: children need one.)
                        open.has_offset = true;
                        let offset = self.offset(t, context)?;
                        if let Some(j) = joints.get_mut(open.joint) {
                            j.offset = offset;
                        }
                    }
                    "CHANNELS" => {
                        if open.has_channels {
                            return Err(error(t.line, format!("second CHANNELS in {context}")));
                        }
                        if open.has_children {
                            return Err(error(
                                t.line,
                                format!("CHANNELS of {context} after its first child"),
                            ));
                        }
                        open.has_channels = true;
                        let (n, count) = self.count(|| format!("CHANNELS of {context}"))?;
                        if n > MAX_CHANNELS_PER_JOINT {
                            return Err(error(
                                count.line,
                                format!(
                                    "CHANNELS {n} in {context}: more than {MAX_CHANNELS_PER_JOINT} channels"
                                ),
                            ));
                        }
                        let mut channels = Vec::with_capacity(n);
                        for k in 0..n {
                            let Some(c) = self.tokens.next() else {
                                return Err(self.eof(&format!(
                                    "channel name {} of {n} (CHANNELS of {context})",
                                    k + 1
                                )));
                            };
                            match Channel::from_name(c.text) {
                                Some(ch) => channels.push(ch),
                                None if is_keyword(c.text) || c.text.parse::<f32>().is_ok() => {
                                    return Err(error(
                                        count.line,
                                        format!(
                                            "CHANNELS {n} of {context} lists only {k} channel name(s), then {} (line {})",
                                            show(c.text),
                                            c.line
                                        ),
                                    ));
                                }
                                None => {
                                    return Err(error(
                                        c.line,
                                        format!(
                                            "unknown channel name {} in {context} (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)",
                                            show(c.text)
                                        ),
                                    ));
                                }
                            }
                        }
                        if let Some(j) = joints.get_mut(open.joint) {
                            j.first_channel = channel_count;
                            j.channels = channels;
                        }
                        channel_count = channel_count.saturating_add(n);
                    }
                    "JOINT" => {
                        if !open.has_offset {
                            return Err(error(
                                t.line,
                                format!("{context} has no OFFSET before its first child"),
                            ));
                        }
                        open.has_children = true;
                        let parent = open.joint;
                        let name = self.joint_header(t)?;
                        stack.push(Open {
                            joint: joints.len(),
                            context: format!("joint {}", show(&name)),
                            line: t.line,
                            has_offset: false,
                            has_channels: false,
                            has_children: false,
                        });
                        joints.push(Joint {
                            name,
                            parent: Some(parent),
                            offset: [0.0; 3],
                            channels: Vec::new(),
                            first_channel: channel_count,
                            end_site: None,
                        });
                    }
                    "End" => {
                        if !open.has_offset {
                            return Err(error(
                                t.line,
                                format!("{context} has no OFFSET before its End Site"),
                            ));
                        }
                        open.has_children = true;
                        let joint = open.joint;
                        self.expect("Site", || format!("after `End` in {context}"))?;
                        let site = format!("the End Site of {context}");
                        self.expect("{", || format!("after `End Site` in {context}"))?;
                        let keyword = self.expect("OFFSET", || format!("in {site}"))?;
                        let offset = self.offset(keyword, &site)?;
                        self.expect("}", || {
                            format!("closing {site} (End Site holds only an OFFSET)")
                        })?;
                        if let Some(j) = joints.get_mut(joint) {
                            if j.end_site.is_some() {
                                return Err(error(t.line, format!("second End Site in {context}")));
                            }
                            j.end_site = Some(offset);
                        }
                    }
                    "}" => {
                        if !open.has_offset {
                            return Err(error(t.line, format!("{context} has no OFFSET")));
                        }
                        stack.pop();
                    }
                    other => {
                        let hint = if Channel::from_name(other).is_some() {
                            " (more channel names than the CHANNELS count?)"
                        } else if other.parse::<f32>().is_ok() {
                            " (a number where a keyword belongs: wrong count of OFFSET values?)"
                        } else if other == "ROOT" || other == "MOTION" {
                            " (missing `}`?)"
                        } else {
                            ""
                        };
                        return Err(error(
                            t.line,
                            format!(
                                "unexpected {} in {context}: expected OFFSET, CHANNELS, JOINT, End Site or `}}`{hint}",
                                show(other)
                            ),
                        ));
                    }
                }
            }
        }
    }

    fn motion(&mut self, joints: Vec<Joint>) -> Result<Bvh, BvhError> {
        let channel_count =
            joints.last().map_or(0, |j| j.first_channel.saturating_add(j.channels.len()));
        self.expect("Frames:", || "after MOTION".into())?;
        let (frame_count, frames) = self.count(|| "Frames:".into())?;
        if frame_count > MAX_FRAMES {
            return Err(error(
                frames.line,
                format!("Frames: {frame_count} is more than the limit of {MAX_FRAMES}"),
            ));
        }
        self.expect("Frame", || "(`Frame Time:`) after `Frames:`".into())?;
        self.expect("Time:", || "after `Frame`".into())?;
        let t = self.next("a number (Frame Time)")?;
        let frame_time = match t.text.parse::<f64>() {
            Ok(v) if v.is_finite() && v >= 0.0 => v,
            Ok(_) => {
                return Err(error(
                    t.line,
                    format!("Frame Time {} must be finite and not negative", show(t.text)),
                ));
            }
            Err(_) => {
                return Err(error(
                    t.line,
                    format!("unparsable number {} (Frame Time)", show(t.text)),
                ));
            }
        };
        let Some(expected) = frame_count.checked_mul(channel_count) else {
            return Err(error(
                frames.line,
                format!("Frames: {frame_count} × {channel_count} channels is too large"),
            ));
        };
        // Every number takes one byte and all but the last a separator.
        let room = self.tokens.remaining_bytes() / 2 + 1;
        if expected > room {
            return Err(error(
                frames.line,
                format!(
                    "Frames: {frame_count} × {channel_count} channels needs {expected} numbers, more than the rest of the input can hold"
                ),
            ));
        }
        let totals = || {
            format!(
                "Frames: {frame_count} × {channel_count} channels = {expected} numbers expected"
            )
        };
        let mut motion = Vec::with_capacity(expected);
        // First line whose count of values differs from `channel_count` (for a helpful line
        // when the total is wrong and the file has one frame per line, as usual).
        let mut odd_line: Option<(usize, usize)> = None;
        let mut line = 0;
        let mut on_line = 0;
        let odd_line_error = |odd: (usize, usize)| {
            error(
                odd.0,
                format!(
                    "this line holds {} value(s) but a frame has {channel_count} channels ({})",
                    odd.1,
                    totals()
                ),
            )
        };
        while let Some(t) = self.tokens.next() {
            if t.line != line {
                if line != 0 && on_line != channel_count && odd_line.is_none() {
                    odd_line = Some((line, on_line));
                }
                line = t.line;
                on_line = 0;
            }
            on_line += 1;
            if motion.len() == expected {
                if let Some(odd) = odd_line {
                    return Err(odd_line_error(odd));
                }
                return Err(error(
                    t.line,
                    format!(
                        "more MOTION numbers than expected, from {} on ({})",
                        show(t.text),
                        totals()
                    ),
                ));
            }
            motion.push(parse_f32(t, || "MOTION value".into())?);
        }
        if line != 0 && on_line != channel_count && odd_line.is_none() {
            odd_line = Some((line, on_line));
        }
        if motion.len() < expected {
            if let Some(odd) = odd_line {
                return Err(odd_line_error(odd));
            }
            let full = motion.len().checked_div(channel_count).unwrap_or(0);
            return Err(error(
                self.tokens.last_line,
                format!(
                    "unexpected end of input after {} MOTION numbers ({full} full frames; {})",
                    motion.len(),
                    totals()
                ),
            ));
        }
        Ok(Bvh { joints, frame_time, frame_count, channel_count, motion })
    }
}

fn is_keyword(t: &str) -> bool {
    matches!(t, "OFFSET" | "CHANNELS" | "JOINT" | "End" | "}" | "{" | "ROOT" | "MOTION")
}

/// `t` as a finite `f32`; `what` (formatted only for an error) names the value.
fn parse_f32(t: Token<'_>, what: impl FnOnce() -> String) -> Result<f32, BvhError> {
    match t.text.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(error(
            t.line,
            format!("{} ({}) is not a finite number within the f32 range", show(t.text), what()),
        )),
        Err(_) => Err(error(t.line, format!("unparsable number {} ({})", show(t.text), what()))),
    }
}
