//! Statistical evidence that the grid models do what the paper and the literature say:
//! the random walk's cover time against an exact Markov-chain computation, and the
//! paper's modified-node-counting effect (section VII: repeated cover times rise, peak,
//! then settle at the random-walk level). Fixed seeds; tolerances from standard errors.

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_sim::{GridConfig, GridSim};
use ant_core::rng::trial_seed;
use ant_core::rules::{DEFAULT_K, Rule};

/// Exact expected cover time of a random walk on `grid` from `start` (cell index): the
/// expected number of moves until every free cell has been visited.
///
/// The chain's state is (position, visited set). With `E(p, S)` the expected remaining
/// moves, `E(p, V) = 0` and `E(p, S) = 1 + mean over neighbours n of E(n, S ∪ {n})`. Sets
/// are solved in decreasing size: for a fixed `S` the unknowns `E(·, S)` form a small
/// linear system (moves that stay inside `S`), while moves leaving `S` lead to larger,
/// already solved sets.
fn exact_cover_time(grid: &Grid, start: usize) -> f64 {
    let cells = grid.free_cell_indices();
    let n = cells.len();
    assert!(n <= 16, "the exact computation is exponential in the cells");
    let local = |c: usize| cells.iter().position(|&x| x == c).unwrap();
    let nbrs: Vec<Vec<usize>> = cells
        .iter()
        .map(|&c| grid.neighbours(c).map(local).collect())
        .collect();
    let full = (1usize << n) - 1;
    // e[set][p]; only p in set is meaningful.
    let mut e = vec![vec![0.0f64; n]; 1 << n];
    let mut sets: Vec<usize> = (1..full).collect();
    sets.sort_by_key(|s| std::cmp::Reverse(s.count_ones()));
    for s in sets {
        let members: Vec<usize> = (0..n).filter(|&p| s >> p & 1 == 1).collect();
        let m = members.len();
        // (I - P_S) x = b, dense Gaussian elimination with partial pivoting.
        let mut a = vec![vec![0.0f64; m + 1]; m];
        for (i, &p) in members.iter().enumerate() {
            let deg = nbrs[p].len() as f64;
            a[i][i] = 1.0;
            a[i][m] = 1.0;
            for &q in &nbrs[p] {
                if s >> q & 1 == 1 {
                    let j = members.iter().position(|&x| x == q).unwrap();
                    a[i][j] -= 1.0 / deg;
                } else {
                    a[i][m] += e[s | 1 << q][q] / deg;
                }
            }
        }
        for col in 0..m {
            let piv = (col..m)
                .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
                .unwrap();
            a.swap(col, piv);
            let pivot_row = a[col].clone();
            for (row, r) in a.iter_mut().enumerate() {
                if row != col {
                    let f = r[col] / pivot_row[col];
                    if f != 0.0 {
                        for (x, &p) in r[col..].iter_mut().zip(&pivot_row[col..]) {
                            *x -= f * p;
                        }
                    }
                }
            }
        }
        for (i, &p) in members.iter().enumerate() {
            e[s][p] = a[i][m] / a[i][i];
        }
    }
    let s0 = local(start);
    if n == 1 { 0.0 } else { e[1 << s0][s0] }
}

/// Mean and standard error of the first cover time of `trials` independent runs.
fn first_cover_times(config: &GridConfig, trials: u64) -> (f64, f64) {
    let mut sum = 0.0;
    let mut sum2 = 0.0;
    for t in 0..trials {
        let mut sim = GridSim::new(config, trial_seed(2003, t)).unwrap();
        let out = sim.run(1, 1_000_000);
        assert_eq!(out.completed, 1);
        let c = out.cover_times[0];
        sum += c;
        sum2 += c * c;
    }
    let n = trials as f64;
    let mean = sum / n;
    let var = (sum2 - n * mean * mean) / (n - 1.0);
    (mean, (var / n).sqrt())
}

#[test]
fn exact_computation_is_right_on_a_hand_checked_case() {
    // 2 x 2 with 4-connectivity is the 4-cycle: from a vertex, the walk's cover time is
    // 1 (first new vertex) + 2 (the second: gambler's ruin on a path of 3) + 3 (the last:
    // from an end of a path of 4) = 6.
    let g = Grid::open(2, 2, Connectivity::Four).unwrap();
    let e = exact_cover_time(&g, g.index(0, 0).unwrap());
    assert!((e - 6.0).abs() < 1e-9, "{e}");
    // A 1 x 3 corridor from one end: 1 move to the middle, and from the middle
    // E = 1 + (1/2)(1 + E) (half the time it steps back first), E = 3: in all 4.
    let g = Grid::open(3, 1, Connectivity::Four).unwrap();
    let e = exact_cover_time(&g, g.index(0, 0).unwrap());
    assert!((e - 4.0).abs() < 1e-9, "{e}");
}

#[test]
fn random_walk_cover_time_matches_the_markov_chain() {
    let cases = [
        (2, 2, Connectivity::Four, 4_000),
        (3, 3, Connectivity::Four, 4_000),
        (4, 3, Connectivity::Four, 4_000),
        (3, 3, Connectivity::Eight, 4_000),
    ];
    for (w, h, conn, trials) in cases {
        let grid = Grid::open(w, h, conn).unwrap();
        let exact = exact_cover_time(&grid, grid.index(0, 0).unwrap());
        let config = GridConfig::new(grid, Rule::RandomWalk);
        let (mean, se) = first_cover_times(&config, trials);
        eprintln!("{w}x{h} {conn}-connected: simulated {mean:.3} ± {se:.3}, exact {exact:.4}");
        assert!(
            (mean - exact).abs() < 4.0 * se,
            "{w}x{h} {conn}-connected: simulated {mean:.3} ± {se:.3}, exact {exact:.3}"
        );
    }
}

#[test]
fn random_walk_on_a_map_with_obstacles_matches_the_markov_chain() {
    // The free cells form a path of 7 cells (6 edges) entered 3 edges from one end: the
    // walk first reaches an end (3 · 3 moves), then walks to the other (6² moves).
    let grid = Grid::from_ascii("...\n.#.\n..#\n", Connectivity::Four).unwrap();
    let exact = exact_cover_time(&grid, grid.index(0, 0).unwrap());
    assert!((exact - 45.0).abs() < 1e-9, "{exact}");
    let (mean, se) = first_cover_times(&GridConfig::new(grid, Rule::RandomWalk), 4_000);
    eprintln!("3x3 with obstacles: simulated {mean:.3} ± {se:.3}, exact {exact:.4}");
    assert!((mean - exact).abs() < 4.0 * se, "{mean} ± {se} vs {exact}");
}

/// Per-trial means of cover times over coverage blocks.
struct Blocks {
    /// `means[trial][block]`.
    means: Vec<Vec<f64>>,
}

impl Blocks {
    /// Mean over trials of block `b` and its standard error (from the spread of the
    /// per-trial block means: coverages of one trial are not independent).
    fn mean_se(&self, b: usize) -> (f64, f64) {
        let xs: Vec<f64> = self.means.iter().map(|t| t[b]).collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, (var / n).sqrt())
    }
}

fn blocks(rule: Rule, trials: u64, coverages: usize, block: usize) -> (Blocks, Vec<GridSim>) {
    let mut means = Vec::new();
    let mut sims = Vec::new();
    for t in 0..trials {
        let grid = Grid::open(15, 15, Connectivity::Four).unwrap();
        let mut sim = GridSim::new(&GridConfig::new(grid, rule), trial_seed(170, t)).unwrap();
        let out = sim.run(coverages, u64::MAX);
        assert_eq!(out.completed, coverages);
        means.push(
            out.cover_times
                .chunks(block)
                .map(|c| c.iter().sum::<f64>() / c.len() as f64)
                .collect(),
        );
        sims.push(sim);
    }
    (Blocks { means }, sims)
}

#[test]
fn modified_node_counting_rises_peaks_and_settles_at_the_random_walk_level() {
    // Paper section VII, figure 9: on an obstacle-free 15 x 15 grid with k = 170 the
    // cover time rises as the cells saturate, peaks, and settles at the cover time of a
    // random walk once every cell holds k.
    let (trials, coverages, block) = (12, 100, 10);
    let (mnc, sims) = blocks(
        Rule::ModifiedNodeCounting { k: DEFAULT_K },
        trials,
        coverages,
        block,
    );
    // By the end every cell is saturated, so the rule *is* a random walk from then on.
    for sim in &sims {
        assert!(
            sim.marking_field(0)
                .unwrap()
                .iter()
                .all(|&x| x == DEFAULT_K)
        );
    }
    // The random walk's repeated cover times (coverage 2 on: like the late coverages of
    // modified node counting, they start wherever the previous one ended).
    let (rw, _) = blocks(Rule::RandomWalk, trials, 21, 20);
    let rw_means: Vec<f64> = rw.means.iter().map(|t| t[1]).collect();
    let rw_mean = rw_means.iter().sum::<f64>() / trials as f64;
    let rw_se = (rw_means.iter().map(|x| (x - rw_mean).powi(2)).sum::<f64>()
        / (trials as f64 - 1.0)
        / trials as f64)
        .sqrt();

    let nblocks = coverages / block;
    let stats: Vec<(f64, f64)> = (0..nblocks).map(|b| mnc.mean_se(b)).collect();
    let (peak, &(peak_mean, peak_se)) = stats
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.0.total_cmp(&b.1.0))
        .unwrap();
    let (first, first_se) = stats[0];
    let (late, late_se) = stats[nblocks - 1];
    let report = format!("blocks of {block}: {stats:.0?}; random walk {rw_mean:.0} ± {rw_se:.0}");
    eprintln!("{report}");
    // Rise: the first coverages are fast (node counting), far below the peak.
    assert!(
        first + 4.0 * (first_se.hypot(peak_se)) < peak_mean,
        "{report}"
    );
    assert!(first + 4.0 * first_se.hypot(rw_se) < rw_mean, "{report}");
    // Peak: above the random-walk level, and before the end.
    assert!(peak < nblocks - 2, "{report}");
    assert!(peak_mean - 4.0 * peak_se.hypot(late_se) > late, "{report}");
    // Settle: the last coverages are at the random-walk level.
    assert!(
        (late - rw_mean).abs() < 4.0 * late_se.hypot(rw_se),
        "{report}"
    );
}
