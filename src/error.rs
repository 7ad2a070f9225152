//! The one error type of the crate.
//!
//! Every failure a user can cause (bad data, bad parameters, bad files, jobs too
//! large) is a variant here with a message that says what to do; the CLI prints
//! it as one line on stderr and exits non-zero.

use std::path::PathBuf;

/// Everything that can go wrong in subdiv.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A value in the input data is NaN or infinite.
    #[error(
        "input data contains a non-finite value ({value}) at {location}; remove or replace it"
    )]
    NonFinite {
        /// Where the value sits (e.g. "point 3, component 1" or "line 5, column 2").
        location: String,
        /// The offending value, as text.
        value: String,
    },
    /// The input has no points at all.
    #[error("input is empty: {0}")]
    Empty(String),
    /// A text/binary file could not be parsed.
    #[error("cannot parse {}: {reason}", echo_path(path))]
    Parse {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line number where it applies.
        reason: String,
    },
    /// Rows of different lengths, or component counts that do not match.
    #[error("ragged input in {}: {reason}", echo_path(path))]
    Ragged {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line number where it applies.
        reason: String,
    },
    /// Too few input points for the scheme and boundary.
    #[error("too few points: {axis} has {got}, but {boundary} refinement with this mask over {levels} level(s) needs at least {min}")]
    TooFewPoints {
        /// "the curve", "grid rows" or "grid columns".
        axis: String,
        /// How many there are.
        got: usize,
        /// The smallest count that works.
        min: usize,
        /// The boundary mode, as text.
        boundary: String,
        /// Levels requested.
        levels: usize,
    },
    /// A scheme parameter is outside its domain.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as on the command line (e.g. "beta0").
        name: String,
        /// The value given.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// A mask breaks the sum rules, so the scheme cannot converge.
    #[error("mask violates the sum rules: {detail} (every phase must sum to 1; pass --allow-nonconvergent to use it anyway)")]
    SumRules {
        /// Which phase, and what it sums to.
        detail: String,
    },
    /// A mask is malformed (bad arity, empty, wrong shape).
    #[error("invalid mask: {0}")]
    InvalidMask(String),
    /// A level's mask has a coefficient outside the range every backend can
    /// compute with (finite and within f32's ±3.4e38); refused when the job
    /// is planned, the same on every backend.
    #[error("level {level}: mask coefficient {value} is outside ±3.4e38, the range every backend computes in; {hint}")]
    TapOutOfRange {
        /// The level (1-based) whose mask it is.
        level: usize,
        /// The coefficient, as text.
        value: String,
        /// The likely cause and what to do.
        hint: String,
    },
    /// A refined value came out NaN or infinite; the same error on every backend.
    #[error("level {level}: the refined value at point {point}, component {component} is {value}; {hint}")]
    NonFiniteOutput {
        /// The level (1-based) where it was found.
        level: usize,
        /// The point (row-major for grids).
        point: usize,
        /// The component.
        component: usize,
        /// The value, as text.
        value: String,
        /// The likely cause and what to do.
        hint: String,
    },
    /// The job would produce more output than the documented limit.
    #[error("output too large: {levels} level(s) would produce {} values, over the limit of {limit}; ask for fewer levels or a smaller input{}", count(*values), stream_hint(*limit))]
    TooLarge {
        /// Levels asked for.
        levels: usize,
        /// Values (points × components) the last level would hold.
        values: u128,
        /// The limit ([`crate::MAX_OUTPUT_VALUES`], [`crate::plan::MAX_STREAMED_VALUES`]
        /// or a device limit).
        limit: u128,
    },
    /// A job keeping every level in memory ([`crate::Output::Every`],
    /// `--all-levels`) whose last level would exceed the in-memory limit:
    /// such levels cannot be streamed.
    #[error("output too large: {levels} level(s) would produce {} values at the last level, over the limit of {limit} for levels kept in memory (every level, --all-levels); ask for fewer levels or a smaller input, or write only the last level, which streams to a .npy file with --memory-budget", count(*values))]
    EveryLevelTooLarge {
        /// Levels asked for.
        levels: usize,
        /// Values (points × components) the last level would hold.
        values: u128,
        /// The limit ([`crate::MAX_OUTPUT_VALUES`]).
        limit: u128,
    },
    /// A memory budget too small for even the smallest tile of the job.
    #[error("memory budget of {budget} bytes is too small: this job needs at least {needed} bytes ({what}); raise --memory-budget to {needed} or more, or refine fewer levels")]
    MemoryBudget {
        /// The budget given, in bytes.
        budget: u64,
        /// The least the job can run in, in bytes.
        needed: u64,
        /// What the minimum holds.
        what: String,
    },
    /// Flags that do not fit together (e.g. `--beta0` with `--scheme binary`).
    #[error("invalid command line: {0}")]
    Usage(String),
    /// The run was stopped by its progress callback
    /// ([`crate::progress::ProgressFn::cancellable`]) at a step.
    #[error("cancelled")]
    Cancelled,
    /// The input does not match what the operation expects (curve vs grid, D).
    #[error("{0}")]
    Shape(String),
    /// The job exceeds a GPU device limit.
    #[error("job exceeds the device limit {limit_name}: needs {requested} bytes, the device allows {limit} bytes; use --backend cpu or a smaller job")]
    DeviceLimit {
        /// The wgpu limit's name, e.g. `max_storage_buffer_binding_size`.
        limit_name: String,
        /// Bytes asked for.
        requested: u64,
        /// Bytes the device allows.
        limit: u64,
    },
    /// No GPU adapter could be opened.
    #[error("no GPU adapter found ({0}); install a Vulkan driver (e.g. `apt-get install -y mesa-vulkan-drivers` for lavapipe) or use --backend cpu")]
    NoAdapter(String),
    /// Rendering found no GPU adapter (it has no CPU fallback).
    #[error("rendering needs a GPU adapter through a Vulkan (or GL) driver and none was found ({0}); install one, e.g. lavapipe, Mesa's software Vulkan driver: `apt-get install -y mesa-vulkan-drivers`")]
    NoRenderAdapter(String),
    /// The requested image is larger than the device's textures can be.
    #[error("image size {width}×{height} exceeds the device limit max_texture_dimension_2d = {limit}; ask for a smaller --size")]
    TextureTooLarge {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// The device's `max_texture_dimension_2d`.
        limit: u32,
    },
    /// A picture whose memory would exceed the bound (see `render::limits`).
    #[error("a {width}x{height} {kind} would take about {needed} bytes ({}) of memory, over the bound of {limit} bytes ({}); the largest picture of that shape that fits is {}x{}: ask for --size {}x{} or smaller", human_bytes(*needed), human_bytes(*limit), fits.0, fits.1, fits.0, fits.1)]
    PictureTooLarge {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// "surface" or "plot".
        kind: String,
        /// Modelled bytes.
        needed: u64,
        /// The bound, in bytes.
        limit: u64,
        /// The largest (width, height) of the same shape within the bound.
        fits: (u32, u32),
    },
    /// Drawing a plot or annotation failed.
    #[error("cannot draw the picture: {0}")]
    Plot(String),
    /// The GPU failed: validation error, out of memory, device lost.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The file system has less free space than a streamed output needs.
    #[error("not enough free space for {}: the output needs {needed} bytes ({}), the file system has {available} bytes ({}) free; free some space, write it elsewhere, or refine fewer levels", echo_path(path), human_bytes(*needed), human_bytes(*available))]
    NoSpace {
        /// The output file.
        path: PathBuf,
        /// Bytes the file will take.
        needed: u64,
        /// Bytes free where it would be written.
        available: u64,
    },
    /// An I/O failure on a named file.
    #[error("cannot {action} {}: {source}", echo_path(path))]
    Io {
        /// "read", "write", "create", …
        action: String,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// A value count for messages: saturated counts (absurd level counts) read as
/// "more than 10^38" rather than as a 39-digit number.
/// In-memory outputs are capped lower than streamed ones: say how to stream.
fn stream_hint(limit: u128) -> &'static str {
    if limit == crate::limits::MAX_OUTPUT_VALUES {
        ", or stream it to a .npy file with --memory-budget"
    } else {
        ""
    }
}

/// Bytes in binary units, e.g. "256.0 GiB".
fn human_bytes(b: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

fn count(v: u128) -> String {
    if v == u128::MAX {
        "more than 10^38".to_string()
    } else {
        v.to_string()
    }
}

/// Result with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(action: &str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            action: action.to_string(),
            path: path.into(),
            source,
        }
    }

    /// An [`Error::InvalidParameter`].
    pub fn param(name: &str, value: impl ToString, reason: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name: name.to_string(),
            value: excerpt(&value.to_string()),
            reason: reason.into(),
        }
    }
}

/// The most characters of input that a message quotes ([`excerpt`], [`quote`]).
pub const MAX_ECHO_CHARS: usize = 40;

/// Input text as a message may show it: at most [`MAX_ECHO_CHARS`]
/// characters (then `…` and the full length in bytes), with control and
/// bidirectional formatting characters escaped as `\u{1b}` ([`is_unsafe`]),
/// so that no input can flood, drive or reorder the terminal. Every place
/// that echoes input text uses this; paths go through [`echo_path`] and
/// numbers through [`echo_number`].
pub fn excerpt(s: &str) -> String {
    escaped(s, s.len(), MAX_ECHO_CHARS)
}

/// [`excerpt`] with room for `max_chars` characters as shown (for text a
/// report repeats on purpose, such as a claim's wording).
pub fn excerpt_within(s: &str, max_chars: usize) -> String {
    escaped(s, s.len(), max_chars)
}

/// Whether `c` is escaped wherever input is echoed: control characters
/// (NUL, ESC, newlines, …) and the bidirectional formatting characters
/// (U+061C, U+200E, U+200F, U+202A..=U+202E, U+2066..=U+2069), which could
/// reorder what a terminal shows.
pub fn is_unsafe(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{61c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `s` with every [`is_unsafe`] character escaped as `\u{1b}` (`\n`, `\t`
/// for those), nothing cut: for text that is already bounded.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if is_unsafe(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// The most characters of a path that a message shows ([`echo_path`]).
pub const MAX_ECHO_PATH_CHARS: usize = 240;

/// A path as every message and `wrote` line shows it: escaped as
/// [`escape`] does, and when longer than [`MAX_ECHO_PATH_CHARS`], its
/// first and last 110 characters around `…`, then its length in bytes.
pub fn echo_path(p: &std::path::Path) -> String {
    let text = p.to_string_lossy();
    let shown = escape(&text);
    let n = shown.chars().count();
    if n <= MAX_ECHO_PATH_CHARS {
        return shown;
    }
    let head: String = shown.chars().take(110).collect();
    let tail: String = shown.chars().skip(n - 110).collect();
    format!("{head}…{tail} ({} bytes)", text.len())
}

/// A number as a message shows it: its shortest round-trip decimal when
/// that is short (`0.1`, `6`, `-3`), else in exponent form (`1e300`,
/// `1.5e-200`), never hundreds of digits.
pub fn echo_number(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 24 {
        plain
    } else {
        format!("{x:e}")
    }
}

/// The first `max` characters of `s` as shown, escaped; `len` is the
/// length in bytes of the whole input `s` was cut from.
fn escaped(s: &str, len: usize, max: usize) -> String {
    let mut out = String::new();
    // Counted as shown: an escaped control character (`\u{14}`) takes up to
    // ten characters, so a run of them must not multiply the excerpt.
    let mut shown = 0;
    let mut cut = false;
    for c in s.chars() {
        let piece: String = if is_unsafe(c) {
            c.escape_default().collect()
        } else {
            c.to_string()
        };
        shown += piece.chars().count();
        if shown > max {
            cut = true;
            break;
        }
        out.push_str(&piece);
    }
    if cut || len > s.len() {
        out.push_str(&format!("… ({len} bytes)"));
    }
    out
}

/// [`excerpt`] in double quotes.
pub fn quote(s: &str) -> String {
    format!("\"{}\"", excerpt(s))
}

/// [`excerpt`] of bytes that may not be UTF-8 (invalid sequences read as
/// U+FFFD); only the prefix that can show is decoded.
pub fn excerpt_bytes(b: &[u8]) -> String {
    let cut = b.len().min(4 * MAX_ECHO_CHARS);
    escaped(&String::from_utf8_lossy(&b[..cut]), b.len(), MAX_ECHO_CHARS)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bidirectional overrides and isolates are escaped like control
    /// characters; ordinary non-ASCII text is not.
    #[test]
    fn bidi_characters_are_escaped() {
        assert_eq!(excerpt("a\u{202e}b\u{2066}c"), "a\\u{202e}b\\u{2066}c");
        assert_eq!(excerpt("μ ≤ 1/2"), "μ ≤ 1/2");
        let long = "é".repeat(500);
        let cut = excerpt_within(&long, 300);
        assert!(
            cut.starts_with(&"é".repeat(300)) && cut.ends_with("… (1000 bytes)"),
            "{cut}"
        );
    }

    #[test]
    fn excerpts_are_short_and_escaped() {
        assert_eq!(excerpt("abc"), "abc");
        assert_eq!(excerpt("a\0b\x1b[31mc\n"), "a\\u{0}b\\u{1b}[31mc\\n");
        let long = "x".repeat(100_000_000 / 1000);
        let e = excerpt(&long);
        assert!(
            e.starts_with(&"x".repeat(MAX_ECHO_CHARS)) && e.ends_with("… (100000 bytes)"),
            "{e}"
        );
        assert!(e.chars().count() < 70);
        assert_eq!(quote("1\u{7}"), "\"1\\u{7}\"");
        let b = excerpt_bytes(&[b'a'; 1000]);
        assert!(b.ends_with("… (1000 bytes)") && b.len() < 70, "{b}");
        assert_eq!(excerpt_bytes(b"ab\xffc"), "ab\u{fffd}c");
        // Escapes count as shown: 45 control characters echo as one short excerpt.
        let ctl = excerpt(&"\u{14}".repeat(45));
        assert!(
            ctl.chars().count() < 70 && ctl.ends_with("… (45 bytes)"),
            "{ctl}"
        );
        assert!(!Error::param("mu", "\x1b[2J", "x")
            .to_string()
            .contains('\x1b'));
    }
}
