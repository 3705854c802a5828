//! A multi-robot run of a grid coverage rule (paper section VII): robots on a [`Grid`],
//! one [`Rule`], shared or private markings, faults, and the coverage bookkeeping.
//!
//! Time is counted in *rounds*: in each round every live robot moves once, in robot-index
//! order (with shared markings a robot sees the markings of the robots before it in the
//! same round). Cover times are in rounds. Each robot's start cell counts as visited at
//! time 0; a move in round `t` (1-based) visits its target cell at time `t`.
//!
//! Coverable cells are the free cells reachable from the start cells; free cells that
//! cannot be reached are excluded from coverage and reported by
//! [`GridSim::excluded_cells`]. Robots may share a cell; they do not block each other.

use crate::coverage::{Coverage, Visitor};
use crate::error::CoreError;
use crate::grid::{Connectivity, Grid};
use crate::grid_fault::{GridFault, MarkingArea};
use crate::rng::{self, Purpose, Rng};
use crate::rules::{
    self, BLOCKED, MARK_MAX, PICK4_LEN, Rule, StepContext, StepRule, modified_node_counting,
};
use serde::Serialize;
use std::fmt;
use std::str::FromStr;

/// Largest number of per-robot entries (robots × padded cells) of private markings or
/// per-robot visit counts: 2²⁶ `u32`s, 256 MB.
pub const MAX_PER_ROBOT_ENTRIES: usize = 1 << 26;

/// Whether robots read and write one marking array or each its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, Serialize)]
pub enum Markings {
    /// One array all robots read and write (the paper's shared trails).
    #[default]
    Shared,
    /// One array per robot: robots do not sense each other's markings.
    Private,
}

impl FromStr for Markings {
    type Err = CoreError;

    /// Parses `shared` or `private`.
    fn from_str(s: &str) -> Result<Self, CoreError> {
        match s.trim() {
            "shared" => Ok(Markings::Shared),
            "private" => Ok(Markings::Private),
            other => Err(CoreError::Invalid(format!(
                "markings = {other:?} is not valid: expected shared or private"
            ))),
        }
    }
}

impl fmt::Display for Markings {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Markings::Shared => "shared",
            Markings::Private => "private",
        })
    }
}

/// Where the robots start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, Serialize)]
pub enum Start {
    /// All robots on `(0, 0)`, or on the first free cell in reading order if it is blocked.
    #[default]
    Corner,
    /// All robots on the free cell `(x, y)`.
    Cell {
        /// Column from the left, 0-based.
        x: usize,
        /// Row from the top, 0-based.
        y: usize,
    },
    /// Each robot on its own uniformly random free cell ([`Purpose::Start`] stream).
    Random,
}

impl FromStr for Start {
    type Err = CoreError;

    /// Parses `corner`, `random` or `X,Y`.
    fn from_str(s: &str) -> Result<Self, CoreError> {
        let s = s.trim();
        match s {
            "corner" => return Ok(Start::Corner),
            "random" => return Ok(Start::Random),
            _ => {}
        }
        let bad = || {
            CoreError::Invalid(format!(
                "start = {s:?} is not valid: expected corner, random or X,Y (0-based column and row)"
            ))
        };
        let (x, y) = s.split_once(',').ok_or_else(bad)?;
        Ok(Start::Cell {
            x: x.trim().parse().map_err(|_| bad())?,
            y: y.trim().parse().map_err(|_| bad())?,
        })
    }
}

impl fmt::Display for Start {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Start::Corner => f.write_str("corner"),
            Start::Random => f.write_str("random"),
            Start::Cell { x, y } => write!(f, "{x},{y}"),
        }
    }
}

/// Everything that defines a grid run except the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct GridConfig {
    /// The terrain.
    pub grid: Grid,
    /// The coverage rule every robot follows.
    pub rule: Rule,
    /// Number of robots (1..=free cells).
    pub robots: usize,
    /// Shared or private markings.
    pub markings: Markings,
    /// Start cells.
    pub start: Start,
    /// Faults, each at its round ([`GridFault::at_step`]); their order in the list breaks
    /// ties between faults of the same round.
    pub faults: Vec<GridFault>,
}

impl GridConfig {
    /// One robot following `rule` from the corner, shared markings, no faults.
    pub fn new(grid: Grid, rule: Rule) -> Self {
        Self {
            grid,
            rule,
            robots: 1,
            markings: Markings::Shared,
            start: Start::Corner,
            faults: Vec::new(),
        }
    }
}

/// The result of [`GridSim::run`].
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct GridOutcome {
    /// Duration in rounds of each completed coverage.
    pub cover_times: Vec<f64>,
    /// Rounds played since the start.
    pub steps: u64,
    /// Moves made by all robots together since the start.
    pub robot_steps: u64,
    /// Coverages completed since the start.
    pub completed: usize,
    /// Whether the run stopped at `max_steps` before the requested coverages.
    pub hit_step_cap: bool,
    /// Fraction of coverable cells visited in the coverage in progress.
    pub covered_fraction: f64,
    /// Robots that have not failed (a run stops early when none is left).
    pub live_robots: usize,
}

/// A grid run in progress.
#[derive(Debug, Clone)]
pub struct GridSim {
    grid: Grid,
    rule: Rule,
    markings_mode: Markings,
    /// Length of one marking array (cells, or cells × directions for edge markings).
    per_array: usize,
    marks: Vec<u32>,
    thresholds: Vec<u64>,
    pick4: Box<[usize; PICK4_LEN]>,
    /// Tie permutations drawn ahead from `ties` (see [`StepContext::perm`]).
    tie_perm: [u16; 2],
    pos: Vec<usize>,
    alive: Vec<bool>,
    live: usize,
    coverage: Coverage,
    /// Per robot and cell, only with more than one robot (else `coverage.visits()`).
    robot_visits: Vec<u32>,
    time: u64,
    robot_steps: u64,
    /// Scheduled faults, sorted by round (stable), and the first not yet applied.
    faults: Vec<GridFault>,
    next_fault: usize,
    coverable_cells: Vec<usize>,
    excluded: Vec<(usize, usize)>,
    ties: Rng,
    mark_rng: Rng,
    fault_rng: Rng,
}

/// The robots' start cells: all on the first free cell, all on a given free cell, or each
/// on a free cell drawn from the start stream of `seed`.
fn start_cells(
    grid: &Grid,
    start: Start,
    robots: usize,
    free_list: &[usize],
    seed: u64,
) -> Result<Vec<usize>, CoreError> {
    let mut start_rng = rng::stream(seed, Purpose::Start);
    let pos: Vec<usize> = match start {
        Start::Corner => vec![free_list[0]; robots],
        Start::Cell { x, y } => {
            let Some(cell) = grid.index(x, y) else {
                return Err(CoreError::Invalid(format!(
                    "start ({x}, {y}) is outside the {} x {} grid: expected x in 0..={}, y in 0..={}",
                    grid.width(),
                    grid.height(),
                    grid.width() - 1,
                    grid.height() - 1
                )));
            };
            if !grid.is_free_cell(cell) {
                return Err(CoreError::Invalid(format!(
                    "start ({x}, {y}) is a blocked cell: expected a free cell"
                )));
            }
            vec![cell; robots]
        }
        Start::Random => (0..robots)
            .map(|_| free_list[uniform(&mut start_rng, free_list.len())])
            .collect(),
    };
    Ok(pos)
}

/// Refuses a run whose marking arrays (`marking_entries` in all) or per-robot visit counts
/// would exceed [`MAX_PER_ROBOT_ENTRIES`].
fn check_sizes(robots: usize, marking_entries: usize, len: usize) -> Result<(), CoreError> {
    let per_robot = |what: &'static str, n: usize| {
        if n > MAX_PER_ROBOT_ENTRIES {
            Err(CoreError::TooLarge {
                what,
                max: MAX_PER_ROBOT_ENTRIES as u64,
            })
        } else {
            Ok(())
        }
    };
    per_robot(
        "marking entries (robots x cells, x directions for edge counting)",
        marking_entries,
    )?;
    if robots > 1 {
        per_robot(
            "per-robot visit counts (robots x cells)",
            robots.saturating_mul(len),
        )?;
    }
    Ok(())
}

/// The coverage of the `coverable` cells and, with more than one robot, each robot's visit
/// counts, with every start cell in `pos` visited at time 0.
fn start_visits(
    coverable: Vec<bool>,
    pos: &[usize],
    len: usize,
) -> Result<(Coverage, Vec<u32>), CoreError> {
    let robots = pos.len();
    let mut coverage = Coverage::new(coverable)?;
    let mut robot_visits = if robots > 1 {
        vec![0; robots * len]
    } else {
        Vec::new()
    };
    for (r, &p) in pos.iter().enumerate() {
        coverage.visit(p, 0.0);
        if robots > 1 {
            robot_visits[r * len + p] += 1;
        }
    }
    Ok((coverage, robot_visits))
}

/// The marking clock of round `t`: the round, saturated at [`MARK_MAX`].
#[inline(always)]
fn clock(t: u64) -> u32 {
    t.min(u64::from(MARK_MAX)) as u32
}

/// Rounds of a lone robot at `cur` after round `t`, until round `until` or `target`
/// completed coverages; returns where it is and the round reached. No robot loop, the
/// position in a register, and the target checked only when a coverage completes.
#[inline(always)]
fn solo_rounds<const D: usize, R: StepRule>(
    ctx: &mut StepContext<'_, D>,
    marks: &mut [u32],
    visits: &mut Visitor<'_>,
    mut cur: usize,
    mut t: u64,
    until: u64,
    target: usize,
) -> (usize, u64) {
    let mut now = t as f64;
    if visits.completed() < target {
        while t < until {
            t += 1;
            now += 1.0;
            ctx.time = clock(t);
            cur = R::step(ctx, marks, cur);
            if visits.visit(cur, now) && visits.completed() >= target {
                break;
            }
        }
    }
    (cur, t)
}

/// A team of robots' positions, markings and visit counts, borrowed from the run for its
/// rounds.
struct Team<'a> {
    pos: &'a mut [usize],
    alive: &'a [bool],
    /// Robots alive.
    live: u64,
    marks: &'a mut [u32],
    /// Length of one marking array; with shared markings every robot uses all of `marks`.
    per_array: usize,
    shared: bool,
    /// Per robot and cell.
    robot_visits: &'a mut [u32],
    /// Cells of the grid.
    len: usize,
}

impl Team<'_> {
    /// Rounds after round `time` until round `until` or `target` completed coverages, every
    /// live robot moving once per round; advances `time` and `robot_steps`.
    #[inline(always)]
    fn rounds<const D: usize, R: StepRule>(
        &mut self,
        ctx: &mut StepContext<'_, D>,
        visits: &mut Visitor<'_>,
        (time, robot_steps): (&mut u64, &mut u64),
        until: u64,
        target: usize,
    ) {
        let (per_array, len) = (self.per_array, self.len);
        while *time < until && visits.completed() < target {
            let t = *time + 1;
            ctx.time = clock(t);
            let now = t as f64;
            for (r, (p, &a)) in self.pos.iter_mut().zip(self.alive.iter()).enumerate() {
                if !a {
                    continue;
                }
                let m = if self.shared {
                    &mut self.marks[..]
                } else {
                    &mut self.marks[r * per_array..(r + 1) * per_array]
                };
                let next = R::step(ctx, m, *p);
                *p = next;
                visits.visit(next, now);
                let v = &mut self.robot_visits[r * len + next];
                *v = v.saturating_add(1);
            }
            *robot_steps += self.live;
            *time = t;
        }
    }
}

impl GridSim {
    /// Sets up a run: validates the config (robots in `1..=free cells`, start on a free
    /// cell inside the grid, the rule's `k`, every fault), places the robots and records
    /// their start cells as visited at time 0.
    pub fn new(config: &GridConfig, seed: u64) -> Result<Self, CoreError> {
        let grid = config.grid.clone();
        let rule = config.rule;
        rule.validate()?;
        let free = grid.free_cells();
        if free == 0 {
            return Err(CoreError::NothingToCover);
        }
        let robots = config.robots;
        if robots == 0 || robots > free {
            return Err(CoreError::Invalid(format!(
                "robots = {robots} is out of range: expected 1..={free} (the free cells)"
            )));
        }
        let free_list = grid.free_cell_indices();
        let pos = start_cells(&grid, config.start, robots, &free_list, seed)?;
        let coverable = grid.reachable_from(&pos);
        let excluded = free_list
            .iter()
            .filter(|&&c| !coverable[c])
            .filter_map(|&c| grid.coords(c))
            .collect();
        let coverable_cells = free_list
            .iter()
            .copied()
            .filter(|&c| coverable[c])
            .collect();
        for f in &config.faults {
            f.check(&grid, robots, &coverable)?;
        }
        let mut faults = config.faults.clone();
        faults.sort_by_key(|f| f.at_step());

        let len = grid.len();
        let dirs = grid.connectivity().directions();
        let per_array = if rule.marks_edges() { len * dirs } else { len };
        let arrays = match config.markings {
            Markings::Shared => 1,
            Markings::Private => robots,
        };
        check_sizes(robots, arrays.saturating_mul(per_array), len)?;
        let template = initial_markings(&grid, rule);
        let mut marks = Vec::with_capacity(arrays * per_array);
        for _ in 0..arrays {
            marks.extend_from_slice(&template);
        }
        let thresholds = match rule {
            Rule::ModifiedNodeCounting { k } => modified_node_counting::thresholds(k),
            _ => Vec::new(),
        };
        let (coverage, robot_visits) = start_visits(coverable, &pos, len)?;
        let pick4 = rules::pick4_table(&grid.offsets());
        let mut ties = rng::stream(seed, Purpose::Ties);
        let tie_perm = [(); 2].map(|_| rules::random_perm4(rng::bits(&mut ties)));
        Ok(Self {
            grid,
            rule,
            markings_mode: config.markings,
            per_array,
            marks,
            thresholds,
            pick4,
            tie_perm,
            alive: vec![true; robots],
            live: robots,
            pos,
            coverage,
            robot_visits,
            time: 0,
            robot_steps: 0,
            faults,
            next_fault: 0,
            coverable_cells,
            excluded,
            ties,
            mark_rng: rng::stream(seed, Purpose::Markings),
            fault_rng: rng::stream(seed, Purpose::Faults),
        })
    }

    /// Plays one round: first the scheduled faults that are due, then every live robot
    /// moves once.
    pub fn step(&mut self) {
        self.apply_due_faults();
        self.advance(self.time + 1, usize::MAX);
    }

    /// Plays `rounds` rounds (fewer if no robot is left alive), with the scheduled faults
    /// at their rounds; like [`GridSim::run`] without the outcome.
    pub fn play(&mut self, rounds: u64) {
        let until = self.time.saturating_add(rounds);
        self.play_until(usize::MAX, until);
    }

    /// Plays rounds until `coverages` coverages have completed since the start, the
    /// time reaches `max_steps` rounds (counted from the start, not from this call), or
    /// no robot is left alive; scheduled faults happen at their rounds.
    pub fn run(&mut self, coverages: usize, max_steps: u64) -> GridOutcome {
        self.play_until(coverages, max_steps);
        GridOutcome {
            cover_times: self.coverage.cover_times(),
            steps: self.time,
            robot_steps: self.robot_steps,
            completed: self.coverage.completed(),
            hit_step_cap: self.coverage.completed() < coverages && self.time >= max_steps,
            covered_fraction: self.coverage.covered_fraction(),
            live_robots: self.live,
        }
    }

    fn play_until(&mut self, coverages: usize, max_steps: u64) {
        while self.coverage.completed() < coverages && self.time < max_steps {
            self.apply_due_faults();
            if self.live == 0 {
                break;
            }
            let until = match self.faults.get(self.next_fault) {
                Some(f) => f.at_step().min(max_steps),
                None => max_steps,
            };
            self.advance(until, coverages);
        }
    }

    /// Applies `fault` now (its `at_step` is ignored). Errors leave the run unchanged.
    pub fn apply(&mut self, fault: &GridFault) -> Result<(), CoreError> {
        fault.check(&self.grid, self.pos.len(), self.coverage.coverable())?;
        self.apply_checked(fault);
        Ok(())
    }

    fn apply_due_faults(&mut self) {
        while let Some(f) = self.faults.get(self.next_fault).copied() {
            if f.at_step() > self.time {
                break;
            }
            self.next_fault += 1;
            self.apply_checked(&f);
        }
    }

    fn apply_checked(&mut self, fault: &GridFault) {
        match *fault {
            GridFault::Kidnap { robot, to, .. } => {
                let cell = match to.and_then(|(x, y)| self.grid.index(x, y)) {
                    Some(c) => c,
                    None => {
                        let n = self.coverable_cells.len();
                        self.coverable_cells[uniform(&mut self.fault_rng, n)]
                    }
                };
                self.pos[robot] = cell;
                if self.alive[robot] {
                    self.coverage.visit(cell, self.time as f64);
                    if !self.robot_visits.is_empty() {
                        let i = robot * self.grid.len() + cell;
                        self.robot_visits[i] = self.robot_visits[i].saturating_add(1);
                    }
                }
            }
            GridFault::FailRobot { robot, .. } => {
                if self.alive[robot] {
                    self.alive[robot] = false;
                    self.live -= 1;
                }
            }
            GridFault::DestroyMarkings { area, .. } => {
                let cells = self.area_cells(&area);
                self.erase(&cells);
            }
        }
    }

    /// The free cells of `area` (random ones drawn from the fault stream).
    fn area_cells(&mut self, area: &MarkingArea) -> Vec<usize> {
        let (w, h) = (self.grid.width(), self.grid.height());
        let rect = |x0: usize, y0: usize, rw: usize, rh: usize, g: &Grid| -> Vec<usize> {
            (y0..y0 + rh)
                .flat_map(|y| (x0..x0 + rw).filter_map(move |x| g.index(x, y)))
                .filter(|&c| g.is_free_cell(c))
                .collect()
        };
        match *area {
            MarkingArea::RandomCells { count } => {
                // Partial Fisher–Yates over the coverable cells.
                let mut pool = self.coverable_cells.clone();
                let count = count.min(pool.len());
                for i in 0..count {
                    let j = i + uniform(&mut self.fault_rng, pool.len() - i);
                    pool.swap(i, j);
                }
                pool.truncate(count);
                pool
            }
            MarkingArea::Rect {
                x,
                y,
                width,
                height,
            } => rect(x, y, width, height, &self.grid),
            MarkingArea::RandomRect { width, height } => {
                let x = uniform(&mut self.fault_rng, w - width + 1);
                let y = uniform(&mut self.fault_rng, h - height + 1);
                rect(x, y, width, height, &self.grid)
            }
        }
    }

    /// Resets the markings of `cells` to 0 in every array (blocked edges stay blocked).
    fn erase(&mut self, cells: &[usize]) {
        let dirs = self.grid.connectivity().directions();
        let edges = self.rule.marks_edges();
        for array in self.marks.chunks_exact_mut(self.per_array) {
            for &c in cells {
                if edges {
                    for e in &mut array[c * dirs..(c + 1) * dirs] {
                        if *e != BLOCKED {
                            *e = 0;
                        }
                    }
                } else {
                    array[c] = 0;
                }
            }
        }
    }

    /// Plays rounds until `time == until` or `target` coverages are complete, with the
    /// rule and connectivity resolved once, outside the loop.
    fn advance(&mut self, until: u64, target: usize) {
        use Connectivity::{Eight, Four};
        match (self.rule, self.grid.connectivity()) {
            (Rule::NodeCounting, Four) => self.rounds::<4, rules::NodeCountingStep>(until, target),
            (Rule::NodeCounting, Eight) => self.rounds::<8, rules::NodeCountingStep>(until, target),
            (Rule::ModifiedNodeCounting { .. }, Four) => {
                self.rounds::<4, rules::ModifiedNodeCountingStep>(until, target)
            }
            (Rule::ModifiedNodeCounting { .. }, Eight) => {
                self.rounds::<8, rules::ModifiedNodeCountingStep>(until, target)
            }
            (Rule::RandomWalk, Four) => self.rounds::<4, rules::RandomWalkStep>(until, target),
            (Rule::RandomWalk, Eight) => self.rounds::<8, rules::RandomWalkStep>(until, target),
            (Rule::Lrta, Four) => self.rounds::<4, rules::LrtaStep>(until, target),
            (Rule::Lrta, Eight) => self.rounds::<8, rules::LrtaStep>(until, target),
            (Rule::EdgeCounting, Four) => self.rounds::<4, rules::EdgeCountingStep>(until, target),
            (Rule::EdgeCounting, Eight) => self.rounds::<8, rules::EdgeCountingStep>(until, target),
            (Rule::VertexAntWalk, Four) => {
                self.rounds::<4, rules::VertexAntWalkStep>(until, target)
            }
            (Rule::VertexAntWalk, Eight) => {
                self.rounds::<8, rules::VertexAntWalkStep>(until, target)
            }
        }
    }

    // One function per (rule, connectivity), so that the rule's step inlines into it.
    #[inline(never)]
    fn rounds<const D: usize, R: StepRule>(&mut self, until: u64, target: usize) {
        let Self {
            grid,
            rule,
            markings_mode,
            per_array,
            marks,
            thresholds,
            pick4,
            tie_perm,
            pos,
            alive,
            live,
            coverage,
            robot_visits,
            time,
            robot_steps,
            ties,
            mark_rng,
            ..
        } = self;
        // Work on copies of the generators so that their state can live in registers.
        let (mut tie_rng, mut marking_rng) = (ties.clone(), mark_rng.clone());
        let all = grid.offsets();
        let mut ctx = StepContext::<D> {
            offsets: std::array::from_fn(|d| all[d]),
            stride: grid.stride() as u32,
            pick4,
            perm: *tie_perm,
            masks: grid.move_masks(),
            thresholds,
            k: rule.k().unwrap_or(0),
            time: 0,
            ties: &mut tie_rng,
            marks: &mut marking_rng,
        };
        let per_array = *per_array;
        let mut visits = coverage.visitor();
        if pos.len() == 1 {
            let start = *time;
            if alive[0] {
                let m = &mut marks[..per_array];
                let (cur, t) =
                    solo_rounds::<D, R>(&mut ctx, m, &mut visits, pos[0], start, until, target);
                pos[0] = cur;
                *robot_steps += t - start;
                *time = t;
            } else {
                *time = until.max(start);
            }
        } else {
            let mut team = Team {
                pos,
                alive,
                live: *live as u64,
                marks,
                per_array,
                shared: *markings_mode == Markings::Shared,
                robot_visits,
                len: grid.len(),
            };
            team.rounds::<D, R>(&mut ctx, &mut visits, (time, robot_steps), until, target);
        }
        drop(visits);
        *tie_perm = ctx.perm;
        *ties = tie_rng;
        *mark_rng = marking_rng;
    }

    /// The coverage bookkeeping of the team (all robots together).
    pub fn coverage(&self) -> &Coverage {
        &self.coverage
    }

    /// Rounds played since the start.
    pub fn time(&self) -> u64 {
        self.time
    }

    /// Moves made by all robots together since the start.
    pub fn robot_steps(&self) -> u64 {
        self.robot_steps
    }

    /// The cell index of each robot (see [`Grid::coords`]).
    pub fn positions(&self) -> &[usize] {
        &self.pos
    }

    /// The `(x, y)` of each robot.
    pub fn positions_xy(&self) -> Vec<(usize, usize)> {
        self.pos
            .iter()
            .map(|&c| self.grid.coords(c).unwrap_or((0, 0)))
            .collect()
    }

    /// Whether `robot` is still working; `None` if there is no such robot.
    pub fn is_alive(&self, robot: usize) -> Option<bool> {
        self.alive.get(robot).copied()
    }

    /// Robots that have not failed.
    pub fn live_robots(&self) -> usize {
        self.live
    }

    /// The marking array `robot` reads (the shared one with shared markings), in the
    /// grid's padded layout: entry `cell` for cell rules, `cell * D + d` for edge
    /// counting ([`crate::rules::edge_counting`]). Cells and edges that cannot be entered
    /// read [`BLOCKED`]; random walk leaves every other entry 0. `None` if there is no
    /// such robot.
    pub fn markings(&self, robot: usize) -> Option<&[u32]> {
        if robot >= self.pos.len() {
            return None;
        }
        let array = match self.markings_mode {
            Markings::Shared => 0,
            Markings::Private => robot,
        };
        self.marks
            .get(array * self.per_array..(array + 1) * self.per_array)
    }

    /// The markings `robot` reads, one value per map cell in row-major order: the cell's
    /// count (node counting, modified node counting), u-value (LRTA*), time stamp (vertex
    /// ant walk) or the sum of its outgoing edge counts (edge counting); 0 for blocked
    /// cells. `None` if there is no such robot.
    pub fn marking_field(&self, robot: usize) -> Option<Vec<u32>> {
        let m = self.markings(robot)?;
        let dirs = self.grid.connectivity().directions();
        let per_cell: Vec<u32> = if self.rule.marks_edges() {
            m.chunks_exact(dirs)
                .map(|e| {
                    let s: u64 = e
                        .iter()
                        .filter(|&&x| x != BLOCKED)
                        .map(|&x| u64::from(x))
                        .sum();
                    s.min(u64::from(u32::MAX)) as u32
                })
                .collect()
        } else {
            m.iter()
                .map(|&x| if x == BLOCKED { 0 } else { x })
                .collect()
        };
        Some(self.grid.to_row_major(&per_cell))
    }

    /// Visits of each cell by `robot` since the start (padded layout), including its
    /// start cell and kidnap landings. `None` if there is no such robot.
    pub fn robot_visits(&self, robot: usize) -> Option<&[u32]> {
        if robot >= self.pos.len() {
            return None;
        }
        if self.robot_visits.is_empty() {
            Some(self.coverage.visits())
        } else {
            let len = self.grid.len();
            self.robot_visits.get(robot * len..(robot + 1) * len)
        }
    }

    /// Free cells that no robot can reach from the start cells, excluded from coverage,
    /// in reading order.
    pub fn excluded_cells(&self) -> &[(usize, usize)] {
        &self.excluded
    }

    /// The terrain.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The rule the robots follow.
    pub fn rule(&self) -> Rule {
        self.rule
    }

    /// Number of robots (failed ones included).
    pub fn robots(&self) -> usize {
        self.pos.len()
    }
}

/// The markings before the first step: 0, and [`BLOCKED`] where a robot cannot go.
fn initial_markings(grid: &Grid, rule: Rule) -> Vec<u32> {
    let len = grid.len();
    if rule.marks_edges() {
        let dirs = grid.connectivity().directions();
        let mut m = vec![BLOCKED; len * dirs];
        for c in 0..len {
            let mask = grid.moves(c);
            for d in 0..dirs {
                if mask >> d & 1 == 1 {
                    m[c * dirs + d] = 0;
                }
            }
        }
        m
    } else {
        (0..len)
            .map(|c| if grid.is_free_cell(c) { 0 } else { BLOCKED })
            .collect()
    }
}

/// A uniform index in `0..n` (`n > 0`) from 64 random bits (bias below n / 2⁶⁴).
pub(crate) fn uniform(rng: &mut Rng, n: usize) -> usize {
    ((u128::from(rng::bits(rng)) * n as u128) >> 64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open(w: usize, h: usize, rule: Rule) -> GridConfig {
        GridConfig::new(Grid::open(w, h, Connectivity::Four).unwrap(), rule)
    }

    #[test]
    fn node_counting_covers_repeatedly() {
        let mut sim = GridSim::new(&open(15, 15, Rule::NodeCounting), 1).unwrap();
        let out = sim.run(5, 1_000_000);
        assert_eq!(out.completed, 5);
        assert_eq!(out.cover_times.len(), 5);
        assert!(!out.hit_step_cap);
        // A single robot needs at least 224 moves to visit 225 cells.
        assert!(out.cover_times[0] >= 224.0, "{:?}", out.cover_times);
        assert_eq!(out.robot_steps, out.steps);
        assert_eq!(
            sim.coverage()
                .visits()
                .iter()
                .map(|&v| u64::from(v))
                .sum::<u64>(),
            out.steps + 1
        );
        // Counts: every visit of a cell but the last one incremented it.
        let field = sim.marking_field(0).unwrap();
        assert_eq!(field.len(), 225);
        assert!(sim.marking_field(1).is_none() && sim.markings(1).is_none());
        assert!(sim.robot_visits(1).is_none() && sim.is_alive(1).is_none());
        assert_eq!(sim.is_alive(0), Some(true));
        assert!(field.iter().all(|&c| c >= 1));
    }

    #[test]
    fn step_cap_is_reported() {
        let mut sim = GridSim::new(&open(15, 15, Rule::RandomWalk), 1).unwrap();
        let out = sim.run(1_000, 100);
        assert!(out.hit_step_cap);
        assert_eq!(out.steps, 100);
        assert!(out.covered_fraction > 0.0 && out.covered_fraction < 1.0);
        // Running on continues from where it stopped.
        let out = sim.run(1, 1_000_000);
        assert_eq!(out.completed, 1);
    }

    #[test]
    fn corner_skips_blocked_cells() {
        let g = Grid::from_ascii("##.\n...\n", Connectivity::Four).unwrap();
        let sim = GridSim::new(&GridConfig::new(g, Rule::NodeCounting), 0).unwrap();
        assert_eq!(sim.positions_xy(), vec![(2, 0)]);
    }

    #[test]
    fn bad_configs_are_errors() {
        let mut c = open(3, 3, Rule::NodeCounting);
        c.robots = 10;
        let e = GridSim::new(&c, 0).unwrap_err().to_string();
        assert!(e.contains("robots = 10") && e.contains("1..=9"), "{e}");
        c.robots = 0;
        assert!(GridSim::new(&c, 0).is_err());
        c.robots = 1;
        c.start = Start::Cell { x: 3, y: 0 };
        assert!(
            GridSim::new(&c, 0)
                .unwrap_err()
                .to_string()
                .contains("outside")
        );
        let mut c = GridConfig::new(
            Grid::from_ascii(".#\n..", Connectivity::Four).unwrap(),
            Rule::ModifiedNodeCounting { k: 0 },
        );
        assert!(
            GridSim::new(&c, 0)
                .unwrap_err()
                .to_string()
                .contains("k = 0")
        );
        c.rule = Rule::NodeCounting;
        c.start = Start::Cell { x: 1, y: 0 };
        assert!(
            GridSim::new(&c, 0)
                .unwrap_err()
                .to_string()
                .contains("blocked")
        );
        let all_blocked = Grid::from_ascii("##\n##", Connectivity::Four).unwrap();
        assert!(GridSim::new(&GridConfig::new(all_blocked, Rule::Lrta), 0).is_err());
    }

    #[test]
    fn unreachable_cells_are_excluded_and_reported() {
        let g = Grid::from_ascii("..#.\n..#.\n", Connectivity::Four).unwrap();
        let mut sim = GridSim::new(&GridConfig::new(g, Rule::NodeCounting), 3).unwrap();
        assert_eq!(sim.excluded_cells(), &[(3, 0), (3, 1)]);
        assert_eq!(sim.coverage().coverable_count(), 4);
        assert_eq!(sim.run(3, 10_000).completed, 3);
    }

    #[test]
    fn a_robot_with_no_neighbour_stays() {
        let g = Grid::open(1, 1, Connectivity::Eight).unwrap();
        for rule in Rule::NAMES.map(|n| n.parse::<Rule>().unwrap()) {
            let mut sim = GridSim::new(&GridConfig::new(g.clone(), rule), 0).unwrap();
            sim.step();
            sim.step();
            assert_eq!(sim.positions_xy(), vec![(0, 0)], "{rule}");
            // The start visit completes coverage 1 at time 0, each stay another one.
            assert_eq!(sim.coverage().completed(), 3, "{rule}");
        }
    }

    #[test]
    fn parsing() {
        assert_eq!("3,4".parse::<Start>().unwrap(), Start::Cell { x: 3, y: 4 });
        assert_eq!("random".parse::<Start>().unwrap(), Start::Random);
        assert!("3;4".parse::<Start>().is_err());
        assert_eq!("private".parse::<Markings>().unwrap(), Markings::Private);
        assert!("both".parse::<Markings>().is_err());
        assert_eq!(Start::Cell { x: 1, y: 2 }.to_string(), "1,2");
    }
}
