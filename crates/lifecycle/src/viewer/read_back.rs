//! A recording read back with rerun's own decoder (`re_log_encoding`, the SDK's version): what
//! the viewer would load, as entities and their values on the [`STEP`] timeline.

use std::collections::BTreeSet;
use std::path::Path;

use rerun::log::{Chunk, LogMsg};
use rerun::{ComponentDescriptor, TimelineName};

use super::{STEP, recording_error};
use crate::error::TrainError;

/// The data chunks of a recording file (its blueprint aside).
pub struct ReadBack {
    chunks: Vec<Chunk>,
}

impl ReadBack {
    /// Decodes the file at `path`.
    pub fn open(path: &Path) -> Result<Self, TrainError> {
        let file = std::fs::File::open(path).map_err(crate::error::io(path))?;
        let mut chunks = Vec::new();
        for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
            let msg = msg.map_err(|e| recording_error(path, e))?;
            if let LogMsg::ArrowMsg(store, arrow) = msg
                && store.kind() == rerun::StoreKind::Recording
            {
                chunks.push(Chunk::from_arrow_msg(&arrow).map_err(|e| recording_error(path, e))?);
            }
        }
        Ok(Self { chunks })
    }

    /// Every entity path that holds data, without the leading `/`.
    pub fn entities(&self) -> BTreeSet<String> {
        self.chunks
            .iter()
            .filter(|c| c.num_rows() > 0)
            .map(|c| {
                c.entity_path()
                    .to_string()
                    .trim_start_matches('/')
                    .to_owned()
            })
            .collect()
    }

    /// The rows of `component` at `entity`, as (step, values) in step order; a static row
    /// has step `i64::MIN`.
    fn rows<C: rerun::Component + Clone>(
        &self,
        entity: &str,
        component: &ComponentDescriptor,
    ) -> Vec<(i64, Vec<C>)> {
        let path = rerun::EntityPath::from(entity);
        let step = TimelineName::from(STEP);
        let mut out: Vec<(i64, Vec<C>)> = self
            .chunks
            .iter()
            .filter(|c| *c.entity_path() == path)
            .flat_map(|c| {
                let at = c.iter_component_indices(step, component.component);
                let values = c.iter_component::<C>(component.component);
                at.zip(values)
                    .map(|((t, _), v)| (t.as_i64(), v.to_vec()))
                    .collect::<Vec<_>>()
            })
            .collect();
        out.sort_by_key(|(t, _)| *t);
        out
    }

    /// The scalar series at `entity`: (step, value).
    pub fn scalars(&self, entity: &str) -> Vec<(i64, f64)> {
        self.rows::<rerun::components::Scalar>(entity, &rerun::Scalars::descriptor_scalars())
            .into_iter()
            .filter_map(|(t, v)| Some((t, v.first()?.0.0)))
            .collect()
    }

    /// The translations of the transform at `entity`: (step, [x, y, z]).
    pub fn translations(&self, entity: &str) -> Vec<(i64, [f32; 3])> {
        self.rows::<rerun::components::Translation3D>(
            entity,
            &rerun::Transform3D::descriptor_translation(),
        )
        .into_iter()
        .filter_map(|(t, v)| Some((t, v.first()?.0.0)))
        .collect()
    }

    /// The points at `entity`: (step, every point of that row).
    pub fn points(&self, entity: &str) -> Vec<(i64, Vec<[f32; 3]>)> {
        self.rows::<rerun::components::Position3D>(entity, &rerun::Points3D::descriptor_positions())
            .into_iter()
            .map(|(t, v)| (t, v.into_iter().map(|p| p.0.0).collect()))
            .collect()
    }
}
