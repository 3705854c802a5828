//! One seeded trial as `antcov sim` and the Python wheel run it: built from a scenario,
//! run until a stop rule, its covered fraction sampled, summed up as a [`TrialOutcome`].

use super::{
    EventKind, FractionSampler, Recorder, RobotId, SimError, Simulation, StopReason, Until,
};
use crate::scenario::Scenario;

/// What one trial leaves behind.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialOutcome {
    /// Duration of each completed coverage, seconds.
    pub cover_times: Vec<f64>,
    /// Covered fraction of the coverage in progress every `sample_every` seconds from 0.
    pub fraction: Vec<f64>,
    /// Simulated time at the end, seconds.
    pub sim_seconds: f64,
    /// Physics steps taken.
    pub steps: u64,
    /// Why it stopped.
    pub stop: StopReason,
    /// When each robot became stuck: (time, robot).
    pub stuck: Vec<(f64, RobotId)>,
    /// Faults that came due but could not be applied: (time, the fault and why).
    pub faults_skipped: Vec<(f64, String)>,
}

impl Simulation {
    /// Runs `scenario` until `until`, sampling the covered fraction every `sample_every`
    /// seconds; `recorder` also sees the run (from its start). The simulation comes back
    /// too, for recorders that finish with its final state (a log).
    pub fn trial<R: Recorder>(
        scenario: &Scenario,
        until: &Until<'_>,
        sample_every: f64,
        recorder: &mut R,
    ) -> Result<(TrialOutcome, Simulation), SimError> {
        let mut sim = Simulation::new(scenario)?;
        let mut recorders = (FractionSampler::new(sample_every, usize::MAX), recorder);
        recorders.on_begin(&sim);
        let stop = sim.run(until, &mut recorders);
        let outcome = TrialOutcome {
            cover_times: sim.coverage().cover_times(),
            fraction: recorders.0.into_samples(),
            sim_seconds: sim.time(),
            steps: sim.steps(),
            stop,
            stuck: sim
                .events()
                .iter()
                .filter_map(|e| match e.kind {
                    EventKind::Stuck { robot, .. } => Some((e.time, robot)),
                    _ => None,
                })
                .collect(),
            faults_skipped: sim
                .events()
                .iter()
                .filter(|e| matches!(e.kind, EventKind::FaultSkipped { .. }))
                .map(|e| (e.time, e.kind.to_string()))
                .collect(),
        };
        Ok((outcome, sim))
    }
}
