//! Rebuilding a run from what it was given: its [`Scenario`] and the commands recorded in
//! its events, applied again at their steps.

use super::{Event, EventKind, Recorder, Simulation, Until};
use crate::command::{Command, CommandError};
use crate::scenario::Scenario;

/// The commands of a run as its events recorded them: `(step, command)`, in order.
pub fn recorded_commands(events: &[Event]) -> Vec<(u64, Command)> {
    events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Command { command } => Some((e.step, command.clone())),
            _ => None,
        })
        .collect()
}

/// Why a replay could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The scenario does not build.
    #[error(transparent)]
    Build(#[from] super::SimError),
    /// A command is listed before the one ahead of it, or before the step the replay is at.
    #[error(
        "command {index} is at step {step}, before step {previous} (the one ahead of it, or where the replay is)"
    )]
    OutOfOrder {
        /// Its index in the list.
        index: usize,
        /// Its step.
        step: u64,
        /// The step of the command before it, or where the replay was.
        previous: u64,
    },
    /// A command the run took is refused now: the log does not belong to this scenario.
    #[error("command {index} at step {step} is refused: {source}")]
    Refused {
        /// Its index in the list.
        index: usize,
        /// Its step.
        step: u64,
        /// Why.
        source: CommandError,
    },
}

impl Simulation {
    /// The run of `scenario` with `commands` applied at their steps, stepped to step
    /// `steps` (or to the last command's step, if later); `recorder` sees every step and
    /// event, as in the first run.
    pub fn replay<R: Recorder>(
        scenario: &Scenario,
        commands: &[(u64, Command)],
        steps: u64,
        recorder: &mut R,
    ) -> Result<Self, ReplayError> {
        let mut sim = Self::new(scenario)?;
        recorder.on_begin(&sim);
        sim.replay_more(commands, steps, recorder)?;
        Ok(sim)
    }

    /// Goes on replaying from the current step: `commands` (none before the current
    /// step) are applied at their steps, and the run is stepped to step `steps` (or to the
    /// last command's step, if later). A log that starts in the middle of a run (a server's
    /// rotated recording) is rebuilt this way: replayed unseen to its first step, then
    /// shown to its recorder from there.
    pub fn replay_more<R: Recorder>(
        &mut self,
        commands: &[(u64, Command)],
        steps: u64,
        recorder: &mut R,
    ) -> Result<(), ReplayError> {
        let mut previous = self.steps();
        for (index, (step, command)) in commands.iter().enumerate() {
            if *step < previous {
                return Err(ReplayError::OutOfOrder {
                    index,
                    step: *step,
                    previous,
                });
            }
            previous = *step;
            self.run(&Until::at_step(*step), recorder);
            self.apply(command.clone())
                .map_err(|source| ReplayError::Refused {
                    index,
                    step: *step,
                    source,
                })?;
        }
        self.run(&Until::at_step(steps), recorder);
        self.show_events(recorder);
        Ok(())
    }
}
