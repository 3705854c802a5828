//! An experiment's trials split into blocks that run apart (in other processes, on other
//! machines) and one report assembled from their outcomes, equal to the report of the
//! whole run made here.
//!
//! [`run_block`] runs the experiment with [`TrialSource::Block`]: every part (each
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

use super::trial_source::{Assembly, Block, BlockError, BlockRun, RunKey, TrialSource};
use super::{Context, ExperimentError, Report, Spec};

/// The run experiment `spec` makes with `ctx`.
fn run_key(spec: &Spec, ctx: &Context) -> RunKey {
    RunKey {
        experiment: spec.name.to_string(),
        seed: ctx.seed,
        trials: ctx.trials,
        quick: ctx.quick,
        set: ctx.settings.iter().map(ToString::to_string).collect(),
    }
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
    let block = BlockRun::new(first, count);
    let block_ctx = Context {
        source: TrialSource::Block(&block),
        ..*ctx
    };
    (spec.run)(&block_ctx)?;
    Ok(Block {
        run: run_key(spec, ctx),
        first,
        count,
        parts: block.into_parts(),
    })
}

/// The report of experiment `spec` run with `ctx` (its source is replaced), made from
/// the outcomes of `blocks` (of this run, together covering every trial of every part)
/// without simulating: equal to the report of the whole run here (outside timing).
pub fn assemble(spec: &Spec, ctx: &Context, blocks: Vec<Block>) -> Result<Report, ExperimentError> {
    let key = run_key(spec, ctx);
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
            let blocks = blocks_of(spec, &one, 1);
            // Every trial of every part came from exactly one block.
            let ran: u64 = blocks
                .iter()
                .flat_map(|b| &b.parts)
                .map(|p| p.outcomes.len() as u64)
                .sum();
            let plans: u64 = blocks[0].parts.iter().map(|p| p.planned).sum();
            match assemble(spec, &ctx, blocks) {
                Ok(r) => {
                    assert_eq!(json(&r), json(&local), "{}", spec.name);
                    assert!(ran > 0 && ran == plans, "{}: {ran} of {plans}", spec.name);
                }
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
}
