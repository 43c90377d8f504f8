//! Rerun recordings (the `viewer` feature): lifecycle's ([`lifecycle::viewer`]: a run's
//! evaluation episodes, a policy's episode, reading a recording back), and the reactive
//! benchmark's episodes ([`record_bench`], `train reactive --rerun`), which live here, beside
//! the benchmark's command, so that lifecycle needs no part of the benchmark.

mod reaching;

pub use lifecycle::viewer::*;
pub use reaching::{RecordedEpisode, record_bench};
