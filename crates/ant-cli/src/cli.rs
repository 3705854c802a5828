//! The command line, as clap types only: doc comments are the help text.

use std::path::PathBuf;

use ant_sim::runs::grid::{self, GridSpec};
use ant_sim::runs::sim;
use ant_sim::world::Setting;
use clap::builder::TypedValueParser as _;
use clap::{Args, Parser, Subcommand, ValueEnum};

/// Trail-laying ant robots that cover terrain without knowing where they are
/// (Svennebring & Koenig): grid models, physics simulation, the paper's experiments.
#[derive(Debug, Parser)]
#[command(name = "antcov", version, about, propagate_version = true)]
pub struct Cli {
    /// What to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Ant coverage rules on a grid (node counting, modified node counting, random walk, …):
    /// cover times of successive coverages over many seeded trials.
    Grid(GridArgs),
    /// The simulated Pebbles robots (rapier2d physics, trails, IR sensors) in a world
    /// file: cover times per coverage, covered fraction over time, stuck events.
    Sim(SimArgs),
    /// Validate world files (or bundled world names) and summarise each: size, walls,
    /// robots, faults and which patches count for coverage.
    Check(CheckArgs),
    /// Reproduce one of the paper's results by name (see --list): prints paper vs measured
    /// (mean, 95 % CI, n) and writes NAME.json, NAME.csv and NAME.png into --out.
    Experiment(ExperimentArgs),
    /// Fit the k of modified node counting whose cover-time peak comes at the coverage
    /// index where a physics `saturation` run peaked (the paper chose k = 170 by hand).
    Calibrate(CalibrateArgs),
    /// Summarise an MCAP log of `antcov sim --log`: world, robots, seed, version, simulated
    /// duration, coverages and their cover times, faults, messages per topic.
    Info(InfoArgs),
    /// Rebuild a logged run from the scenario and commands its MCAP log embeds: check it is
    /// identical (--verify), or write the rebuilt run's log (--log).
    Replay(ReplayArgs),
    /// Run a world continuously as a server: a live Foxglove view over WebSocket, an
    /// HTTP/JSON control API (status, commands, pause and step, snapshots, events) and
    /// continuous MCAP recording. Binds to 127.0.0.1 unless told otherwise.
    Serve(ServeArgs),
}

/// `antcov serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// A world file (`worlds/factory-25x25.toml`) or a bundled world's name.
    pub world: PathBuf,
    /// Number of robots (overrides the world file; extra robots are placed at random).
    #[arg(long)]
    pub robots: Option<u32>,
    /// Controller (default: the world file's run.controller).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Shared or private trails (default: the world file's run.trails).
    #[arg(long, value_enum)]
    pub trails: Option<MarkingsArg>,
    /// Change a field of the world file before running (as `antcov sim --set`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<Setting>,
    /// Seed (default: the world file's run.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Simulation rate: a multiple of real time (`1` = real time, `10`, `0.5`) or `max`
    /// (as fast as possible); changeable at run time. Not the robots' own speed factor.
    #[arg(long, default_value = "1")]
    pub speed: String,
    /// Start paused (resume or single-step through the API).
    #[arg(long)]
    pub paused: bool,
    /// Stop after this many simulated seconds (default: run until stopped).
    #[arg(long, value_name = "SECONDS")]
    pub until: Option<f64>,
    /// Address to bind the HTTP API and the WebSocket to. Anything but a loopback address
    /// needs an access token (--token-file or ANTCOV_TOKEN).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: String,
    /// HTTP API port (0: any free port; the one chosen is printed).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Foxglove WebSocket port (0: any free port; the one chosen is printed).
    #[arg(long, default_value_t = 8765)]
    pub ws_port: u16,
    /// A file holding the access token that control requests must carry (`Authorization:
    /// Bearer TOKEN`); the environment variable ANTCOV_TOKEN is read when this is not given.
    #[arg(long, value_name = "FILE")]
    pub token_file: Option<PathBuf>,
    /// Record the run into MCAP files in this directory (created if missing), each
    /// replayable with `antcov replay --verify`.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Start a new recording file when the current one reaches this many MiB.
    #[arg(long, default_value_t = 1024, value_name = "MIB", requires = "record",
          value_parser = clap::value_parser!(u64).range(1..=1_048_576))]
    pub rotate_size: u64,
    /// Also start a new recording file every this many simulated seconds.
    #[arg(long, value_name = "SECONDS", requires = "record")]
    pub rotate_every: Option<f64>,
    /// Overwrite recording files of an earlier run of the same world and seed.
    #[arg(long, requires = "record")]
    pub force: bool,
    /// Topics to publish and record, comma-separated (as `antcov sim --log-topics`).
    #[arg(long, value_delimiter = ',')]
    pub log_topics: Vec<String>,
    /// Topic rates (as `antcov sim --log-rate`): `poses=HZ`, `grids=SECONDS`, `scene=SECONDS`.
    #[arg(long, value_name = "KEY=VALUE")]
    pub log_rate: Vec<String>,
    /// Most messages per wall-clock second live clients get of a topic (the recording
    /// keeps every one): `tf=HZ` (default 30), `readings=HZ` (5), `scene=HZ` (1),
    /// `grids=HZ` (1; a grid only when changed), `fraction=HZ` (4), `time=HZ` (the
    /// simulation clock, 30); repeatable.
    #[arg(long, value_name = "KEY=HZ")]
    pub live_rate: Vec<String>,
}

/// `antcov info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The MCAP log.
    pub log: PathBuf,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// `antcov replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The MCAP log of the run to rebuild.
    pub log: PathBuf,
    /// Check that the rebuilt run logs exactly the same messages; on a difference, say at
    /// which step, on which topic, and exit 1.
    #[arg(long)]
    pub verify: bool,
    /// Write the rebuilt run's log here (byte-identical to the original for an identical
    /// run).
    #[arg(long = "log", value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Overwrite the --log file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Logging flags of `antcov sim`.
#[derive(Debug, Args, Clone)]
pub struct LogArgs {
    /// Write the first trial as an MCAP log that opens in Foxglove (robots, walls, trails,
    /// coverage, sensor readings, events; simulated time), replayable with `antcov replay`.
    /// An existing file is never overwritten without --force. Ctrl-C or SIGTERM stops the
    /// run and finishes the log.
    #[arg(long = "log", value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Topics to log, comma-separated: scene, tf, trail, coverage, readings, fraction,
    /// events (default: all; the event data replay needs is always logged).
    #[arg(long, value_delimiter = ',', requires = "log")]
    pub log_topics: Vec<String>,
    /// Rates: `poses=HZ` (the /tf rate, default 2), `grids=SECONDS` (trail and coverage
    /// grids, default 60), `scene=SECONDS` (walls and robot shapes, default 10); repeatable.
    #[arg(
        long,
        value_name = "KEY=VALUE",
        requires = "log",
        allow_hyphen_values = true
    )]
    pub log_rate: Vec<String>,
    /// Overwrite the --log file if it exists.
    #[arg(long, requires = "log")]
    pub force: bool,
}

/// `antcov calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The `saturation.json` of `antcov experiment saturation`.
    #[arg(long, default_value = "results/saturation.json")]
    pub from: PathBuf,
    /// Grid trials per k value.
    #[arg(long, default_value_t = 48, allow_hyphen_values = true, value_parser = whole(2, u64::MAX))]
    pub trials: u64,
    /// Also draw Fig. 9 into this PNG: modified node counting (grid) at the fitted k and
    /// the simulated Pebbles (physics) of the saturation run, cover time over the first vs
    /// coverage index, their peaks aligned by the fit.
    #[arg(long, value_name = "PNG")]
    pub figure: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunFlags,
}

/// `antcov experiment`.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// The experiment to run (see --list), or `all` for every reproduction of the paper's
    /// results (the sweeps beyond the paper, marked in --list, run only when named).
    #[arg(required_unless_present_any = ["list", "markdown", "replot"])]
    pub name: Option<String>,
    /// List the experiments: name, the paper's claim and its source, what is checked.
    #[arg(long, conflicts_with_all = ["name", "markdown"])]
    pub list: bool,
    /// Trials per part (each rule or variant is a part); default: the experiment's own.
    #[arg(long, allow_hyphen_values = true, value_parser = whole(1, u64::MAX))]
    pub trials: Option<u64>,
    /// Master seed; trial i draws from streams derived from (seed, i).
    #[arg(long, default_value_t = grid::DEFAULT_SEED, allow_hyphen_values = true, value_parser = whole(0, u64::MAX))]
    pub seed: u64,
    /// Worker threads (0 = one per core; at most 256). Results do not depend on it.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = threads)]
    pub threads: usize,
    /// A small version that finishes in seconds (what CI runs); noisier numbers.
    #[arg(long)]
    pub quick: bool,
    /// Directory for NAME.json, NAME.csv and NAME.png (created if needed).
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
    /// Exit with 3 when a claim's check fails or a complete run could not decide it (too
    /// few trials, unfinished trials, not measured, not applicable), after writing every
    /// report, so that a pipeline can gate on the paper's claims; without it a FAIL is
    /// reported and the exit code is 0. A check left undecided by Ctrl-C does not count
    /// (the run exits 130).
    #[arg(long)]
    pub check: bool,
    /// Also write a Markdown summary of every NAME.json in --out to this file, figures
    /// linked relative to it (`--out docs/results --markdown docs/RESULTS.md`). Without
    /// NAME, only writes the summary from the JSON already there.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// With --markdown: show each experiment beside its run in DIR (an --out of another
    /// `antcov experiment` run, say with `--set trail.kind=pen`), its table with a column
    /// for each run and the other run's checks and figure after its own.
    #[arg(long, value_name = "DIR", requires = "markdown")]
    pub compare: Option<PathBuf>,
    /// Redraw NAME.png from every NAME.json in --out without running anything (replaces
    /// the figures there).
    #[arg(long, conflicts_with_all = ["name", "list"])]
    pub replot: bool,
    /// Change a field of every world the experiment loads: `key=value`, the key as the
    /// world file's tables spell it and the value as TOML (`--set robot.track_slip=0.1
    /// --set robot.ir.max_range=0.25`); repeatable, checked like the file's own fields,
    /// and recorded in NAME.json. The experiment's own changes (its variant, cleaning on or
    /// off) still apply on top.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<Setting>,
    /// Write an MCAP log of each physics trial into DIR/NAME/ (`PART-tNNNN.mcap`, as
    /// `antcov sim --log` writes them; `antcov replay --verify` checks each). Grid parts
    /// are not logged (`antcov grid --log` logs a grid run). A DIR/NAME that holds files is
    /// refused unless --force.
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
    /// Which trials --log-dir logs: all, or the first (trial 0) of each part.
    #[arg(long, value_enum, default_value_t = crate::experiments::logs::LogTrials::All, requires = "log_dir")]
    pub log_trials: crate::experiments::logs::LogTrials,
    /// Topics of the --log-dir logs (as `antcov sim --log-topics`).
    #[arg(long, value_delimiter = ',', requires = "log_dir")]
    pub log_topics: Vec<String>,
    /// Rates of the --log-dir logs (as `antcov sim --log-rate`).
    #[arg(
        long,
        value_name = "KEY=VALUE",
        requires = "log_dir",
        allow_hyphen_values = true
    )]
    pub log_rate: Vec<String>,
    /// Testing aid: behave as if Ctrl-C was pressed after this many finished trials.
    #[arg(long, hide = true)]
    pub interrupt_after_trials: Option<u64>,
}

/// `antcov sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// A world file (`worlds/arena-2x2.5.toml`) or a bundled world's name (`arena-2x2.5`).
    pub world: PathBuf,
    /// Number of robots (overrides the world file; extra robots are placed at random).
    #[arg(long, allow_hyphen_values = true, value_parser = whole(1, u32::MAX.into()).map(|v| v as u32))]
    pub robots: Option<u32>,
    /// Controller: pebbles (obstacle + trail avoidance) or no-trails (the paper's baseline).
    /// Default: the world file's run.controller, which is pebbles unless the file sets it
    /// (no bundled world does).
    #[arg(long, value_enum, allow_hyphen_values = true)]
    pub controller: Option<ControllerArg>,
    /// Whether robots sense each other's trails (shared) or only their own (private);
    /// the physics counterpart of `antcov grid --markings`. Default: the world file's
    /// run.trails.
    #[arg(long, value_enum, allow_hyphen_values = true)]
    pub trails: Option<MarkingsArg>,
    /// Stop each trial after this many coverages (default: the world file's run.coverages).
    #[arg(long, allow_hyphen_values = true, value_parser = whole(1, sim::MAX_COVERAGES as u64).map(|v| v as usize))]
    pub coverages: Option<usize>,
    /// Simulated seconds per trial at most (default: the world file's run.duration).
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Interval of the covered-fraction time series, simulated seconds.
    #[arg(long, default_value_t = sim::DEFAULT_SAMPLE_EVERY, allow_hyphen_values = true)]
    pub sample_every: f64,
    /// Also write the first trial's robot poses to this CSV file (columns time, robot, x,
    /// y, heading_deg, covered, coverages), in whole rows under a temporary name beside it,
    /// renamed into place when the trial ends; an existing file is never overwritten.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// Interval of the --trace rows, simulated seconds (default: one control tick).
    #[arg(
        long,
        default_value_t = 0.2,
        requires = "trace",
        allow_hyphen_values = true
    )]
    pub trace_every: f64,
    /// Change a field of the world file before running: `key=value`, the key as the
    /// file's tables spell it and the value as TOML (`--set robot.track_slip=0.1 --set
    /// run.trails=private`); repeatable. Checked like the file's own fields.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<Setting>,
    #[command(flatten)]
    pub trials: SimTrialArgs,
    #[command(flatten)]
    pub log: LogArgs,
}

/// `--controller`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ControllerArg {
    /// Obstacle and trail avoidance (paper section V).
    Pebbles,
    /// Forward motion with obstacle avoidance only (paper section VI-A's comparison).
    NoTrails,
}

/// Trial flags of `antcov sim` (the seed defaults to the world file's).
#[derive(Debug, Args, Clone)]
pub struct SimTrialArgs {
    /// Number of independent trials.
    #[arg(long, default_value_t = sim::DEFAULT_TRIALS, allow_hyphen_values = true, value_parser = whole(1, u64::MAX))]
    pub trials: u64,
    /// Index of the first trial: the run is trials FIRST .. FIRST + --trials of the seed.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = whole(0, u64::MAX))]
    pub first_trial: u64,
    /// Master seed (default: the world file's run.seed).
    #[arg(long, allow_hyphen_values = true, value_parser = whole(0, u64::MAX))]
    pub seed: Option<u64>,
    /// Worker threads (0 = one per core; at most 256). Results do not depend on it.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = threads)]
    pub threads: usize,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `antcov check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// World files (`worlds/arena-2x2.5.toml`) or bundled world names (`arena-2x2.5`).
    #[arg(required = true)]
    pub worlds: Vec<PathBuf>,
    /// Print one JSON array on stdout (a summary or an error per file).
    #[arg(long)]
    pub json: bool,
}

/// Flags shared by every command that runs seeded trials.
#[derive(Debug, Args, Clone)]
pub struct TrialArgs {
    /// Number of independent trials (each from its own seed stream).
    #[arg(long, default_value_t = grid::DEFAULT_TRIALS, allow_hyphen_values = true, value_parser = whole(1, u64::MAX))]
    pub trials: u64,
    #[command(flatten)]
    pub run: RunFlags,
}

/// Seed, threads and output format of a seeded run.
#[derive(Debug, Args, Clone)]
pub struct RunFlags {
    /// Master seed; trial i draws from streams derived from (seed, i).
    #[arg(long, default_value_t = grid::DEFAULT_SEED, allow_hyphen_values = true, value_parser = whole(0, u64::MAX))]
    pub seed: u64,
    /// Worker threads (0 = one per core; at most 256). Results do not depend on it.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = threads)]
    pub threads: usize,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `antcov grid`.
#[derive(Debug, Args)]
pub struct GridArgs {
    /// Coverage rule: node-counting, modified-node-counting, random-walk, lrta,
    /// edge-counting or vertex-ant-walk.
    #[arg(long, default_value = grid::DEFAULT_RULE, allow_hyphen_values = true)]
    pub rule: String,
    /// Open grid size WIDTHxHEIGHT (ignored with --world).
    #[arg(
        long,
        default_value_t = GridSize(grid::DEFAULT_SIZE),
        conflicts_with = "world",
        allow_hyphen_values = true
    )]
    pub size: GridSize,
    /// ASCII map file: '.' free, '#' blocked, one line per row.
    #[arg(long)]
    pub world: Option<PathBuf>,
    /// Number of robots.
    #[arg(long, default_value_t = GridSpec::default().robots, allow_hyphen_values = true, value_parser = whole(1, u32::MAX.into()).map(|v| v as usize))]
    pub robots: usize,
    /// Whether robots share one set of markings or each keeps its own.
    #[arg(long, value_enum, default_value_t = MarkingsArg::Shared, allow_hyphen_values = true)]
    pub markings: MarkingsArg,
    /// Neighbourhood: 4 (up, down, left, right) or 8 (with diagonals).
    #[arg(long, value_enum, default_value_t = ConnectivityArg::Four, allow_hyphen_values = true)]
    pub connectivity: ConnectivityArg,
    /// Start: "corner" (the first free cell from the top left), "random", or "X,Y".
    #[arg(long, default_value = grid::DEFAULT_START, allow_hyphen_values = true)]
    pub start: String,
    /// k of modified node counting: a cell's count rises with probability (k − x)/k.
    #[arg(long, default_value_t = ant_core::rules::DEFAULT_K, allow_hyphen_values = true, value_parser = whole(1, u32::MAX.into()).map(|v| v as u32))]
    pub k: u32,
    /// Number of successive coverages to time.
    #[arg(long, default_value_t = grid::DEFAULT_COVERAGES, allow_hyphen_values = true, value_parser = whole(1, grid::MAX_COVERAGES as u64).map(|v| v as usize))]
    pub coverages: usize,
    /// Step cap per trial (rounds of all robots); trials that hit it are reported as not
    /// completing the remaining coverages.
    #[arg(long, default_value_t = grid::DEFAULT_MAX_STEPS, allow_hyphen_values = true, value_parser = whole(1, u64::MAX))]
    pub max_steps: u64,
    /// Index of the first trial: the run is trials FIRST .. FIRST + --trials of --seed, so
    /// blocks of one run on several machines are that run's own trials.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true, value_parser = whole(0, u64::MAX))]
    pub first_trial: u64,
    #[command(flatten)]
    pub trials: TrialArgs,
    #[command(flatten)]
    pub log: GridLogArgs,
}

/// Logging flags of `antcov grid`.
#[derive(Debug, Args, Clone)]
pub struct GridLogArgs {
    /// Write the first trial as an MCAP log that opens in Foxglove (cells with their
    /// markings and coverage, robots, covered fraction, events; round r at r seconds),
    /// checked with `antcov replay --verify`. An existing file is never overwritten
    /// without --force. Ctrl-C or SIGTERM while it is written finishes the log and exits.
    #[arg(long = "log", value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Topics to log, comma-separated: cells, robots, fraction, events (default: all; the
    /// event data is always logged).
    #[arg(long, value_delimiter = ',', requires = "log")]
    pub log_topics: Vec<String>,
    /// Rates in rounds: `cells=ROUNDS` (the cell grid, default 10), `robots=ROUNDS`
    /// (robots and covered fraction, default 1); repeatable.
    #[arg(
        long,
        value_name = "KEY=ROUNDS",
        requires = "log",
        allow_hyphen_values = true
    )]
    pub log_rate: Vec<String>,
    /// Overwrite the --log file if it exists.
    #[arg(long, requires = "log")]
    pub force: bool,
}

/// `--connectivity`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ConnectivityArg {
    /// Up, down, left, right.
    #[value(name = "4")]
    Four,
    /// With the diagonals.
    #[value(name = "8")]
    Eight,
}

/// `--markings`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum MarkingsArg {
    /// One set of markings that every robot reads and writes.
    Shared,
    /// Every robot reads and writes only its own markings.
    Private,
}

/// A parser of whole numbers in `lo..=hi` whose errors give the range, also for negative
/// and non-numeric values (clap's own says only "invalid digit found in string").
fn whole(lo: u64, hi: u64) -> impl Fn(&str) -> Result<u64, String> + Clone + Send + Sync {
    move |s: &str| {
        let range = if hi == u64::MAX {
            format!("a whole number ≥ {lo}")
        } else {
            format!("a whole number in {lo}..={hi}")
        };
        match s.trim().parse::<i128>() {
            Ok(v) if v >= i128::from(lo) && v <= i128::from(hi) => Ok(v as u64),
            Ok(v) => Err(format!("{v} is out of range: expected {range}")),
            Err(_) => Err(format!("expected {range}")),
        }
    }
}

use ant_sim::runs::MAX_THREADS;

/// `--size WIDTHxHEIGHT`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridSize(pub [usize; 2]);

impl std::fmt::Display for GridSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.0[0], self.0[1])
    }
}

impl std::str::FromStr for GridSize {
    type Err = String;

    fn from_str(size: &str) -> Result<Self, String> {
        let max = ant_core::grid::MAX_SIDE;
        let bad =
            || format!("{size:?}: expected WIDTHxHEIGHT with each side in 1..={max}, e.g. 15x15");
        let (w, h) = size.split_once(['x', 'X']).ok_or_else(bad)?;
        match (w.trim().parse::<usize>(), h.trim().parse::<usize>()) {
            (Ok(w), Ok(h)) if (1..=max).contains(&w) && (1..=max).contains(&h) => Ok(Self([w, h])),
            _ => Err(bad()),
        }
    }
}

/// `--threads`: 0 (one per core) to [`MAX_THREADS`]; each thread reserves its stack, and
/// past the cores more threads only cost memory.
fn threads(s: &str) -> Result<usize, String> {
    let n: usize = s
        .parse()
        .map_err(|_| format!("expected a whole number from 0 (one per core) to {MAX_THREADS}"))?;
    if n > MAX_THREADS {
        return Err(format!(
            "{n} is out of range: expected 0 (one per core) to {MAX_THREADS}"
        ));
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_well_formed() {
        Cli::command().debug_assert();
    }
}
