//! The error type of the frame graph and the fixed-size frame name it reports.
use crate::Real;
use std::fmt;

/// Longest frame name in bytes.
pub const MAX_NAME_LEN: usize = 32;

/// A frame name stored inline (no allocation), at most [`MAX_NAME_LEN`] bytes of UTF-8.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct FrameName {
    bytes: [u8; MAX_NAME_LEN],
    len: u8,
}

impl FrameName {
    /// The name, or `None` when it is empty or longer than [`MAX_NAME_LEN`] bytes.
    pub fn new(name: &str) -> Option<Self> {
        let src = name.as_bytes();
        if src.is_empty() || src.len() > MAX_NAME_LEN {
            return None;
        }
        let mut bytes = [0u8; MAX_NAME_LEN];
        bytes[..src.len()].copy_from_slice(src);
        Some(Self { bytes, len: src.len() as u8 })
    }

    /// The name as a string slice.
    pub fn as_str(&self) -> &str {
        // The bytes were copied from a `&str` whole, so they are valid UTF-8.
        std::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("?")
    }
}

impl fmt::Display for FrameName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Debug for FrameName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// Why a frame-graph operation failed. Every variant names the frames and times involved.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    /// The graph already holds [`crate::MAX_FRAMES`] frames.
    #[error("frame graph is full ({capacity} frames); cannot add `{name}`")]
    Full {
        /// The frame that could not be added.
        name: FrameName,
        /// The fixed capacity.
        capacity: usize,
    },
    /// A frame name is empty or longer than [`MAX_NAME_LEN`] bytes.
    #[error("frame name of {len} bytes is invalid: names are 1 to {MAX_NAME_LEN} bytes")]
    InvalidName {
        /// Length of the rejected name in bytes.
        len: usize,
    },
    /// A frame with this name already exists.
    #[error("frame `{name}` already exists")]
    DuplicateName {
        /// The duplicated name.
        name: FrameName,
    },
    /// No frame has this name or id.
    #[error("unknown frame `{name}`")]
    UnknownFrame {
        /// The name asked for (or `#<id>` for an id).
        name: FrameName,
    },
    /// The two frames are in different trees: no chain of transforms connects them.
    #[error("frames `{a}` and `{b}` are not connected")]
    Disconnected {
        /// The target frame of the lookup.
        a: FrameName,
        /// The source frame of the lookup.
        b: FrameName,
    },
    /// A time-stamped edge was given a transform that is not newer than its newest one.
    #[error(
        "transform `{parent}_from_{frame}` stamped {t_s} s is not newer than the last one at {newest_s} s"
    )]
    NonIncreasingTime {
        /// The child frame of the edge.
        frame: FrameName,
        /// Its parent.
        parent: FrameName,
        /// The rejected stamp.
        t_s: Real,
        /// The newest stamp held.
        newest_s: Real,
    },
    /// A lookup time falls outside the span of stamped transforms held for an edge.
    #[error("no transform `{parent}_from_{frame}` at {t_s} s: held from {oldest_s} s to {newest_s} s")]
    TimeOutOfRange {
        /// The child frame of the edge.
        frame: FrameName,
        /// Its parent.
        parent: FrameName,
        /// The lookup time.
        t_s: Real,
        /// The oldest stamp held.
        oldest_s: Real,
        /// The newest stamp held (plus nothing: extrapolation is stated separately).
        newest_s: Real,
    },
    /// A time-stamped edge has no transform yet.
    #[error("transform `{parent}_from_{frame}` has not been set")]
    NoData {
        /// The child frame of the edge.
        frame: FrameName,
        /// Its parent.
        parent: FrameName,
    },
    /// The operation needs a frame of another kind (a time-stamped edge, or a non-root).
    #[error("frame `{frame}` is {actual}, the operation needs {expected}")]
    WrongKind {
        /// The frame.
        frame: FrameName,
        /// What it is.
        actual: &'static str,
        /// What the operation needs.
        expected: &'static str,
    },
    /// A transform, stamp or tolerance was NaN or infinite (or negative where it must not be).
    #[error("`{name}` is invalid: {value}")]
    InvalidValue {
        /// What the value is.
        name: &'static str,
        /// The first bad number.
        value: Real,
    },
}

impl FrameName {
    /// `#<index>`: the name reported for an id that is not in the graph.
    pub(crate) fn from_index(index: usize) -> Self {
        let mut bytes = [0u8; MAX_NAME_LEN];
        bytes[0] = b'#';
        let mut digits = [0u8; 20];
        let mut n_digits = 0;
        let mut rest = index;
        loop {
            digits[n_digits] = b'0' + (rest % 10) as u8;
            n_digits += 1;
            rest /= 10;
            if rest == 0 || n_digits == digits.len() {
                break;
            }
        }
        for i in 0..n_digits {
            bytes[1 + i] = digits[n_digits - 1 - i];
        }
        Self { bytes, len: (1 + n_digits) as u8 }
    }
}
