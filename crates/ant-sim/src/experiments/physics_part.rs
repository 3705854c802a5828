//! One part of a physics experiment: many seeded trials of one world (a bundled world,
//! perhaps with faults or another controller) on the Monte Carlo runner, each stepped
//! until it has completed the coverages asked for or reached its time cap.
//!
//! Unlike a grid trial, one physics trial can take a while, so Ctrl-C is also checked
//! inside a trial (every simulated second): a trial cut short is dropped, not counted, so
//! that every summarised trial ran under the same conditions.

use crate::command::Command;
use crate::monte_carlo::{self, Trial};
use crate::scenario::Scenario;
use crate::sim::{Event, EventKind, FractionSampler, Recorder, Simulation, StopReason, Until};
use crate::world::World;

use serde::{Deserialize, Serialize};

use super::report::{Point, Series};
use super::trial_source::{self, TrialSource};
use super::{Context, ExperimentError, InvalidRun, Observer};

/// Covered share at which a coverage's tail starts: [`PhysicsTrial::tail_start`] is the
/// time a coverage took to get here. 95 %: the remaining patches are the hard-to-reach
/// ones (the factory floor's rooms, the middle of a saturated terrain).
pub const TAIL_START: f64 = 0.95;

/// Covered share at which the remaining patches are located
/// ([`PhysicsTrial::tail_patches`]): 99 %, the last hundredth that decides a cover time.
pub const TAIL_PLACE: f64 = 0.99;

/// What to run in each trial.
pub struct PhysicsSetup {
    /// The world, with its faults, controller and models.
    pub world: World,
    /// Stop after this many completed coverages.
    pub coverages: usize,
    /// Stop at this simulated time in any case, seconds.
    pub max_time: f64,
    /// Sample the covered fraction of the first coverage every this many seconds until
    /// this time (for coverage-vs-time curves); `None`: no samples.
    pub sample: Option<Sampling>,
    /// Also stop once this holds for the events so far (checked every simulated second).
    pub stop_when: Option<fn(&[Event]) -> bool>,
}

/// How the long-run experiments (saturation, cleaning, factory) start and end a trial,
/// beyond [`PhysicsSetup`]; the default changes nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Fill every trail cell with this darkness before the first step (1: a terrain
    /// saturated with trails, the paper's random-walk reference, section VII).
    pub initial_darkness: Option<f32>,
    /// Stop a trial once the coverage in progress has not gained a patch for this many
    /// simulated seconds: it has stalled (checked every simulated second).
    pub stall_time: Option<f64>,
}

/// When to sample the covered fraction.
#[derive(Debug, Clone, Copy)]
pub struct Sampling {
    /// Interval, seconds.
    pub every: f64,
    /// Last sample time, seconds.
    pub until: f64,
}

/// One robot's stuck episode: which robot, where and when it was reported stuck, and when
/// it moved off again, so a reader can find the trap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StuckEpisode {
    /// The robot's id.
    pub robot: u32,
    /// When it was reported stuck (its stuck window ended), seconds.
    pub since: f64,
    /// Its position then, metres.
    pub at: [f64; 2],
    /// When it was reported moving again; `None` if it was still stuck at the end.
    pub until: Option<f64>,
}

/// The stuck episodes of a trial in the order they began, from its stuck and unstuck
/// events.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct StuckLog(pub Vec<StuckEpisode>);

impl StuckLog {
    /// The episodes of `events`.
    pub fn of(events: &[Event]) -> Self {
        let mut log = Self::default();
        for e in events {
            match e.kind {
                EventKind::Stuck { robot, at } => log.0.push(StuckEpisode {
                    robot: robot.0,
                    since: e.time,
                    at,
                    until: None,
                }),
                EventKind::Unstuck { robot } => {
                    if let Some(ep) = log
                        .0
                        .iter_mut()
                        .find(|ep| ep.robot == robot.0 && ep.until.is_none())
                    {
                        ep.until = Some(e.time);
                    }
                }
                _ => {}
            }
        }
        log
    }
}

/// What one trial measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PhysicsTrial {
    /// Duration of each completed coverage, seconds.
    pub cover_times: Vec<f64>,
    /// Covered fraction of the first coverage at `0, every, 2·every, …` (1 once it has
    /// completed; later coverages are not mixed in).
    pub fraction: Vec<f64>,
    /// Everything that happened (coverage completions, faults, stuck robots).
    pub events: Vec<Event>,
    /// Every stuck episode, in the order it began.
    pub stuck: StuckLog,
    /// Covered fraction of the coverage in progress when the trial stopped.
    pub final_fraction: f64,
    /// Simulated time at the end of the trial, seconds.
    pub end_time: f64,
    /// When the coverage in progress last gained a patch (or the last one completed),
    /// seconds, to the simulated second.
    pub last_progress: f64,
    /// Whether [`RunOptions::stall_time`] ended the trial.
    pub stalled: bool,
    /// For each coverage that got to [`TAIL_START`], the time from its start until then,
    /// seconds (to the simulated second).
    pub tail_start: Vec<f64>,
    /// Centres `[x, y]` of the patches still uncovered when a coverage got to
    /// [`TAIL_PLACE`], over all coverages of the trial.
    pub tail_patches: Vec<[f64; 2]>,
    /// Centres of the patches the coverage in progress had not covered at the end.
    pub uncovered: Vec<[f64; 2]>,
    /// Share of the coverable patches whose centre reads as trail at the end (darkness at
    /// or above the proximeters' threshold): how saturated the terrain is.
    pub trail_share: f64,
    /// The same share among [`Self::uncovered`] (0 if none): whether the patches left are
    /// a local minimum of trail density.
    pub uncovered_trail_share: f64,
}

impl PhysicsTrial {
    /// Robots that were ever reported stuck.
    pub fn stuck_robots(&self) -> usize {
        let mut ids: Vec<u32> = self
            .events
            .iter()
            .filter_map(|e| match e.kind {
                EventKind::Stuck { robot, .. } => Some(robot.0),
                _ => None,
            })
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids.len()
    }

    /// Robots still stuck when the trial ended, and the longest time any robot stayed
    /// flagged stuck (from its stuck event to its unstuck event or the end), seconds.
    pub fn stuck_episodes(&self) -> (usize, f64) {
        let open = self.stuck.0.iter().filter(|e| e.until.is_none()).count();
        let longest = self
            .stuck
            .0
            .iter()
            .map(|e| self.stuck_for(e))
            .fold(0.0, f64::max);
        (open, longest)
    }

    /// How long `episode` lasted, seconds (to the end of the trial if it never ended).
    pub fn stuck_for(&self, episode: &StuckEpisode) -> f64 {
        episode.until.unwrap_or(self.end_time) - episode.since
    }
}

/// The trials of one part that ran to their end.
pub struct PhysicsPart {
    /// Legend / table label.
    pub label: String,
    /// Trials planned.
    pub planned: u64,
    /// Finished trials, in trial order.
    pub trials: Vec<PhysicsTrial>,
    /// The sampling used, if any.
    pub sample: Option<Sampling>,
}

/// Where each coverage's tail starts and what is left at [`TAIL_PLACE`], looked at every
/// whole simulated second.
struct Tails {
    per_second: u64,
    start: Vec<f64>,
    patches: Vec<[f64; 2]>,
    placed: usize,
}

impl Tails {
    fn new(dt: f64) -> Self {
        Self {
            per_second: (1.0 / dt).round().max(1.0) as u64,
            start: Vec::new(),
            patches: Vec::new(),
            placed: 0,
        }
    }
}

impl Recorder for Tails {
    fn on_step(&mut self, sim: &Simulation) {
        if !sim.steps().is_multiple_of(self.per_second) {
            return;
        }
        let done = sim.coverage().completed();
        let fraction = sim.coverage().covered_fraction();
        // A coverage that got past both marks within one second: its tail starts at its
        // end, and its remaining patches are not placed.
        while self.start.len() < done {
            self.start
                .push(sim.coverage().cover_times()[self.start.len()]);
        }
        self.placed = self.placed.max(done);
        if fraction >= TAIL_START && self.start.len() == done {
            self.start.push(sim.time() - sim.coverage().current_start());
        }
        if fraction >= TAIL_PLACE && self.placed == done {
            self.placed += 1;
            self.patches.extend(uncovered(sim));
        }
    }
}

/// The covered fraction of the first coverage at `sample`'s times (none if `None`).
fn first_coverage_sampler(sample: Option<Sampling>) -> FractionSampler {
    match sample {
        Some(s) => FractionSampler::new(s.every, (s.until / s.every).floor() as usize),
        None => FractionSampler::new(1.0, 0),
    }
    .first_coverage()
    .skip_start()
}

impl PhysicsPart {
    /// Runs the trials of `setup` (`trials` unless `--trials`).
    pub fn run(
        ctx: &Context,
        label: &str,
        setup: &PhysicsSetup,
        trials: u64,
    ) -> Result<Self, ExperimentError> {
        Self::run_with(ctx, label, setup, RunOptions::default(), trials)
    }

    /// [`Self::run`] with `options`.
    pub fn run_with(
        ctx: &Context,
        label: &str,
        setup: &PhysicsSetup,
        options: RunOptions,
        trials: u64,
    ) -> Result<Self, ExperimentError> {
        let plan = ctx.plan(trials);
        let scenario = Scenario::new(setup.world.clone(), plan.seed, 0);
        // Bad parameters show before any thread starts.
        Simulation::new(&scenario).map_err(|e| ExperimentError::Invalid(InvalidRun::Physics(e)))?;
        // What decides the trials' outcomes besides their seeds (`stop_when` is code, fixed
        // by the experiment).
        let fingerprint = trial_source::fingerprint(&format!(
            "physics {:?} {} {:?} {:?} {:?} {}",
            setup.world.spec(),
            setup.coverages,
            setup.max_time,
            setup.sample,
            options,
            setup.stop_when.is_some(),
        ));
        ctx.observer
            .physics_part_started(label, plan.trials, setup.max_time);
        let out = match ctx.source {
            TrialSource::Assemble(assembly) => {
                let out = assembly.take::<PhysicsTrial>(label, fingerprint, plan.trials)?;
                for _ in &out {
                    ctx.observer.trial_finished();
                }
                out
            }
            source => {
                let range = source.range(plan.trials);
                let outcomes = monte_carlo::run_range(
                    &plan,
                    range.clone(),
                    Some(ctx.stop),
                    &|| ctx.observer.trial_finished(),
                    |t| run_trial(ctx, label, &scenario, setup, options, t),
                );
                let mut done = Vec::new();
                for (o, trial) in outcomes?.into_iter().zip(range) {
                    if let Some(Some(t)) = o.transpose()? {
                        done.push((trial, t));
                    }
                }
                source.keep(label, fingerprint, plan.trials, done)?
            }
        };
        ctx.observer.part_finished(label);
        Ok(Self {
            label: label.to_string(),
            planned: plan.trials,
            trials: out,
            sample: setup.sample,
        })
    }

    /// `cover_times[trial][coverage]`, seconds.
    pub fn cover_times(&self) -> Vec<&[f64]> {
        self.trials
            .iter()
            .map(|t| t.cover_times.as_slice())
            .collect()
    }

    /// The cover time of coverage `index` (1-based) of every trial that completed it.
    pub fn column(&self, index: usize) -> Vec<f64> {
        self.trials
            .iter()
            .filter_map(|t| t.cover_times.get(index - 1).copied())
            .collect()
    }

    /// Coverage `index` (1-based) of every trial that began it: its cover time if the trial
    /// completed it, else the time the trial spent on it before it stopped (censored).
    /// Trials that never began it are left out.
    pub fn observed(&self, index: usize) -> Vec<ant_core::stats::Observed> {
        self.observed_all(index).into_iter().flatten().collect()
    }

    /// [`Self::observed`] per trial in trial order, `None` for a trial that never began
    /// coverage `index`.
    pub fn observed_all(&self, index: usize) -> Vec<Option<ant_core::stats::Observed>> {
        self.trials
            .iter()
            .map(|t| match t.cover_times.get(index - 1) {
                Some(&time) => Some(ant_core::stats::Observed {
                    time,
                    finished: true,
                }),
                None if t.cover_times.len() == index - 1 => Some(ant_core::stats::Observed {
                    time: t.end_time - t.cover_times.iter().sum::<f64>(),
                    finished: false,
                }),
                None => None,
            })
            .collect()
    }

    /// Trials that did not complete coverage `index` before the time cap.
    pub fn not_completed(&self, index: usize) -> usize {
        self.trials
            .iter()
            .filter(|t| t.cover_times.len() < index)
            .count()
    }

    /// Cover time per coverage index (up to the most any trial completed) as a series; a
    /// trial that did not reach an index counts as not completed there.
    pub fn cover_time_series(&self) -> Series {
        let most = self
            .trials
            .iter()
            .map(|t| t.cover_times.len())
            .max()
            .unwrap_or(0);
        Series {
            name: self.label.clone(),
            points: monte_carlo::summarize_coverages(&self.cover_times(), most)
                .into_iter()
                .map(Point::from)
                .collect(),
        }
    }

    /// Trials in which some robot was reported stuck.
    pub fn trials_with_stuck(&self) -> usize {
        self.trials.iter().filter(|t| t.stuck_robots() > 0).count()
    }

    /// Trials that [`RunOptions::stall_time`] ended.
    pub fn stalled(&self) -> usize {
        self.trials.iter().filter(|t| t.stalled).count()
    }

    /// Covered fraction (in %) of the first coverage vs time as a series.
    pub fn fraction_series(&self) -> Series {
        let every = self.sample.map_or(1.0, |s| s.every);
        let len = self
            .trials
            .iter()
            .map(|t| t.fraction.len())
            .max()
            .unwrap_or(0);
        let points = (0..len)
            .map(|i| {
                let xs: Vec<f64> = self
                    .trials
                    .iter()
                    .filter_map(|t| t.fraction.get(i).map(|f| 100.0 * f))
                    .collect();
                let s = ant_core::stats::Summary::within(&xs, ant_core::stats::Range::Percent);
                Point {
                    x: (i + 1) as f64 * every,
                    mean: s.mean,
                    ci95: s.ci95,
                    n: s.n,
                    not_completed: self.trials.len() - s.n,
                }
            })
            .collect();
        Series {
            name: self.label.clone(),
            points,
        }
    }

    /// What an interrupted run left out of this part, if anything.
    pub fn missing(&self) -> Option<String> {
        super::missing_trials(&self.label, self.planned, self.trials.len() as u64)
    }
}

/// One trial; `None` if Ctrl-C cut it short (its log, if it has one, is finished there).
fn run_trial(
    ctx: &Context,
    label: &str,
    scenario: &Scenario,
    setup: &PhysicsSetup,
    options: RunOptions,
    trial: Trial,
) -> Result<Option<PhysicsTrial>, ExperimentError> {
    let scenario = scenario.with_trial(trial.index);
    let mut sim = Simulation::new(&scenario)?;
    let mut log = ctx.logs.start(label, &scenario);
    if let Some(l) = log.as_mut() {
        l.on_begin(&sim);
    }
    if let Some(d) = options.initial_darkness {
        sim.apply(Command::FillTrails {
            darkness: f64::from(d),
        })
        .map_err(|e| ExperimentError::Invalid(InvalidRun::Command(e)))?;
    }
    let mut rec = (
        (
            (first_coverage_sampler(setup.sample), Tails::new(sim.dt())),
            Advance::new(ctx.observer),
        ),
        log.as_deref_mut(),
    );
    let stop_when = setup.stop_when;
    let predicate = move |s: &Simulation| stop_when.is_some_and(|done| done(s.events()));
    let until = Until::time(setup.max_time)
        .coverages(Some(setup.coverages))
        .stall(options.stall_time)
        .when(&predicate)
        .interrupt(ctx.stop);
    let reason = sim.run(&until, &mut rec);
    let (((mut sampler, tails), advance), _) = rec;
    advance.finish(setup.max_time);
    if let Some(l) = log {
        l.finish(&sim, reason);
    }
    if reason == StopReason::Interrupted {
        return Ok(None);
    }
    // Samples past the end of a trial that finished early: the first coverage is done.
    sampler.fill_to_max(&sim);
    let uncovered = uncovered(&sim);
    Ok(Some(PhysicsTrial {
        cover_times: sim.coverage().cover_times(),
        fraction: sampler.into_samples(),
        events: sim.events().to_vec(),
        stuck: StuckLog::of(sim.events()),
        final_fraction: sim.coverage().covered_fraction(),
        end_time: sim.time(),
        last_progress: sim.last_progress(),
        stalled: reason == StopReason::Stalled,
        tail_start: tails.start,
        tail_patches: tails.patches,
        trail_share: trail_share(&sim, &coverable(&sim)),
        uncovered_trail_share: trail_share(&sim, &uncovered),
        uncovered,
    }))
}

/// Tells the observer how far a trial's simulated time has come, a whole second at a time.
struct Advance<'a> {
    observer: &'a dyn Observer,
    /// Whole simulated seconds told so far.
    told: u64,
}

impl<'a> Advance<'a> {
    fn new(observer: &'a dyn Observer) -> Self {
        Self { observer, told: 0 }
    }

    fn tell_up_to(&mut self, whole: u64) {
        if whole > self.told {
            self.observer.simulated(whole - self.told);
            self.told = whole;
        }
    }

    /// The trial ended: the rest of its `cap` counts as done.
    fn finish(mut self, cap: f64) {
        self.tell_up_to(cap.ceil() as u64);
    }
}

impl Recorder for Advance<'_> {
    fn on_step(&mut self, sim: &Simulation) {
        self.tell_up_to(sim.time() as u64);
    }
}

/// Centres of the coverable patches the coverage in progress has not covered yet.
fn uncovered(sim: &Simulation) -> Vec<[f64; 2]> {
    let cov = sim.coverage();
    centres(sim, |p| cov.coverable()[p] && !cov.visited_in_current(p))
}

/// Centres of every coverable patch.
fn coverable(sim: &Simulation) -> Vec<[f64; 2]> {
    centres(sim, |p| sim.coverage().coverable()[p])
}

/// Centres `[x, y]` of the patches `keep` selects.
fn centres(sim: &Simulation, keep: impl Fn(usize) -> bool) -> Vec<[f64; 2]> {
    let patches = sim.world().patches();
    (0..patches.len())
        .filter(|&p| keep(p))
        .map(|p| {
            let c = patches.centre(p);
            [c.x, c.y]
        })
        .collect()
}

/// Share of the points `at` whose trail cell reads as trail (0 if there are none).
fn trail_share(sim: &Simulation, at: &[[f64; 2]]) -> f64 {
    // Drops have no proximeters: a cell reads as trail at the pen's default threshold.
    let threshold = sim
        .models()
        .trail
        .proximeters()
        .map_or(crate::trail::ProximeterParams::default().threshold, |p| {
            p.threshold
        });
    let dark = at
        .iter()
        .filter(|p| sim.trail().intensity(p[0] as f32, p[1] as f32) >= threshold)
        .count();
    dark as f64 / at.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::RobotId;

    fn trial(events: Vec<Event>, stuck: StuckLog, end_time: f64) -> PhysicsTrial {
        PhysicsTrial {
            cover_times: vec![],
            fraction: vec![],
            events,
            stuck,
            final_fraction: 0.0,
            end_time,
            last_progress: 0.0,
            stalled: false,
            tail_start: vec![],
            tail_patches: vec![],
            uncovered: vec![],
            trail_share: 0.0,
            uncovered_trail_share: 0.0,
        }
    }

    /// Counts what a physics part tells its observer.
    #[derive(Default)]
    struct Counting {
        started: std::sync::Mutex<Vec<(u64, f64)>>,
        simulated: std::sync::atomic::AtomicU64,
        finished: std::sync::atomic::AtomicU64,
    }

    impl Observer for Counting {
        fn physics_part_started(&self, _label: &str, trials: u64, seconds: f64) {
            self.started.lock().unwrap().push((trials, seconds));
        }
        fn simulated(&self, seconds: u64) {
            self.simulated
                .fetch_add(seconds, std::sync::atomic::Ordering::Relaxed);
        }
        fn trial_finished(&self) {
            self.finished
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    }

    #[test]
    fn a_physics_part_tells_its_observer_simulated_seconds_up_to_each_trials_cap() {
        let stop = std::sync::atomic::AtomicBool::new(false);
        let counting = Counting::default();
        let ctx = Context {
            observer: &counting,
            threads: 2,
            ..Context::new(5, &stop)
        };
        // Each trial runs to its 20.5 s cap (too short to cover the arena).
        let mut setup = PhysicsSetup {
            world: crate::world::World::bundled("arena-2x2.5").unwrap(),
            coverages: 1,
            max_time: 20.5,
            sample: None,
            stop_when: None,
        };
        let part = PhysicsPart::run(&ctx, "part", &setup, 3).unwrap();
        assert_eq!(part.trials.len(), 3);
        assert!(part.trials.iter().all(|t| t.end_time >= 20.0));
        assert_eq!(*counting.started.lock().unwrap(), vec![(3, 20.5)]);
        assert_eq!(
            counting
                .simulated
                .load(std::sync::atomic::Ordering::Relaxed),
            3 * 21
        );
        assert_eq!(
            counting.finished.load(std::sync::atomic::Ordering::Relaxed),
            3
        );

        // Trials that stop early report the rest of their cap as they end.
        setup.stop_when = Some(|_| true);
        let part = PhysicsPart::run(&ctx, "part", &setup, 2).unwrap();
        assert!(part.trials.iter().all(|t| t.end_time < 2.0));
        assert_eq!(
            counting
                .simulated
                .load(std::sync::atomic::Ordering::Relaxed),
            3 * 21 + 2 * 21
        );
    }

    #[test]
    fn stuck_episodes_pair_each_stuck_event_with_its_place_and_end() {
        let at = |time: f64, kind| Event {
            step: (time * 30.0) as u64,
            time,
            kind,
        };
        let stuck = |robot, x| EventKind::Stuck {
            robot: RobotId(robot),
            at: [x, 1.0],
        };
        let events = vec![
            at(100.0, stuck(3, 2.0)),
            at(150.0, stuck(1, 5.0)),
            at(400.0, EventKind::Unstuck { robot: RobotId(3) }),
            at(500.0, stuck(3, 7.0)),
        ];
        let log = StuckLog::of(&events);
        let t = trial(events, log, 1000.0);
        let list: Vec<(StuckEpisode, f64, bool)> = t
            .stuck
            .0
            .iter()
            .map(|e| (*e, t.stuck_for(e), e.until.is_none()))
            .collect();
        assert_eq!(list.len(), 3);
        assert_eq!((list[0].0.at[0], list[0].1, list[0].2), (2.0, 300.0, false));
        assert_eq!((list[1].0.robot, list[1].1, list[1].2), (1, 850.0, true));
        assert_eq!((list[2].0.at[0], list[2].1, list[2].2), (7.0, 500.0, true));
        assert_eq!(t.stuck_episodes(), (2, 850.0));
        assert_eq!(t.stuck_robots(), 2);
    }
}
