//! Many one-robot grid trials stepped together on one thread, each with exactly the
//! result [`GridSim::run`] gives it alone.
//!
//! One robot's step is a chain of dependent operations (position, neighbour loads,
//! choice, next position), so a single trial keeps the core waiting on latency. Here
//! up to [`LANES`] trials run interleaved, their state laid out side by side (one
//! marking array, coverage stamp array and random buffer per lane), so that the chains
//! of several trials overlap. A lane whose trial ends takes the next one with its
//! buffers reset in place, so a trial costs no allocation; when no trial is left the
//! remaining lanes are packed together and stepped with fewer lanes.
//!
//! Every trial keeps its own random streams ([`Purpose::Ties`], [`Purpose::Markings`],
//! [`Purpose::Start`]) and consumes them in the same order as [`GridSim`], so results do
//! not depend on which trials share a batch. The batched rules are node counting and
//! modified node counting with one robot, 4-connectivity and no faults, on grids where
//! every free cell has a neighbour; [`run_trials`] runs anything else through
//! [`GridSim`], one trial after another.

use crate::error::CoreError;
use crate::grid::{Connectivity, Grid};
use crate::grid_sim::{GridConfig, GridOutcome, GridSim, Start, uniform};
use crate::rng::{self, Purpose, Rng};
use crate::rules::{self, Rule, modified_node_counting};

/// Trials stepped together on one thread.
pub const LANES: usize = 4;

/// Random draws buffered per lane and stream (a power of two).
const BUF: usize = 256;

/// Rounds between two refills of the random buffers: each lane consumes at most one
/// draw per stream and round, so a full buffer lasts this long with room to spare.
const REFILL_ROUNDS: u64 = 128;

/// Largest padded grid the lanes take (8 bytes per cell and lane); larger grids run
/// one trial at a time.
const MAX_BATCH_CELLS: usize = 1 << 20;

/// The cell-index bits of a neighbour key (see [`rules::choose`]).
const CELL_BITS: u64 = (1 << 30) - 1;

/// Runs one trial of `config` per seed, each for `coverages` coverages or `max_steps`
/// rounds, and returns their outcomes in seed order: outcome `i` equals
/// `GridSim::new(config, seeds[i])?.run(coverages, max_steps)`. `on_done` is called once
/// per finished trial. Errors are those of [`GridSim::new`].
pub fn run_trials(
    config: &GridConfig,
    seeds: impl IntoIterator<Item = u64>,
    coverages: usize,
    max_steps: u64,
    on_done: &dyn Fn(),
) -> Result<Vec<GridOutcome>, CoreError> {
    let seeds: Vec<u64> = seeds.into_iter().collect();
    let Some(&first) = seeds.first() else {
        return Ok(Vec::new());
    };
    // Validates the config, as every trial would.
    let probe = GridSim::new(config, first)?;
    let Some(mut batch) = Batch::new(config, coverages, max_steps) else {
        let mut probe = Some(probe);
        return seeds
            .iter()
            .map(|&seed| {
                let mut sim = match probe.take() {
                    Some(sim) => sim,
                    None => GridSim::new(config, seed)?,
                };
                let out = sim.run(coverages, max_steps);
                on_done();
                Ok(out)
            })
            .collect();
    };
    Ok(batch.run(&seeds, on_done))
}

/// Whether [`run_trials`] steps trials of `config` together (rather than one by one).
pub fn is_batched(config: &GridConfig) -> bool {
    Batch::new(config, 1, 1).is_some()
}

/// The rule a batch steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    NodeCounting,
    Modified,
}

/// Where each trial's robot starts.
#[derive(Debug, Clone, Copy)]
enum StartCell {
    Fixed(usize),
    Random,
}

/// `keys[perm][d]`: the low half of direction `d`'s choice key (see [`rules::choose`])
/// under the pending tie permutation `perm`, less the robot's cell: `rank << 30` plus
/// the direction's index offset (wrapping).
type KeyTable = [[u64; 4]; KEY_ROWS];

/// Rows of [`KeyTable`]: [`rules::PERMS4`] rounded up to a power of two, so that an index
/// masked to it needs no bounds check.
const KEY_ROWS: usize = 32;

/// The trials still to run and the outcomes so far.
struct Queue<'a> {
    seeds: &'a [u64],
    next: usize,
    out: Vec<Option<GridOutcome>>,
    on_done: &'a dyn Fn(),
}

/// The lanes and everything their trials share.
struct Batch {
    kind: Kind,
    coverages: usize,
    max_steps: u64,
    stride: usize,
    len: usize,
    /// Modified node counting's `k` (0 for node counting).
    k: u32,
    /// Markings before the first step (0 free, [`rules::BLOCKED`] elsewhere).
    template: Vec<u32>,
    thresholds: Vec<u64>,
    keys: Box<KeyTable>,
    start: StartCell,
    free_list: Vec<usize>,
    /// Connected component of each free cell, and each component's size: a trial's
    /// coverable cells are its start cell's component.
    component: Vec<u32>,
    component_size: Vec<u32>,
    lanes: Lanes,
}

/// Per-lane state, as a structure of arrays: lane `l`'s cells are
/// `l * len..(l + 1) * len` of `marks` and `stamps`, its buffers `l * BUF..(l + 1) * BUF`.
/// Idle lanes hold a valid state too (they are stepped, their results dropped).
struct Lanes {
    pos: [usize; LANES],
    marks: Vec<u32>,
    /// The epoch in which each cell was last visited; a lane's epochs only grow, so stamps
    /// of earlier coverages and trials never match the current one.
    stamps: Vec<u32>,
    epoch: [u32; LANES],
    remaining: [u32; LANES],
    coverable: [u32; LANES],
    /// Tie permutations drawn ahead (indices into [`rules::PERM4_CODES`]), a ring per
    /// lane: `tie_used` consumed, `tie_made` drawn.
    tie_perms: Vec<u8>,
    tie_used: [usize; LANES],
    tie_made: [usize; LANES],
    ties: [Rng; LANES],
    /// Modified node counting's marking draws (their high 32 bits), likewise.
    mark_draws: Vec<u32>,
    mark_used: [usize; LANES],
    mark_made: [usize; LANES],
    mark_rng: [Rng; LANES],
    /// Round at which the lane's trial started (its time 0).
    start: [u64; LANES],
    /// The lane's trial (index into the seeds); `None` when idle.
    trial: [Option<usize>; LANES],
    /// Completion times of the trial's coverages, in rounds since its start.
    completions: [Vec<u64>; LANES],
}

/// The tie-break sort keys: row `p` holds, per direction, its rank in tie permutation `p`
/// (bits 30 up) plus its index offset.
fn tie_keys(offsets: &[usize; 8]) -> Box<[[u64; 4]; KEY_ROWS]> {
    let mut keys = Box::new([[0u64; 4]; KEY_ROWS]);
    for (p, row) in keys.iter_mut().take(rules::PERMS4).enumerate() {
        let code = rules::PERM4_CODES[p];
        for (d, key) in row.iter_mut().enumerate() {
            let rank = u64::from(code >> (2 * d) & 3);
            *key = (rank << 30).wrapping_add(offsets[d] as u64);
        }
    }
    keys
}

impl Batch {
    /// A batch for `config`, if its trials can be batched (see the module docs); the
    /// config has been validated.
    fn new(config: &GridConfig, coverages: usize, max_steps: u64) -> Option<Batch> {
        let (kind, k) = match config.rule {
            Rule::NodeCounting => (Kind::NodeCounting, 0),
            Rule::ModifiedNodeCounting { k } => (Kind::Modified, k),
            _ => return None,
        };
        let grid = &config.grid;
        let free_list = grid.free_cell_indices();
        let len = grid.len();
        if config.robots != 1
            || !config.faults.is_empty()
            || grid.connectivity() != Connectivity::Four
            || coverages == 0
            || max_steps == 0
            || len > MAX_BATCH_CELLS
            || free_list.is_empty()
            || free_list.iter().any(|&c| grid.moves(c) == 0)
        {
            return None;
        }
        let start = match config.start {
            Start::Corner => StartCell::Fixed(free_list[0]),
            Start::Cell { x, y } => StartCell::Fixed(grid.index(x, y)?),
            Start::Random => StartCell::Random,
        };
        let template: Vec<u32> = (0..len)
            .map(|c| {
                if grid.is_free_cell(c) {
                    0
                } else {
                    rules::BLOCKED
                }
            })
            .collect();
        let keys = tie_keys(&grid.offsets());
        let (component, component_size) = components(grid);
        let first = free_list[0];
        let idle_cover = component_size[component[first] as usize];
        let lanes = Lanes::idle(first, &template, idle_cover);
        Some(Batch {
            kind,
            coverages,
            max_steps,
            stride: grid.stride(),
            len,
            k,
            template,
            thresholds: match kind {
                Kind::Modified => modified_node_counting::thresholds(k),
                Kind::NodeCounting => Vec::new(),
            },
            keys,
            start,
            free_list,
            component,
            component_size,
            lanes,
        })
    }

    /// Runs a trial per seed; outcomes in seed order.
    fn run(&mut self, seeds: &[u64], on_done: &dyn Fn()) -> Vec<GridOutcome> {
        let mut queue = Queue {
            seeds,
            next: 0,
            out: vec![None; seeds.len()],
            on_done,
        };
        for l in 0..LANES {
            self.lanes.refill(l, self.kind);
        }
        let mut round = 0u64;
        for l in 0..LANES {
            self.take_next(l, round, &mut queue);
        }
        let mut width = LANES;
        loop {
            let active = self.lanes.trial.iter().filter(|t| t.is_some()).count();
            if active == 0 {
                break;
            }
            if queue.next >= seeds.len() && active <= width / 2 {
                self.pack();
                width = active.next_power_of_two();
            }
            round = match (width, self.kind) {
                (8, Kind::NodeCounting) => self.rounds::<8, false>(round),
                (8, Kind::Modified) => self.rounds::<8, true>(round),
                (4, Kind::NodeCounting) => self.rounds::<4, false>(round),
                (4, Kind::Modified) => self.rounds::<4, true>(round),
                (2, Kind::NodeCounting) => self.rounds::<2, false>(round),
                (2, Kind::Modified) => self.rounds::<2, true>(round),
                (_, Kind::NodeCounting) => self.rounds::<1, false>(round),
                (_, Kind::Modified) => self.rounds::<1, true>(round),
            };
            self.settle(width, round, &mut queue);
        }
        queue.out.into_iter().flatten().collect()
    }

    /// Steps lanes `0..K` from `round` until some lane completes a coverage, reaches its
    /// step cap, or its random buffers are due for a refill; returns the round reached.
    #[inline(never)]
    fn rounds<const K: usize, const MODIFIED: bool>(&mut self, mut round: u64) -> u64 {
        let mut stop = round + REFILL_ROUNDS;
        for l in 0..K {
            if self.lanes.trial[l].is_some() {
                stop = stop.min(self.lanes.start[l].saturating_add(self.max_steps));
            }
        }
        let (s, len, k) = (self.stride, self.len, self.k);
        let keys = &*self.keys;
        let thresholds = &self.thresholds[..];
        let Lanes {
            pos,
            marks,
            stamps,
            epoch,
            remaining,
            tie_perms,
            tie_used,
            mark_draws,
            mark_used,
            ..
        } = &mut self.lanes;
        let (marks, stamps) = (&mut marks[..K * len], &mut stamps[..K * len]);
        let (tie_perms, mark_draws) = (&tie_perms[..K * BUF], &mark_draws[..K * BUF]);
        while round < stop {
            round += 1;
            let mut done = false;
            for l in 0..K {
                let m = &mut marks[l * len..(l + 1) * len];
                let cur = pos[l];
                if MODIFIED {
                    // Count x rises with probability (k - x)/k; a draw only for 0 < x < k
                    // (at x = 0 the threshold is 2^32, at x = k it is 0).
                    let x = m[cur];
                    let used = mark_used[l];
                    let r = mark_draws[l * BUF + (used & (BUF - 1))];
                    mark_used[l] = used + usize::from(x.wrapping_sub(1) < k.wrapping_sub(1));
                    let thr = thresholds.get(x as usize).copied().unwrap_or(0);
                    m[cur] = x + u32::from(u64::from(r) < thr);
                } else {
                    m[cur] = rules::bump(m[cur]);
                }
                let w = &m[cur - s..=cur + s];
                let v = [w[0], w[s + 1], w[2 * s], w[s - 1]];
                let used = tie_used[l];
                let perm = usize::from(tie_perms[l * BUF + (used & (BUF - 1))]);
                let low = &keys[perm & (KEY_ROWS - 1)];
                let c = cur as u64;
                let key = |d: usize| (u64::from(v[d]) << 32) + c.wrapping_add(low[d]);
                let kmin = key(0).min(key(1)).min(key(2).min(key(3)));
                let min = (kmin >> 32) as u32;
                let tied: u32 = v.iter().map(|&x| u32::from(x == min)).sum();
                tie_used[l] = used + usize::from(tied >= 2);
                let next = (kmin & CELL_BITS) as usize;
                pos[l] = next;
                let st = &mut stamps[l * len..(l + 1) * len];
                let e = epoch[l];
                let fresh = st[next] != e;
                st[next] = e;
                remaining[l] -= u32::from(fresh);
                done |= remaining[l] == 0;
            }
            if done {
                break;
            }
        }
        round
    }

    /// After [`Self::rounds`]: records completed coverages, ends trials that are done or
    /// at their cap (giving their lanes the next trials), refills the random buffers.
    fn settle(&mut self, width: usize, round: u64, queue: &mut Queue<'_>) {
        for l in 0..width {
            let lanes = &mut self.lanes;
            let mut finished = false;
            if lanes.remaining[l] == 0 {
                lanes.new_epoch(l, self.len);
                lanes.remaining[l] = lanes.coverable[l];
                if lanes.trial[l].is_some() {
                    lanes.completions[l].push(round - lanes.start[l]);
                    finished = lanes.completions[l].len() >= self.coverages;
                }
            }
            if lanes.trial[l].is_some() && (finished || round - lanes.start[l] >= self.max_steps) {
                self.finish(l, round, queue);
                self.take_next(l, round, queue);
            }
            self.lanes.refill(l, self.kind);
        }
    }

    /// Records the outcome of lane `l`'s trial at `round`.
    fn finish(&mut self, l: usize, round: u64, queue: &mut Queue<'_>) {
        let lanes = &mut self.lanes;
        let Some(trial) = lanes.trial[l].take() else {
            return;
        };
        let steps = round - lanes.start[l];
        let mut previous = 0;
        let cover_times = lanes.completions[l]
            .iter()
            .map(|&t| {
                let d = t - previous;
                previous = t;
                d as f64
            })
            .collect();
        let completed = lanes.completions[l].len();
        let outcome = GridOutcome {
            cover_times,
            steps,
            robot_steps: steps,
            completed,
            hit_step_cap: completed < self.coverages && steps >= self.max_steps,
            covered_fraction: 1.0 - f64::from(lanes.remaining[l]) / f64::from(lanes.coverable[l]),
            live_robots: 1,
        };
        if let Some(slot) = queue.out.get_mut(trial) {
            *slot = Some(outcome);
        }
        (queue.on_done)();
    }

    /// Moves the active lanes to the front, keeping their order.
    fn pack(&mut self) {
        let mut to = 0;
        for from in 0..LANES {
            if self.lanes.trial[from].is_some() {
                if from != to {
                    self.lanes.swap(from, to, self.len);
                }
                to += 1;
            }
        }
    }

    /// Gives lane `l` the next trial of the queue, starting at `round` (or leaves it idle).
    fn take_next(&mut self, l: usize, round: u64, queue: &mut Queue<'_>) {
        let Some(&seed) = queue.seeds.get(queue.next) else {
            return;
        };
        let trial = queue.next;
        queue.next += 1;
        let pos = match self.start {
            StartCell::Fixed(c) => c,
            StartCell::Random => {
                let mut r = rng::stream(seed, Purpose::Start);
                self.free_list[uniform(&mut r, self.free_list.len())]
            }
        };
        let len = self.len;
        let lanes = &mut self.lanes;
        lanes.trial[l] = Some(trial);
        lanes.start[l] = round;
        lanes.completions[l].clear();
        lanes.marks[l * len..(l + 1) * len].copy_from_slice(&self.template);
        lanes.new_epoch(l, len);
        lanes.pos[l] = pos;
        let coverable = self.component_size[self.component[pos] as usize];
        lanes.coverable[l] = coverable;
        // The start cell is visited at time 0 (its component has at least two cells).
        lanes.stamps[l * len + pos] = lanes.epoch[l];
        lanes.remaining[l] = coverable - 1;
        lanes.ties[l] = rng::stream(seed, Purpose::Ties);
        lanes.tie_used[l] = 0;
        lanes.tie_made[l] = 0;
        lanes.mark_rng[l] = rng::stream(seed, Purpose::Markings);
        lanes.mark_used[l] = 0;
        lanes.mark_made[l] = 0;
        lanes.refill(l, self.kind);
    }
}

impl Lanes {
    /// Every lane idle at `first` with fresh markings (`template`, one array per lane)
    /// and `cover` cells of its component to go.
    fn idle(first: usize, template: &[u32], cover: u32) -> Self {
        Lanes {
            pos: [first; LANES],
            marks: template.repeat(LANES),
            stamps: vec![0; LANES * template.len()],
            epoch: [1; LANES],
            remaining: [cover; LANES],
            coverable: [cover; LANES],
            tie_perms: vec![0; LANES * BUF],
            tie_used: [0; LANES],
            tie_made: [0; LANES],
            ties: std::array::from_fn(|_| rng::stream(0, Purpose::Ties)),
            mark_draws: vec![0; LANES * BUF],
            mark_used: [0; LANES],
            mark_made: [0; LANES],
            mark_rng: std::array::from_fn(|_| rng::stream(0, Purpose::Markings)),
            start: [0; LANES],
            trial: [None; LANES],
            completions: std::array::from_fn(|_| Vec::new()),
        }
    }

    /// Starts a coverage in lane `l` in which no cell has been visited yet.
    fn new_epoch(&mut self, l: usize, len: usize) {
        if self.epoch[l] >= u32::MAX - 1 {
            self.stamps[l * len..(l + 1) * len].fill(0);
            self.epoch[l] = 0;
        }
        self.epoch[l] += 1;
    }

    /// Draws ahead until lane `l`'s buffers are full.
    fn refill(&mut self, l: usize, kind: Kind) {
        while self.tie_made[l] - self.tie_used[l] < BUF {
            let x = rng::bits(&mut self.ties[l]);
            // The index `rules::random_perm4` picks.
            let perm = (((x >> 32) * rules::PERMS4 as u64) >> 32) as usize % rules::PERMS4;
            self.tie_perms[l * BUF + (self.tie_made[l] & (BUF - 1))] = perm as u8;
            self.tie_made[l] += 1;
        }
        if kind == Kind::Modified {
            while self.mark_made[l] - self.mark_used[l] < BUF {
                let r = (rng::bits(&mut self.mark_rng[l]) >> 32) as u32;
                self.mark_draws[l * BUF + (self.mark_made[l] & (BUF - 1))] = r;
                self.mark_made[l] += 1;
            }
        }
    }

    /// Exchanges the states of lanes `a` and `b`.
    fn swap(&mut self, a: usize, b: usize, len: usize) {
        let (lo, hi) = (a.min(b), a.max(b));
        for cells in [&mut self.marks, &mut self.stamps] {
            let (x, y) = cells.split_at_mut(hi * len);
            x[lo * len..(lo + 1) * len].swap_with_slice(&mut y[..len]);
        }
        let (x, y) = self.tie_perms.split_at_mut(hi * BUF);
        x[lo * BUF..(lo + 1) * BUF].swap_with_slice(&mut y[..BUF]);
        let (x, y) = self.mark_draws.split_at_mut(hi * BUF);
        x[lo * BUF..(lo + 1) * BUF].swap_with_slice(&mut y[..BUF]);
        self.pos.swap(a, b);
        self.epoch.swap(a, b);
        self.remaining.swap(a, b);
        self.coverable.swap(a, b);
        self.tie_used.swap(a, b);
        self.tie_made.swap(a, b);
        self.ties.swap(a, b);
        self.mark_used.swap(a, b);
        self.mark_made.swap(a, b);
        self.mark_rng.swap(a, b);
        self.start.swap(a, b);
        self.trial.swap(a, b);
        self.completions.swap(a, b);
    }
}

/// The connected component of every cell (free cells only; others 0) and the size of
/// each component.
fn components(grid: &Grid) -> (Vec<u32>, Vec<u32>) {
    let mut label = vec![u32::MAX; grid.len()];
    let mut sizes = Vec::new();
    let mut queue = Vec::new();
    for start in grid.free_cell_indices() {
        if label[start] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        label[start] = id;
        queue.clear();
        queue.push(start);
        let mut head = 0;
        while let Some(&c) = queue.get(head) {
            head += 1;
            for n in grid.neighbours(c) {
                if label[n] == u32::MAX {
                    label[n] = id;
                    queue.push(n);
                }
            }
        }
        sizes.push(queue.len() as u32);
    }
    for l in &mut label {
        if *l == u32::MAX {
            *l = 0;
        }
    }
    (label, sizes)
}
