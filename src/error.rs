//! The crate's one error type: structural problems found before any work is done.

use core::fmt;

/// A structural problem in the input of a batched operation or a job.
///
/// Numeric problems (NaN, infinities, non-unit quaternions) are not errors: every function
/// documents what it returns for them. Errors are found once, before the work starts, and
/// nothing has been written when one is returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// Two slices that must have the same length do not.
    LengthMismatch {
        /// Which argument has the wrong length.
        what: &'static str,
        /// The length it needed.
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// A joint's parent index is not a joint of the skeleton.
    ParentOutOfRange {
        /// The joint whose parent is wrong.
        joint: usize,
        /// Its parent index.
        parent: usize,
    },
    /// A joint's parent comes after it (or is itself), so the array is not ordered parents
    /// first; this is also how a cycle shows up.
    ParentNotBeforeChild {
        /// The joint whose parent is wrong.
        joint: usize,
        /// Its parent index.
        parent: usize,
    },
    /// A second joint without a parent where only one root is allowed.
    SecondRoot {
        /// The extra root joint.
        joint: usize,
    },
    /// More joints than the index type can name.
    TooManyJoints {
        /// The number of joints given.
        count: usize,
    },
    /// A vertex refers to a joint that does not exist.
    JointIndexOutOfRange {
        /// The vertex.
        vertex: usize,
        /// The influence slot within the vertex.
        influence: usize,
        /// The joint index found there.
        joint: usize,
    },
    /// A backend was forced that this CPU or build cannot run.
    BackendUnavailable {
        /// The backend's name.
        backend: &'static str,
    },
    /// A parameter is outside its valid range.
    InvalidArgument {
        /// What is wrong.
        what: &'static str,
    },
    /// An animation track given to a clip builder is malformed.
    InvalidTrack {
        /// The track's index, in the order the tracks were added.
        track: usize,
        /// What is wrong.
        what: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::LengthMismatch { what, expected, found } => {
                write!(f, "`{what}` has length {found}, expected {expected}")
            }
            Error::ParentOutOfRange { joint, parent } => {
                write!(f, "joint {joint} has parent {parent}, which is not a joint")
            }
            Error::ParentNotBeforeChild { joint, parent } => write!(
                f,
                "joint {joint} has parent {parent}, which does not come before it \
                 (parents must precede children; a cycle also shows up this way)"
            ),
            Error::SecondRoot { joint } => {
                write!(f, "joint {joint} is a second root, but only one root is allowed")
            }
            Error::TooManyJoints { count } => write!(f, "{count} joints is more than supported"),
            Error::JointIndexOutOfRange { vertex, influence, joint } => write!(
                f,
                "vertex {vertex}, influence {influence} refers to joint {joint}, which does not exist"
            ),
            Error::BackendUnavailable { backend } => {
                write!(f, "the {backend} backend is not available on this CPU or build")
            }
            Error::InvalidArgument { what } => write!(f, "invalid argument: {what}"),
            Error::InvalidTrack { track, what } => write!(f, "animation track {track}: {what}"),
        }
    }
}

impl core::error::Error for Error {}
