//! The 24 Euler-angle conventions: 12 axis sequences, each extrinsic or intrinsic.

// No reachable panic in the public entry points (issue 5): these lints prove it.
#![deny(clippy::panic, clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use core::fmt;

/// A coordinate axis of the right-handed frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis.
    Z,
}

impl Axis {
    /// 0 for x, 1 for y, 2 for z.
    pub const fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// Whether the three rotations turn about the fixed axes or about the moving (body) axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Frame {
    /// About the fixed axes, first angle first: extrinsic `XYZ` with angles `(a, b, c)` is
    /// `Rz(c)·Ry(b)·Rx(a)`. scipy writes it in lower case, `"xyz"`.
    Extrinsic,
    /// About the axes of the frame being turned: intrinsic `XYZ` is `Rx(a)·Ry(b)·Rz(c)`.
    /// scipy writes it in upper case, `"XYZ"`; glam's `EulerRot::XYZ` is the same.
    Intrinsic,
}

/// The 12 axis sequences: six Tait–Bryan (three different axes) and six proper Euler (first
/// and last axis the same).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum EulerSequence {
    XYZ,
    XZY,
    YXZ,
    YZX,
    ZXY,
    ZYX,
    XYX,
    XZX,
    YXY,
    YZY,
    ZXZ,
    ZYZ,
}

impl EulerSequence {
    /// All 12 sequences, Tait–Bryan first.
    pub const ALL: [EulerSequence; 12] = [
        EulerSequence::XYZ,
        EulerSequence::XZY,
        EulerSequence::YXZ,
        EulerSequence::YZX,
        EulerSequence::ZXY,
        EulerSequence::ZYX,
        EulerSequence::XYX,
        EulerSequence::XZX,
        EulerSequence::YXY,
        EulerSequence::YZY,
        EulerSequence::ZXZ,
        EulerSequence::ZYZ,
    ];

    /// The three axes in the order they are named.
    pub const fn axes(self) -> [Axis; 3] {
        use Axis::*;
        match self {
            EulerSequence::XYZ => [X, Y, Z],
            EulerSequence::XZY => [X, Z, Y],
            EulerSequence::YXZ => [Y, X, Z],
            EulerSequence::YZX => [Y, Z, X],
            EulerSequence::ZXY => [Z, X, Y],
            EulerSequence::ZYX => [Z, Y, X],
            EulerSequence::XYX => [X, Y, X],
            EulerSequence::XZX => [X, Z, X],
            EulerSequence::YXY => [Y, X, Y],
            EulerSequence::YZY => [Y, Z, Y],
            EulerSequence::ZXZ => [Z, X, Z],
            EulerSequence::ZYZ => [Z, Y, Z],
        }
    }

    /// True for the proper Euler sequences (first axis repeated last), whose middle angle
    /// lies in `[0, π]`; false for Tait–Bryan, whose middle angle lies in `[−π/2, π/2]`.
    pub const fn is_proper(self) -> bool {
        matches!(
            self,
            EulerSequence::XYX
                | EulerSequence::XZX
                | EulerSequence::YXY
                | EulerSequence::YZY
                | EulerSequence::ZXZ
                | EulerSequence::ZYZ
        )
    }

    /// The sequence's name in upper case, e.g. `"ZYX"`.
    pub const fn name(self) -> &'static str {
        match self {
            EulerSequence::XYZ => "XYZ",
            EulerSequence::XZY => "XZY",
            EulerSequence::YXZ => "YXZ",
            EulerSequence::YZX => "YZX",
            EulerSequence::ZXY => "ZXY",
            EulerSequence::ZYX => "ZYX",
            EulerSequence::XYX => "XYX",
            EulerSequence::XZX => "XZX",
            EulerSequence::YXY => "YXY",
            EulerSequence::YZY => "YZY",
            EulerSequence::ZXZ => "ZXZ",
            EulerSequence::ZYZ => "ZYZ",
        }
    }
}

/// One of the 24 Euler conventions: an axis sequence and a frame.
///
/// Angles `(a, b, c)` belong to the axes in the order named. Extrinsic `XYZ` is
/// `Rz(c)·Ry(b)·Rx(a)` (first X, then Y, then Z about the fixed axes); intrinsic `XYZ` is
/// `Rx(a)·Ry(b)·Rz(c)`. Both mean what scipy's `"xyz"` and `"XYZ"` mean. Extraction returns
/// `a` and `c` in `(−π, π]` and `b` in `[−π/2, π/2]` (Tait–Bryan) or `[0, π]` (proper Euler);
/// at gimbal lock `c = 0` and `a` carries the whole rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EulerOrder {
    /// The axes, in the order their angles are given.
    pub sequence: EulerSequence,
    /// Fixed or moving axes.
    pub frame: Frame,
}

impl EulerOrder {
    /// All 24 conventions: each sequence extrinsic, then intrinsic.
    pub const ALL: [EulerOrder; 24] = {
        let mut all = [EulerOrder::new(EulerSequence::XYZ, Frame::Extrinsic); 24];
        // Slice patterns, not indexing: two slots per sequence, 24 = 2 · 12.
        let mut slots: &mut [EulerOrder] = &mut all;
        let mut seqs: &[EulerSequence] = &EulerSequence::ALL;
        while let ([ext, int, rest @ ..], [seq, more @ ..]) = (slots, seqs) {
            *ext = EulerOrder::new(*seq, Frame::Extrinsic);
            *int = EulerOrder::new(*seq, Frame::Intrinsic);
            slots = rest;
            seqs = more;
        }
        all
    };

    /// The convention with these axes and frame.
    pub const fn new(sequence: EulerSequence, frame: Frame) -> Self {
        EulerOrder { sequence, frame }
    }

    /// The axes in the order their angles are given.
    pub const fn axes(self) -> [Axis; 3] {
        self.sequence.axes()
    }

    /// True when the first and last axes are the same (middle angle in `[0, π]`).
    pub const fn is_proper(self) -> bool {
        self.sequence.is_proper()
    }

    /// The same rotation written the other way round: extrinsic `XYZ` with angles
    /// `(a, b, c)` equals intrinsic `ZYX` with angles `(c, b, a)`.
    pub const fn reversed(self) -> EulerOrder {
        let [p, q, r] = self.sequence.axes();
        let sequence = sequence_of([r, q, p]);
        let frame = match self.frame {
            Frame::Extrinsic => Frame::Intrinsic,
            Frame::Intrinsic => Frame::Extrinsic,
        };
        EulerOrder { sequence, frame }
    }

    /// Parses scipy's spelling: three of `x y z` in lower case (extrinsic) or three of
    /// `X Y Z` in upper case (intrinsic), with no two neighbours the same.
    pub fn from_scipy(name: &str) -> Option<EulerOrder> {
        let bytes = name.as_bytes();
        if bytes.len() != 3 {
            return None;
        }
        let frame = if bytes.iter().all(u8::is_ascii_lowercase) {
            Frame::Extrinsic
        } else if bytes.iter().all(u8::is_ascii_uppercase) {
            Frame::Intrinsic
        } else {
            return None;
        };
        let mut axes = [Axis::X; 3];
        for (axis, b) in axes.iter_mut().zip(bytes) {
            *axis = match b.to_ascii_uppercase() {
                b'X' => Axis::X,
                b'Y' => Axis::Y,
                b'Z' => Axis::Z,
                _ => return None,
            };
        }
        if axes[0] == axes[1] || axes[1] == axes[2] {
            return None;
        }
        Some(EulerOrder { sequence: sequence_of(axes), frame })
    }

    /// scipy's spelling of this convention: `"xyz"` (extrinsic) or `"XYZ"` (intrinsic).
    pub const fn scipy_name(self) -> &'static str {
        match self.frame {
            Frame::Intrinsic => self.sequence.name(),
            Frame::Extrinsic => match self.sequence {
                EulerSequence::XYZ => "xyz",
                EulerSequence::XZY => "xzy",
                EulerSequence::YXZ => "yxz",
                EulerSequence::YZX => "yzx",
                EulerSequence::ZXY => "zxy",
                EulerSequence::ZYX => "zyx",
                EulerSequence::XYX => "xyx",
                EulerSequence::XZX => "xzx",
                EulerSequence::YXY => "yxy",
                EulerSequence::YZY => "yzy",
                EulerSequence::ZXZ => "zxz",
                EulerSequence::ZYZ => "zyz",
            },
        }
    }
}

impl fmt::Display for EulerOrder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let frame = match self.frame {
            Frame::Extrinsic => "extrinsic",
            Frame::Intrinsic => "intrinsic",
        };
        write!(f, "{frame} {}", self.sequence.name())
    }
}

/// The sequence with these axes; the caller guarantees neighbours differ.
const fn sequence_of(axes: [Axis; 3]) -> EulerSequence {
    use Axis::*;
    match axes {
        [X, Y, Z] => EulerSequence::XYZ,
        [X, Z, Y] => EulerSequence::XZY,
        [Y, X, Z] => EulerSequence::YXZ,
        [Y, Z, X] => EulerSequence::YZX,
        [Z, X, Y] => EulerSequence::ZXY,
        [Z, Y, X] => EulerSequence::ZYX,
        [X, Y, X] => EulerSequence::XYX,
        [X, Z, X] => EulerSequence::XZX,
        [Y, X, Y] => EulerSequence::YXY,
        [Y, Z, Y] => EulerSequence::YZY,
        [Z, X, Z] => EulerSequence::ZXZ,
        [Z, Y, Z] => EulerSequence::ZYZ,
        // Not reachable from a valid sequence; neighbours never repeat.
        _ => EulerSequence::XYZ,
    }
}
