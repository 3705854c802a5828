//! Where an experiment's parts get their trials' outcomes ([`TrialSource`]): simulated
//! here, one block of trial indices simulated and kept, or all taken from blocks run
//! apart; the blocks themselves ([`Block`], as CBOR bytes) and their assembly part by
//! part ([`Assembly`]). [`super::blocks`] runs an experiment in these modes.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use ciborium::Value;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Where the parts of an experiment get their trials' outcomes.
#[derive(Clone, Copy, Default)]
pub enum TrialSource<'a> {
    /// Every trial simulated here.
    #[default]
    Local,
    /// Only the trials of one block simulated, their outcomes kept.
    Block(&'a BlockRun),
    /// Nothing simulated: every outcome taken from blocks.
    Assemble(&'a Assembly),
}

impl TrialSource<'_> {
    /// The trial indices of a part of `planned` trials to simulate here.
    pub fn range(&self, planned: u64) -> Range<u64> {
        match self {
            Self::Local => 0..planned,
            Self::Block(b) => {
                let end = b.first.saturating_add(b.count).min(planned);
                b.first.min(end)..end
            }
            Self::Assemble(_) => 0..0,
        }
    }

    /// The outcomes of the trials of part `label` that ran here, `(trial index, outcome)`
    /// in index order, without their indices; under [`Self::Block`] they are also
    /// recorded, encoded, as the block's part.
    pub fn keep<T: Serialize>(
        &self,
        label: &str,
        fingerprint: u64,
        planned: u64,
        ran: Vec<(u64, T)>,
    ) -> Result<Vec<T>, BlockError> {
        if let Self::Block(block) = self {
            let outcomes = ran
                .iter()
                .map(|(trial, o)| Ok((*trial, encode(o)?)))
                .collect::<Result<_, BlockError>>()?;
            block.record(PartBlock {
                label: label.to_string(),
                fingerprint,
                planned,
                outcomes,
            });
        }
        Ok(ran.into_iter().map(|(_, o)| o).collect())
    }
}

/// What a block measured of one part.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartBlock {
    /// The part's label.
    pub label: String,
    /// The fingerprint of its setup ([`fingerprint`]).
    pub fingerprint: u64,
    /// Trials the part plans in the whole run.
    pub planned: u64,
    /// `(trial index, outcome)` of its trials in the block that finished, in index order;
    /// each outcome is the part's own type ([`encode`]).
    pub outcomes: Vec<(u64, Value)>,
}

/// Which run a block belongs to: blocks of different runs are never mixed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunKey {
    /// The experiment's name.
    pub experiment: String,
    /// Master seed.
    pub seed: u64,
    /// Trials per part, if given.
    pub trials: Option<u64>,
    /// The small version.
    pub quick: bool,
    /// The `--set` settings, as written.
    pub set: Vec<String>,
}

/// The outcomes of one block of an experiment's trials.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Block {
    /// The run it is a block of.
    pub run: RunKey,
    /// Its first trial index.
    pub first: u64,
    /// Trial indices it covers (`first .. first + count`, each part clipped to its plan).
    pub count: u64,
    /// Every part the experiment ran, in the order it ran them.
    pub parts: Vec<PartBlock>,
}

impl Block {
    /// The block as CBOR: every float keeps its bits (NaN included), unlike JSON.
    pub fn to_bytes(&self) -> Result<Vec<u8>, BlockError> {
        let mut out = Vec::new();
        ciborium::into_writer(self, &mut out).map_err(|e| BlockError::Encode(e.to_string()))?;
        Ok(out)
    }

    /// A block from [`Self::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, BlockError> {
        ciborium::from_reader(bytes).map_err(|e| BlockError::Decode(e.to_string()))
    }

    /// Trial indices the run needs blocks for: the most trials any part plans.
    pub fn trials_needed(&self) -> u64 {
        self.parts.iter().map(|p| p.planned).max().unwrap_or(0)
    }
}

/// Why blocks cannot make a report.
#[derive(Debug, thiserror::Error)]
pub enum BlockError {
    /// A block could not be written.
    #[error("cannot encode a block's outcomes: {0}")]
    Encode(String),
    /// Bytes that are not a block.
    #[error("not a block of trial outcomes: {0}")]
    Decode(String),
    /// No blocks.
    #[error("no blocks to assemble: expected at least one")]
    NoBlocks,
    /// Blocks of another run (experiment, seed, trials, quick or settings differ).
    #[error("block of trials {first}.. belongs to another run: {found:?}, expected {expected:?}")]
    OtherRun {
        /// The block's first trial.
        first: u64,
        /// Its run.
        found: Box<RunKey>,
        /// The run being assembled.
        expected: Box<RunKey>,
    },
    /// A part set up from the results of earlier parts: blocks with partial results set
    /// it up differently from one another or from the whole run.
    #[error(
        "experiment {experiment} cannot be split into blocks: its part {index} ({label}) is \
         planned from the results of earlier parts, so blocks that ran part of the trials set \
         it up differently ({why})"
    )]
    Planned {
        /// The experiment.
        experiment: String,
        /// The part's position among the parts the experiment ran, 1-based.
        index: usize,
        /// Its label.
        label: String,
        /// What differed.
        why: String,
    },
    /// A trial no block ran.
    #[error(
        "part {label}: trial {trial} of {planned} is in no block: the blocks must cover trials 0..{planned}"
    )]
    Missing {
        /// The part.
        label: String,
        /// The trial index.
        trial: u64,
        /// Trials the part plans.
        planned: u64,
    },
    /// A trial run by two blocks.
    #[error("part {label}: trial {trial} is in more than one block")]
    Twice {
        /// The part.
        label: String,
        /// The trial index.
        trial: u64,
    },
    /// A trial's outcome that is not one of its part (a grid outcome for a physics part).
    #[error("part {label}: trial {trial}: not an outcome of this part: {message}")]
    Outcome {
        /// The part.
        label: String,
        /// The trial index.
        trial: u64,
        /// What the decoder said.
        message: String,
    },
}

/// A block being run: what its parts measured so far.
pub struct BlockRun {
    first: u64,
    count: u64,
    parts: Mutex<Vec<PartBlock>>,
}

impl BlockRun {
    /// The block of trial indices `first .. first + count`, nothing measured yet.
    pub fn new(first: u64, count: u64) -> Self {
        Self {
            first,
            count,
            parts: Mutex::new(Vec::new()),
        }
    }

    /// What its parts measured, in the order they ran.
    pub fn into_parts(self) -> Vec<PartBlock> {
        self.parts
            .into_inner()
            .unwrap_or_else(PoisonError::into_inner)
    }

    /// Keeps what a part measured of this block.
    pub fn record(&self, part: PartBlock) {
        self.parts
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(part);
    }
}

/// One part of an assembly: what the blocks agree it is, and its outcomes by trial index.
struct AssembledPart {
    label: String,
    fingerprint: u64,
    planned: u64,
    outcomes: Vec<Option<Value>>,
}

/// The blocks' outcomes, taken part by part as the experiment runs again.
pub struct Assembly {
    experiment: String,
    parts: Mutex<Vec<Option<AssembledPart>>>,
    next: AtomicUsize,
}

impl Assembly {
    /// The outcomes of `blocks` by part and trial, checked to agree on every part.
    pub fn of(experiment: &str, blocks: Vec<Block>) -> Result<Self, BlockError> {
        let mut parts: Vec<AssembledPart> = Vec::new();
        let planned_error = |index: usize, label: &str, why: String| BlockError::Planned {
            experiment: experiment.to_string(),
            index: index + 1,
            label: label.to_string(),
            why,
        };
        let count = blocks.first().map_or(0, |b| b.parts.len());
        for block in blocks {
            if block.parts.len() != count {
                let index = count.min(block.parts.len());
                // The first part one of them ran and the other did not.
                let label = block.parts.get(index).map_or_else(
                    || {
                        parts
                            .get(index)
                            .map_or_else(String::new, |p| p.label.clone())
                    },
                    |p| p.label.clone(),
                );
                return Err(planned_error(
                    index,
                    &label,
                    format!("blocks ran {count} and {} parts", block.parts.len()),
                ));
            }
            for (i, part) in block.parts.into_iter().enumerate() {
                if i == parts.len() {
                    parts.push(AssembledPart {
                        label: part.label.clone(),
                        fingerprint: part.fingerprint,
                        planned: part.planned,
                        outcomes: Vec::new(),
                    });
                    parts[i]
                        .outcomes
                        .resize_with(usize::try_from(part.planned).unwrap_or(0), || None);
                }
                let a = &mut parts[i];
                if a.label != part.label {
                    return Err(planned_error(
                        i,
                        &a.label,
                        format!("another block ran {:?} in its place", part.label),
                    ));
                }
                if (a.fingerprint, a.planned) != (part.fingerprint, part.planned) {
                    return Err(planned_error(
                        i,
                        &a.label,
                        "blocks gave it different setups".to_string(),
                    ));
                }
                for (trial, outcome) in part.outcomes {
                    let slot = usize::try_from(trial)
                        .ok()
                        .and_then(|t| a.outcomes.get_mut(t))
                        .ok_or_else(|| BlockError::Missing {
                            label: a.label.clone(),
                            trial,
                            planned: a.planned,
                        })?;
                    if slot.is_some() {
                        return Err(BlockError::Twice {
                            label: a.label.clone(),
                            trial,
                        });
                    }
                    *slot = Some(outcome);
                }
            }
        }
        Ok(Self {
            experiment: experiment.to_string(),
            parts: Mutex::new(parts.into_iter().map(Some).collect()),
            next: AtomicUsize::new(0),
        })
    }

    /// The outcomes, in trial order, of the next part the experiment runs: `label` with
    /// setup `fingerprint` and `planned` trials, which the blocks must have run alike.
    pub fn take<T: DeserializeOwned>(
        &self,
        label: &str,
        fingerprint: u64,
        planned: u64,
    ) -> Result<Vec<T>, BlockError> {
        let index = self.next.fetch_add(1, Ordering::Relaxed);
        let planned_error = |why: String| BlockError::Planned {
            experiment: self.experiment.clone(),
            index: index + 1,
            label: label.to_string(),
            why,
        };
        let part = self
            .parts
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get_mut(index)
            .and_then(Option::take)
            .ok_or_else(|| planned_error("the blocks did not run it".to_string()))?;
        if part.label != label {
            return Err(planned_error(format!(
                "the blocks ran {:?} in its place",
                part.label
            )));
        }
        if (part.fingerprint, part.planned) != (fingerprint, planned) {
            return Err(planned_error(
                "the blocks set it up differently from the whole run".to_string(),
            ));
        }
        part.outcomes
            .into_iter()
            .zip(0..)
            .map(|(o, trial)| {
                let o = o.ok_or_else(|| BlockError::Missing {
                    label: label.to_string(),
                    trial,
                    planned,
                })?;
                o.deserialized().map_err(|e| BlockError::Outcome {
                    label: label.to_string(),
                    trial,
                    message: e.to_string(),
                })
            })
            .collect()
    }

    /// Every part of the blocks was taken.
    pub fn finish(&self) -> Result<(), BlockError> {
        let parts = self.parts.lock().unwrap_or_else(PoisonError::into_inner);
        let taken = self.next.load(Ordering::Relaxed);
        match parts
            .get(taken..)
            .and_then(|rest| rest.iter().flatten().next())
        {
            Some(p) => Err(BlockError::Planned {
                experiment: self.experiment.clone(),
                index: taken + 1,
                label: p.label.clone(),
                why: "the whole run does not run it".to_string(),
            }),
            None => Ok(()),
        }
    }
}

/// A trial's outcome as it is kept in a block: every float with its bits.
pub fn encode<T: Serialize>(outcome: &T) -> Result<Value, BlockError> {
    Value::serialized(outcome).map_err(|e| BlockError::Encode(e.to_string()))
}

/// A 64-bit FNV-1a hash of `setup` (a part's setup as `Debug` text, whose floats are
/// printed exactly): the same in every process, unlike std's `DefaultHasher`, which is
/// not promised to be stable.
pub fn fingerprint(setup: &str) -> u64 {
    setup.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use ant_core::grid_sim::GridOutcome;

    use super::*;

    #[test]
    fn the_fingerprint_is_fnv_1a() {
        // The reference values of FNV-1a 64.
        assert_eq!(fingerprint(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fingerprint("a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn a_block_range_is_clipped_to_the_part() {
        let block = BlockRun::new(4, 3);
        let source = TrialSource::Block(&block);
        assert_eq!(source.range(10), 4..7);
        assert_eq!(source.range(5), 4..5);
        assert_eq!(source.range(2), 2..2);
        assert_eq!(TrialSource::Local.range(3), 0..3);
    }

    /// A float's bits survive a block's bytes: NaN, infinities, -0 and subnormals.
    #[test]
    fn a_block_keeps_every_float() {
        let values = [f64::NAN, f64::INFINITY, -0.0, 5e-324, 0.1, 1.0 / 3.0];
        let outcome = GridOutcome {
            cover_times: values.to_vec(),
            steps: 1,
            robot_steps: 1,
            completed: 0,
            hit_step_cap: false,
            covered_fraction: f64::NAN,
            live_robots: 1,
        };
        let block = Block {
            run: RunKey {
                experiment: "x".into(),
                seed: 1,
                trials: None,
                quick: false,
                set: Vec::new(),
            },
            first: 0,
            count: 1,
            parts: vec![PartBlock {
                label: "p".into(),
                fingerprint: 1,
                planned: 1,
                outcomes: vec![(0, encode(&outcome).unwrap())],
            }],
        };
        let back = Block::from_bytes(&block.to_bytes().unwrap()).unwrap();
        let g: GridOutcome = back.parts[0].outcomes[0].1.deserialized().unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&g.cover_times), bits(&values));
        assert!(g.covered_fraction.is_nan());
    }
}
