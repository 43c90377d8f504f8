//! Rerun recordings of episodes (the `viewer` feature): PuckHit's arm, puck and table, any
//! env's bodies, and the policy's signals as scalar series, on the env's step timeline and in
//! seconds; [`Recording`] and its helpers write a recording of one's own the same way (the
//! reactive benchmark's, `train::viewer::record_bench`). Open a file with the viewer of the pinned version
//! ([`RERUN_VERSION`]): `pip install rerun-sdk==0.36.3 && rerun FILE.rrd`.
//!
//! - [`record_eval`]: a run's checkpoint, its evaluation episodes (`train eval --rerun`);
//! - [`record_policy`]: a policy's episode on a resolved run, what `run.record_every` records
//!   during training;
//! - [`ReadBack`]: a recording read back with the SDK's own decoder.

mod bodies;
mod puck_hit;
mod read_back;

use std::path::{Path, PathBuf};

use rerun::RecordingStream;

use crate::error::TrainError;

pub use puck_hit::{record_eval, record_policy};
pub use read_back::ReadBack;
/// The rerun SDK the recordings are written with (for a recording of your own beside ours).
pub use rerun;

pub use crate::RERUN_VERSION;
/// The application id every recording carries.
pub const APP_ID: &str = "cep_rl";
/// The env-step timeline: control steps since the recording began.
pub const STEP: &str = "step";
/// The timeline in seconds: [`STEP`] × the control period.
pub const TIME: &str = "time";

/// What a recording of PuckHit episodes ran: each episode's seed and return.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The file written.
    pub path: PathBuf,
    /// (seed, undiscounted return) of each episode, in order.
    pub episodes: Vec<(u64, f64)>,
    /// Control steps recorded, over all episodes (the timeline also gives each episode's start
    /// a step of its own).
    pub steps: usize,
}

/// A recording being written: into `<path>.part`, renamed onto `path` when it is complete, so
/// that a failed or interrupted recording leaves no file a viewer would open half-written.
pub struct Recording {
    rec: RecordingStream,
    part: PathBuf,
    path: PathBuf,
}

impl Recording {
    /// Starts the recording `path` named `name` (the viewer's recording title).
    pub fn create(path: &Path, name: &str) -> Result<Self, TrainError> {
        let part = path.with_extension("rrd.part");
        let rec = rerun::RecordingStreamBuilder::new(APP_ID)
            .recording_name(name)
            .save(&part)
            .map_err(|e| recording_error(path, e))?;
        Ok(Self {
            rec,
            part,
            path: path.to_path_buf(),
        })
    }

    /// Moves the timelines to control step `step` of period `dt` seconds.
    pub fn at(&self, step: usize, dt: f64) {
        self.rec.set_time_sequence(STEP, step as i64);
        self.rec.set_duration_secs(TIME, step as f64 * dt);
    }

    /// Logs `what` at `entity` at the current time.
    pub fn log(&self, entity: &str, what: &impl rerun::AsComponents) -> Result<(), TrainError> {
        self.rec
            .log(entity, what)
            .map_err(|e| recording_error(&self.path, e))
    }

    /// Logs `what` at `entity` for all times (geometry that does not move).
    pub fn log_static(
        &self,
        entity: &str,
        what: &impl rerun::AsComponents,
    ) -> Result<(), TrainError> {
        self.rec
            .log_static(entity, what)
            .map_err(|e| recording_error(&self.path, e))
    }

    /// Logs the scalar `value` at `entity` at the current time.
    pub fn scalar(&self, entity: &str, value: f64) -> Result<(), TrainError> {
        self.log(entity, &rerun::Scalars::single(value))
    }

    /// Sends the layout the viewer opens with.
    pub fn blueprint(&self, blueprint: rerun::blueprint::Blueprint) -> Result<(), TrainError> {
        blueprint
            .send(&self.rec, rerun::blueprint::BlueprintActivation::default())
            .map_err(|e| recording_error(&self.path, e))
    }

    /// Writes the rest out and puts the file in place.
    pub fn finish(self) -> Result<PathBuf, TrainError> {
        self.rec
            .flush_blocking()
            .map_err(|e| recording_error(&self.path, e))?;
        drop(self.rec);
        std::fs::rename(&self.part, &self.path).map_err(crate::error::io(&self.path))?;
        Ok(self.path)
    }
}

/// A rerun error on the recording `path`.
pub fn recording_error(
    path: &Path,
    e: impl std::error::Error + Send + Sync + 'static,
) -> TrainError {
    TrainError::Recording {
        path: path.to_path_buf(),
        source: Box::new(e),
    }
}

/// An sRGB colour.
pub fn rgb(r: u8, g: u8, b: u8) -> rerun::Color {
    rerun::Color::from_rgb(r, g, b)
}

/// A point in f64 as rerun's f32.
pub fn f32x3(p: [f64; 3]) -> [f32; 3] {
    p.map(|v| v as f32)
}

/// The layout every recording opens with: the 3-D view of `world` on the left, the signals'
/// plots (one per folder of `signals/`) stacked on the right, the timeline below; the
/// blueprint and selection panels start collapsed (a click opens them).
pub fn layout(plots: &[(&str, &str)]) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::components::PanelState;
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial3DView,
        TimeSeriesView, Vertical,
    };
    let series: Vec<ContainerLike> = plots
        .iter()
        .map(|(title, origin)| TimeSeriesView::new(*title).with_origin(*origin).into())
        .collect();
    Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("scene").with_origin("/world").into(),
            Vertical::new(series).into(),
        ])
        .with_column_shares([3.0, 2.0]),
    )
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
}
