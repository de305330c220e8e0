//! What a run leaves in its output folder, and the rules that keep it intact: the run's [`Status`] and
//! [`Summary`] (`summary.json`), the `Checkpoint` with its scene `Fingerprint`, the `series.csv` row
//! ([`StepRow`], also the recording's `/solver` message) and the truncation of the CSV files on resume, and
//! the folder's `RunLock` and the guard against writing over another run.
//!
//! Every file replaced whole goes through [`mps_io::write_atomic`]; the CSV files and the recording are
//! appended to and flushed. See `docs/robustness.md` for what a crash, a kill, a full disk or a reused folder
//! leaves behind.

mod checkpoint;
pub(crate) mod csv_format;
mod folder;
mod series;
mod status;
mod summary;

pub(crate) use checkpoint::{Checkpoint, CheckpointCheck, Fingerprint};
pub(crate) use csv_format::row_writer;
pub(crate) use folder::{RunLock, clear_previous_run, previous_run};
pub use series::StepRow;
pub(crate) use series::{SERIES_HEADER, series_through_step, truncated_csv};
pub use status::Status;
pub use summary::{Counts, StopReason, Summary, SummaryError};
