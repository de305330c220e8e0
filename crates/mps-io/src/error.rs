//! The one error type of the crate.

use std::path::PathBuf;
use thiserror::Error;

/// Everything that can go wrong while writing or reading a frame, a collection or a recording.
#[derive(Debug, Error)]
pub enum IoError {
    /// A file or directory could not be created, written, flushed or renamed into place. `action` says
    /// which of these failed and `path` is the file or directory concerned (for a rename, the target).
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done: `"create directory"`, `"write"` or `"rename into place"`.
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },

    /// A field of `Particles` does not have one entry per particle (the length of `position`). Nothing was
    /// written.
    #[error(
        "particle field `{field}` has {len} entries but there are {expected} particles (the length of \
         `position`); every field of Particles must have one entry per particle"
    )]
    FieldLength {
        /// Name of the `Particles` field.
        field: &'static str,
        /// Its length.
        len: usize,
        /// The particle count.
        expected: usize,
    },

    /// A body id does not fit the `Int32` `body_id` array (only `NO_BODY` is mapped, to -1). Nothing was
    /// written.
    #[error(
        "particle id {id} has body {body}, which does not fit the Int32 body_id array; body ids must be \
         at most {max} or NO_BODY",
        max = i32::MAX
    )]
    BodyOutOfRange {
        /// `id` of the particle.
        id: u32,
        /// Its body.
        body: u32,
    },

    /// The frame time is NaN or infinite, which ParaView cannot order. Nothing was written.
    #[error("frame time {time} s is not finite; pass the simulation time of the frame")]
    NonFiniteTime {
        /// The time passed.
        time: f64,
    },

    /// The series name passed to `PvdSeries::create` is empty or contains characters other than ASCII
    /// letters, digits, `-`, `_` and `.`; it is used as a file name and inside the `.pvd` XML.
    #[error(
        "series name {name:?} is not usable as a file name: use a non-empty name of ASCII letters, digits, \
         '-', '_' and '.'"
    )]
    InvalidName {
        /// The name passed.
        name: String,
    },

    /// An extra point-data array whose name is not usable.
    #[error(
        "point field name {name:?} is not usable: use a non-empty name of ASCII letters, digits and '_' that is \
         not one of velocity, pressure, number_density, kind, body_id, id"
    )]
    InvalidFieldName {
        /// The name passed.
        name: String,
    },

    /// The MCAP writer failed.
    #[error("cannot write the MCAP recording {path}: {message}")]
    Mcap {
        /// The recording's path.
        path: std::path::PathBuf,
        /// The writer's error.
        message: String,
    },

    /// An extra point-data array of the wrong length.
    #[error(
        "point field `{name}` has {len} values but there are {expected} particles; give one per particle"
    )]
    ExtraFieldLength {
        /// Name of the field.
        name: String,
        /// Its length.
        len: usize,
        /// The particle count.
        expected: usize,
    },

    /// A `.vtp` or `.pvd` file could be read but is not a document this crate's reader understands: not
    /// VTK XML, not PolyData / Collection, compressed, appended or big-endian data, an unknown `DataArray`
    /// type, bad base64, a byte count that does not match the array size, or an unparsable number.
    #[error(
        "cannot read {}: {reason}; the reader accepts the VTK XML files written by mps-io (PolyData with \
         inline binary or ascii, uncompressed, little-endian DataArrays, and .pvd collections)",
        path.display()
    )]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong, in words.
        reason: String,
    },

    /// A `.vtp` file lacks an array the reader needs (`Points`, the point data `velocity`, or the field
    /// data `TimeValue`).
    #[error(
        "{} has no `{array}` array; it is not a particle frame written by mps-io's write_vtp (rewrite it \
         with a current mps-driver run using --set output.frames_every=N)",
        path.display()
    )]
    MissingArray {
        /// The file.
        path: PathBuf,
        /// Name of the missing `DataArray`.
        array: &'static str,
    },
}
