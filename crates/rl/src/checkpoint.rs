//! The checkpoint format: a self-describing byte blob of both networks, both optimisers' states
//! and the counters (the run's, and each env's composer totals).

use burn::prelude::*;

use crate::composer::{COMPOSER_COUNTERS, ComposerTotals};
use crate::error::RlError;
use crate::update::ActorCritic;

/// Everything a learner needs to continue exactly: both networks, both optimisers' states and
/// the counters. The learner's random streams are derived from (seed, fit), so no RNG state is
/// stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The run's seed.
    pub seed: u64,
    /// Fits completed.
    pub fit: usize,
    /// Env steps so far.
    pub env_steps: usize,
    actor: Vec<u8>,
    critic: Vec<u8>,
    actor_opt: Vec<u8>,
    critic_opt: Vec<u8>,
    /// Each env's composer totals at the end of fit `fit` (empty in a checkpoint written before
    /// they were kept), which a resumed run's composers continue from.
    pub composers: Vec<ComposerTotals>,
}

fn record_error(e: burn::store::RecordError) -> RlError {
    RlError::Checkpoint(e.to_string())
}

impl Checkpoint {
    /// The learner's state after `fit` fits and `env_steps` steps of the run seeded `seed`.
    pub(crate) fn take(
        learner: &ActorCritic,
        seed: u64,
        fit: usize,
        env_steps: usize,
        composers: Vec<ComposerTotals>,
    ) -> Result<Self, RlError> {
        let record = |bytes: Result<burn::tensor::Bytes, _>| bytes.map(|b| b.to_vec());
        Ok(Self {
            seed,
            fit,
            env_steps,
            actor: record(learner.actor.clone().into_record().into_bytes())
                .map_err(record_error)?,
            critic: record(learner.critic.clone().into_record().into_bytes())
                .map_err(record_error)?,
            actor_opt: record(learner.actor_opt.into_bytes()).map_err(record_error)?,
            critic_opt: record(learner.critic_opt.into_bytes()).map_err(record_error)?,
            composers,
        })
    }

    /// `learner` with the networks and optimiser states of this checkpoint.
    pub(crate) fn load_into(&self, learner: &ActorCritic) -> Result<ActorCritic, RlError> {
        let bytes = |v: &[u8]| burn::tensor::Bytes::from_bytes_vec(v.to_vec());
        let record =
            |v: &[u8]| burn::store::ModuleRecord::from_bytes(bytes(v)).map_err(record_error);
        Ok(ActorCritic {
            actor: learner
                .actor
                .clone()
                .try_load_record(record(&self.actor)?)
                .map_err(record_error)?,
            critic: learner
                .critic
                .clone()
                .try_load_record(record(&self.critic)?)
                .map_err(record_error)?,
            actor_opt: learner
                .actor_opt
                .clone()
                .from_bytes(bytes(&self.actor_opt))
                .map_err(record_error)?,
            critic_opt: learner
                .critic_opt
                .clone()
                .from_bytes(bytes(&self.critic_opt))
                .map_err(record_error)?,
        })
    }
}

/// A checkpoint file's envelope around any learner's state ([`crate::Learner::state`]): these
/// magic bytes, the state, and the CRC-32 of both.
const SEALED_MAGIC: &[u8; 8] = b"CEPRLST1";

/// Any learner's state as a checkpoint file holds it: the state between the magic `CEPRLST1`
/// and a CRC-32 of everything before, so that a truncated or garbled file is told from an intact
/// one whatever the learner writes. [`unseal`] reads it back.
pub fn seal(state: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(state.len() + 12);
    out.extend_from_slice(SEALED_MAGIC);
    out.extend_from_slice(state);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// The learner's state in a checkpoint file's `bytes`: checked against its checksum when
/// [`seal`]ed, as it stands otherwise (a file an earlier version wrote: the learner's own bytes).
///
/// # Errors
/// A sealed file whose checksum fails (truncated or garbled).
pub fn unseal(bytes: &[u8]) -> Result<&[u8], RlError> {
    if !bytes.starts_with(SEALED_MAGIC) {
        return Ok(bytes);
    }
    let bad = || RlError::Checkpoint("checksum mismatch (the file is truncated or garbled)".into());
    let split = bytes
        .len()
        .checked_sub(4)
        .filter(|&s| s >= 8)
        .ok_or_else(bad)?;
    let (body, crc) = bytes.split_at(split);
    if crc32fast::hash(body).to_le_bytes() != crc {
        return Err(bad());
    }
    Ok(&body[8..])
}

/// The format since checkpoints carry a checksum: the body of [`LEGACY_MAGIC`] then the CRC-32
/// of everything before it (crc32fast), so a garbled file is told from an intact one.
const CHECKPOINT_MAGIC: &[u8; 8] = b"CEPRLCK2";
/// The first format, without a checksum; still read.
const LEGACY_MAGIC: &[u8; 8] = b"CEPRLCK1";

impl Checkpoint {
    /// One self-describing byte blob: magic, counters, five length-prefixed parts (the two
    /// networks, the two optimisers' states, each env's composer totals), and the CRC-32 of all
    /// of it.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = CHECKPOINT_MAGIC.to_vec();
        for v in [self.seed, self.fit as u64, self.env_steps as u64] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let composers: Vec<u8> = self
            .composers
            .iter()
            .flat_map(|t| t.counters())
            .flat_map(|(_, v)| v.to_le_bytes())
            .collect();
        for part in [
            &self.actor,
            &self.critic,
            &self.actor_opt,
            &self.critic_opt,
            &composers,
        ] {
            out.extend_from_slice(&(part.len() as u64).to_le_bytes());
            out.extend_from_slice(part);
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Parses [`Checkpoint::to_bytes`], [`seal`]ed (a checkpoint file) or not; a truncated or
    /// foreign blob is an error, never a panic.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, RlError> {
        let bytes = unseal(bytes)?;
        let bad = |why: &str| RlError::Checkpoint(format!("not a cep-rl checkpoint: {why}"));
        let bytes = match bytes.get(..8) {
            Some(m) if m == CHECKPOINT_MAGIC.as_slice() => {
                let Some(split) = bytes.len().checked_sub(4).filter(|&s| s >= 8) else {
                    return Err(bad("truncated header"));
                };
                let (body, crc) = bytes.split_at(split);
                if crc32fast::hash(body).to_le_bytes() != crc {
                    return Err(bad("checksum mismatch (the file is truncated or garbled)"));
                }
                body
            }
            Some(m) if m == LEGACY_MAGIC.as_slice() => bytes,
            _ => return Err(bad("wrong magic bytes")),
        };
        let mut at = 8;
        let mut word = || -> Result<u64, RlError> {
            let w = bytes
                .get(at..at + 8)
                .ok_or_else(|| bad("truncated header"))?;
            at += 8;
            Ok(u64::from_le_bytes(w.try_into().expect("8 bytes")))
        };
        let (seed, fit, env_steps) = (word()?, word()? as usize, word()? as usize);
        let mut parts = Vec::new();
        // Four parts, then the composers' totals (a fifth part since they were kept).
        while parts.len() < 5 && (parts.len() < 4 || at < bytes.len()) {
            let len = bytes
                .get(at..at + 8)
                .ok_or_else(|| bad("truncated part length"))?;
            let len = u64::from_le_bytes(len.try_into().expect("8 bytes")) as usize;
            at += 8;
            let part = bytes
                .get(at..at.saturating_add(len))
                .ok_or_else(|| bad("truncated part"))?;
            parts.push(part.to_vec());
            at += len;
        }
        if at != bytes.len() {
            return Err(bad("trailing bytes"));
        }
        let composers = if parts.len() == 5 {
            let part = parts.pop().expect("5 parts");
            let width = COMPOSER_COUNTERS.len() * 8;
            if part.len() % width != 0 {
                return Err(bad("composer totals of a wrong length"));
            }
            part.chunks(width)
                .map(|env| {
                    let values: Vec<(&'static str, f64)> = COMPOSER_COUNTERS
                        .iter()
                        .zip(env.chunks(8))
                        .map(|(n, b)| (*n, f64::from_le_bytes(b.try_into().expect("8 bytes"))))
                        .collect();
                    ComposerTotals::from_counters(&values).expect("every counter is read")
                })
                .collect()
        } else {
            Vec::new()
        };
        let critic_opt = parts.pop().expect("4 parts");
        let actor_opt = parts.pop().expect("4 parts");
        let critic = parts.pop().expect("4 parts");
        let actor = parts.pop().expect("4 parts");
        Ok(Self {
            seed,
            fit,
            env_steps,
            actor,
            critic,
            actor_opt,
            critic_opt,
            composers,
        })
    }
}
