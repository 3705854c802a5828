//! An experiment's trials split into blocks that run apart (in other processes, on other
//! machines) and one report assembled from their outcomes, equal to the report of the
//! whole run made here.
//!
//! A block runs the experiment with [`TrialSource::Block`]: every part (each
//! [`PhysicsPart`](super::physics_part::PhysicsPart) and
//! [`GridPart`](super::grid_part::GridPart)) runs only its trials of index
//! `first .. first + count`, with the seeds of the whole run (`Plan::trial(index)`), and
//! its outcomes are kept by part (in the order the experiment runs its parts) and trial
//! index; the block's own report, made from partial data, is dropped. [`assemble`] runs
//! the experiment again with [`TrialSource::Assemble`]: no trial is simulated, each part
//! takes its outcomes from the blocks, and the report is made once from all of them.
//!
//! That gives the local report only when every part is set up the same way whatever
//! trials the earlier parts had. A part planned from earlier parts' results (a sweep
//! that picks its next value from what it measured) is set up differently in the blocks
//! or in the assembly; each part's setup is fingerprinted, and a mismatch is
//! [`BlockError::Planned`], never a wrong report.

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use ant_core::grid_sim::GridOutcome;
use serde::{Deserialize, Serialize};

use super::physics_part::PhysicsTrial;
use super::{Context, ExperimentError, Report, Spec};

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
}

/// The outcome of one trial of a part.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Outcome {
    /// A grid part's trial.
    Grid(GridOutcome),
    /// A physics part's trial.
    Physics(PhysicsTrial),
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
    /// `(trial index, outcome)` of its trials in the block that finished, in index order.
    pub outcomes: Vec<(u64, Outcome)>,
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

impl RunKey {
    fn of(spec: &Spec, ctx: &Context) -> Self {
        Self {
            experiment: spec.name.to_string(),
            seed: ctx.seed,
            trials: ctx.trials,
            quick: ctx.quick,
            set: ctx.settings.iter().map(ToString::to_string).collect(),
        }
    }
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
    /// An outcome of the wrong kind for its part (a grid outcome for a physics part).
    #[error("part {label}: trial {trial} has a {found} outcome, expected a {expected} one")]
    Kind {
        /// The part.
        label: String,
        /// The trial index.
        trial: u64,
        /// What it has.
        found: &'static str,
        /// What the part runs.
        expected: &'static str,
    },
}

/// A block being run: what its parts measured so far.
pub struct BlockRun {
    first: u64,
    count: u64,
    parts: Mutex<Vec<PartBlock>>,
}

impl BlockRun {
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
    outcomes: Vec<Option<Outcome>>,
}

/// The blocks' outcomes, taken part by part as the experiment runs again.
pub struct Assembly {
    experiment: String,
    parts: Mutex<Vec<Option<AssembledPart>>>,
    next: AtomicUsize,
}

impl Assembly {
    /// The outcomes of `blocks` by part and trial, checked to agree on every part.
    fn of(experiment: &str, blocks: Vec<Block>) -> Result<Self, BlockError> {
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
                    || parts.get(index).map_or_else(String::new, |p| p.label.clone()),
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
    pub fn take(
        &self,
        label: &str,
        fingerprint: u64,
        planned: u64,
    ) -> Result<Vec<Outcome>, BlockError> {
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
                o.ok_or_else(|| BlockError::Missing {
                    label: label.to_string(),
                    trial,
                    planned,
                })
            })
            .collect()
    }

    /// Every part of the blocks was taken.
    fn finish(&self) -> Result<(), BlockError> {
        let parts = self.parts.lock().unwrap_or_else(PoisonError::into_inner);
        let taken = self.next.load(Ordering::Relaxed);
        match parts.get(taken..).and_then(|rest| rest.iter().flatten().next()) {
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

impl Outcome {
    fn kind(&self) -> &'static str {
        match self {
            Self::Grid(_) => "grid",
            Self::Physics(_) => "physics",
        }
    }

    /// The grid outcome of trial `trial` of part `label`.
    pub fn into_grid(self, label: &str, trial: u64) -> Result<GridOutcome, BlockError> {
        match self {
            Self::Grid(g) => Ok(g),
            other => Err(BlockError::Kind {
                label: label.to_string(),
                trial,
                found: other.kind(),
                expected: "grid",
            }),
        }
    }

    /// The physics outcome of trial `trial` of part `label`.
    pub fn into_physics(self, label: &str, trial: u64) -> Result<PhysicsTrial, BlockError> {
        match self {
            Self::Physics(p) => Ok(p),
            other => Err(BlockError::Kind {
                label: label.to_string(),
                trial,
                found: other.kind(),
                expected: "physics",
            }),
        }
    }
}

/// A 64-bit FNV-1a hash of `setup` (a part's setup as `Debug` text, whose floats are
/// printed exactly): the same in every process, unlike std's `DefaultHasher`, which is
/// not promised to be stable.
pub fn fingerprint(setup: &str) -> u64 {
    setup.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Runs the trials `first .. first + count` of every part of experiment `spec` with
/// `ctx` (its source is replaced) and returns their outcomes; the report made from them
/// is dropped. `count` must be at least 1.
pub fn run_block(
    spec: &Spec,
    ctx: &Context,
    first: u64,
    count: u64,
) -> Result<Block, ExperimentError> {
    let block = BlockRun {
        first,
        count,
        parts: Mutex::new(Vec::new()),
    };
    let block_ctx = Context {
        source: TrialSource::Block(&block),
        ..*ctx
    };
    (spec.run)(&block_ctx)?;
    Ok(Block {
        run: RunKey::of(spec, ctx),
        first,
        count,
        parts: block
            .parts
            .into_inner()
            .unwrap_or_else(PoisonError::into_inner),
    })
}

/// The report of experiment `spec` run with `ctx` (its source is replaced), made from
/// the outcomes of `blocks` (of this run, together covering every trial of every part)
/// without simulating: equal to the report of the whole run here (outside timing).
pub fn assemble(spec: &Spec, ctx: &Context, blocks: Vec<Block>) -> Result<Report, ExperimentError> {
    let key = RunKey::of(spec, ctx);
    if blocks.is_empty() {
        return Err(BlockError::NoBlocks.into());
    }
    if let Some(b) = blocks.iter().find(|b| b.run != key) {
        return Err(BlockError::OtherRun {
            first: b.first,
            found: Box::new(b.run.clone()),
            expected: Box::new(key),
        }
        .into());
    }
    let assembly = Assembly::of(spec.name, blocks)?;
    let assemble_ctx = Context {
        source: TrialSource::Assemble(&assembly),
        ..*ctx
    };
    let report = (spec.run)(&assemble_ctx)?;
    assembly.finish()?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;

    use super::*;
    use crate::experiments::EXPERIMENTS;

    /// Experiments whose later parts are planned from earlier parts' results: the sweep
    /// fits calibrate's k up to the saturation index its slips measured.
    const PLANNED: [&str; 1] = ["saturation-sensitivity"];

    /// Blocks of `chunk` trials of `spec` with `ctx`, each through its bytes, covering
    /// every trial index any part plans.
    fn blocks_of(spec: &Spec, ctx: &Context, chunk: u64) -> Vec<Block> {
        let mut blocks = Vec::new();
        let mut needed = chunk;
        let mut first = 0;
        while first < needed {
            let block = run_block(spec, ctx, first, chunk).unwrap();
            needed = needed.max(block.trials_needed());
            blocks.push(Block::from_bytes(&block.to_bytes().unwrap()).unwrap());
            first += chunk;
        }
        blocks
    }

    fn json(r: &Report) -> String {
        serde_json::to_string(r).unwrap()
    }

    /// Every experiment at its smallest: the report assembled from blocks of one trial
    /// (one thread each) equals the local report (two threads), or the experiment is
    /// refused as planned from earlier results.
    #[test]
    fn blocks_of_every_experiment_assemble_to_the_local_report() {
        let stop = AtomicBool::new(false);
        let mut planned = Vec::new();
        for spec in EXPERIMENTS {
            let ctx = Context {
                trials: Some(2),
                quick: true,
                threads: 2,
                ..Context::new(3, &stop)
            };
            let local = (spec.run)(&ctx).unwrap();
            let one = Context { threads: 1, ..ctx };
            match assemble(spec, &ctx, blocks_of(spec, &one, 1)) {
                Ok(r) => assert_eq!(json(&r), json(&local), "{}", spec.name),
                Err(ExperimentError::Blocks(e @ BlockError::Planned { .. })) => {
                    assert!(e.to_string().contains(spec.name), "{e}");
                    planned.push(spec.name);
                }
                Err(e) => panic!("{}: {e}", spec.name),
            }
        }
        assert_eq!(planned, PLANNED);
    }

    /// The block size and the threads do not matter; a block short, a block twice or a
    /// block of another run is refused with what is wrong.
    #[test]
    fn blocks_of_any_size_give_one_report_and_bad_blocks_are_refused() {
        let stop = AtomicBool::new(false);
        let spec = crate::experiments::find("kidnap").unwrap();
        let ctx = Context {
            trials: Some(5),
            quick: true,
            threads: 1,
            ..Context::new(8, &stop)
        };
        let local = json(&(spec.run)(&ctx).unwrap());
        for (chunk, threads) in [(2, 2), (5, 1), (7, 2)] {
            let blocks = blocks_of(spec, &Context { threads, ..ctx }, chunk);
            assert_eq!(json(&assemble(spec, &ctx, blocks).unwrap()), local);
        }
        let mut blocks = blocks_of(spec, &ctx, 2);
        let refused = |blocks: Vec<Block>| assemble(spec, &ctx, blocks).unwrap_err().to_string();
        let last = blocks.pop().unwrap();
        let e = refused(blocks.clone());
        assert!(e.contains("trial 4 of 5 is in no block"), "{e}");
        blocks.push(blocks[0].clone());
        assert!(refused(blocks).contains("trial 0 is in more than one block"));
        let other = Context { seed: 9, ..ctx };
        let e = assemble(spec, &other, vec![last]).unwrap_err().to_string();
        assert!(e.contains("belongs to another run"), "{e}");
        assert!(refused(Vec::new()).contains("no blocks"));
        assert!(
            Block::from_bytes(b"not cbor")
                .unwrap_err()
                .to_string()
                .contains("not a block")
        );
    }

    /// A float's bits survive a block's bytes: NaN, infinities, -0 and subnormals.
    #[test]
    fn a_block_keeps_every_float() {
        let values = [f64::NAN, f64::INFINITY, -0.0, 5e-324, 0.1, 1.0 / 3.0];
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
                outcomes: vec![(
                    0,
                    Outcome::Grid(GridOutcome {
                        cover_times: values.to_vec(),
                        steps: 1,
                        robot_steps: 1,
                        completed: 0,
                        hit_step_cap: false,
                        covered_fraction: f64::NAN,
                        live_robots: 1,
                    }),
                )],
            }],
        };
        let back = Block::from_bytes(&block.to_bytes().unwrap()).unwrap();
        let Outcome::Grid(g) = &back.parts[0].outcomes[0].1 else {
            panic!("a grid outcome");
        };
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&g.cover_times), bits(&values));
        assert!(g.covered_fraction.is_nan());
    }

    #[test]
    fn the_fingerprint_is_fnv_1a() {
        // The reference values of FNV-1a 64.
        assert_eq!(fingerprint(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fingerprint("a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn a_block_range_is_clipped_to_the_part() {
        let block = BlockRun {
            first: 4,
            count: 3,
            parts: Mutex::new(Vec::new()),
        };
        let source = TrialSource::Block(&block);
        assert_eq!(source.range(10), 4..7);
        assert_eq!(source.range(5), 4..5);
        assert_eq!(source.range(2), 2..2);
        assert_eq!(TrialSource::Local.range(3), 0..3);
    }
}
