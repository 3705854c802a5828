//! Who watches a run: a [`Recorder`] sees every step and every event. `()` records nothing
//! and costs nothing; a pair records to both; [`ChannelRecorder`] forwards events to
//! another thread; [`FractionSampler`] samples the covered fraction at a fixed interval.

use std::sync::mpsc::{Sender, SyncSender, TrySendError};

use super::{Event, Simulation};

/// Watches a run: called once before it starts, after every step and for every event.
pub trait Recorder {
    /// Once, before the first step and before any command is applied: whoever starts a
    /// run calls it ([`Simulation::replay`] does), so a recorder can record the start.
    fn on_begin(&mut self, _sim: &Simulation) {}
    /// After each physics step.
    fn on_step(&mut self, _sim: &Simulation) {}
    /// When an event happens (it is also kept in [`Simulation::events`]).
    fn on_event(&mut self, _sim: &Simulation, _event: &Event) {}
}

impl Recorder for () {}

impl<R: Recorder + ?Sized> Recorder for &mut R {
    fn on_begin(&mut self, sim: &Simulation) {
        (**self).on_begin(sim);
    }
    fn on_step(&mut self, sim: &Simulation) {
        (**self).on_step(sim);
    }
    fn on_event(&mut self, sim: &Simulation, event: &Event) {
        (**self).on_event(sim, event);
    }
}

impl<A: Recorder, B: Recorder> Recorder for (A, B) {
    fn on_begin(&mut self, sim: &Simulation) {
        self.0.on_begin(sim);
        self.1.on_begin(sim);
    }
    fn on_step(&mut self, sim: &Simulation) {
        self.0.on_step(sim);
        self.1.on_step(sim);
    }
    fn on_event(&mut self, sim: &Simulation, event: &Event) {
        self.0.on_event(sim, event);
        self.1.on_event(sim, event);
    }
}

impl<R: Recorder> Recorder for Option<R> {
    fn on_begin(&mut self, sim: &Simulation) {
        if let Some(r) = self {
            r.on_begin(sim);
        }
    }
    fn on_step(&mut self, sim: &Simulation) {
        if let Some(r) = self {
            r.on_step(sim);
        }
    }
    fn on_event(&mut self, sim: &Simulation, event: &Event) {
        if let Some(r) = self {
            r.on_event(sim, event);
        }
    }
}

/// Forwards every event into a channel, for a consumer on another thread (a server, a
/// log writer). With a bounded channel a full channel drops the event and counts it, so a
/// slow consumer never slows the run; with an unbounded one nothing is dropped. A closed
/// channel is not an error: the run goes on.
#[derive(Debug)]
pub struct ChannelRecorder {
    tx: Tx,
    dropped: u64,
}

#[derive(Debug)]
enum Tx {
    Unbounded(Sender<Event>),
    Bounded(SyncSender<Event>),
}

impl ChannelRecorder {
    /// Forwards into an unbounded channel.
    pub fn new(tx: Sender<Event>) -> Self {
        Self {
            tx: Tx::Unbounded(tx),
            dropped: 0,
        }
    }

    /// Forwards into a bounded channel, dropping events it has no room for.
    pub fn bounded(tx: SyncSender<Event>) -> Self {
        Self {
            tx: Tx::Bounded(tx),
            dropped: 0,
        }
    }

    /// Events a full bounded channel did not take.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

impl Recorder for ChannelRecorder {
    fn on_event(&mut self, _sim: &Simulation, event: &Event) {
        match &self.tx {
            Tx::Unbounded(tx) => {
                // A receiver that hung up only means nobody listens any more.
                let _ = tx.send(event.clone());
            }
            Tx::Bounded(tx) => {
                if let Err(TrySendError::Full(_)) = tx.try_send(event.clone()) {
                    self.dropped += 1;
                }
            }
        }
    }
}

/// Samples the covered fraction every `every` simulated seconds (sample `k` at the first
/// step whose time reaches `k · every`, from `k = 0`), up to `max` samples: the
/// coverage-vs-time curve of a run.
#[derive(Debug, Clone)]
pub struct FractionSampler {
    every: f64,
    next: f64,
    max: usize,
    first_only: bool,
    samples: Vec<f64>,
}

impl FractionSampler {
    /// A sample every `every` seconds (> 0) of the coverage in progress, at most `max`.
    pub fn new(every: f64, max: usize) -> Self {
        Self {
            every,
            next: 0.0,
            max,
            first_only: false,
            samples: Vec::new(),
        }
    }

    /// Samples the first coverage only: 1 once it has completed.
    pub fn first_coverage(mut self) -> Self {
        self.first_only = true;
        self
    }

    /// Starts at `every` instead of time 0.
    pub fn skip_start(mut self) -> Self {
        self.next = self.every;
        self
    }

    /// The samples so far.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }

    /// Fills the samples a run that ended early did not take with the value at its end.
    pub fn fill_to_max(&mut self, sim: &Simulation) {
        while self.samples.len() < self.max {
            self.samples.push(self.value(sim));
        }
    }

    /// The samples.
    pub fn into_samples(self) -> Vec<f64> {
        self.samples
    }

    fn value(&self, sim: &Simulation) -> f64 {
        if self.first_only && sim.coverage().completed() >= 1 {
            1.0
        } else {
            sim.coverage().covered_fraction()
        }
    }
}

impl Recorder for FractionSampler {
    fn on_step(&mut self, sim: &Simulation) {
        // The tolerance absorbs the rounding of `steps · dt`.
        while self.samples.len() < self.max && sim.time() + 1e-9 >= self.next {
            self.samples.push(self.value(sim));
            self.next += self.every;
        }
    }
}
