//! The server's continuous recording: MCAP files in a directory, one after another, each
//! replayable on its own. A new file starts when the current one reaches its size limit
//! or has covered its span of simulated time; it records where in the run it starts and
//! the commands taken before, so `antcov replay --verify` can rebuild it.
//!
//! Those commands are kept on disk, not in memory (a run may take commands for good): each
//! applied command is appended to an unnamed temporary file in the recording's directory
//! (gone with the process, however it ends) and read back when the next file starts.

use std::fs::File;
use std::io::{BufReader, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use ant_sim::command::Command;
use ant_sim::scenario::Scenario;
use ant_sim::sim::Simulation;
use anyhow::Context as _;
use foxglove::{Context, McapWriterHandle};

use super::state::RecordingStatus;
use crate::error::Usage;
use ant_log::LogOptions;
use ant_log::writer::{LogFile, Start, finish_file, start_file};

/// A writer that counts the bytes through it, where its owner can read them.
#[derive(Debug)]
pub struct Counting<W> {
    inner: W,
    bytes: Arc<AtomicU64>,
}

impl<W: Write> Write for Counting<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.bytes.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl<W: Write + Seek> Seek for Counting<W> {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

type Writer = Counting<BufWriter<File>>;

/// The file being written.
struct Open {
    file: LogFile,
    handle: McapWriterHandle<Writer>,
    bytes: Arc<AtomicU64>,
    started: f64,
}

/// The recording of a served run (see the module docs).
pub struct Recording {
    dir: PathBuf,
    stem: String,
    next: u32,
    open: Option<Open>,
    finished: Vec<PathBuf>,
    max_bytes: u64,
    every: Option<f64>,
    scenario: Scenario,
    options: LogOptions,
    force: bool,
    spill: Spill,
}

/// Every command the run has taken, as JSON `[step, command]` values one after another
/// in an unnamed temporary file.
struct Spill {
    file: BufWriter<File>,
    /// The first write that failed: reported when the commands are next needed.
    failed: Option<std::io::Error>,
}

impl Spill {
    fn new(dir: &Path) -> std::io::Result<Self> {
        Ok(Self {
            file: BufWriter::new(tempfile::tempfile_in(dir)?),
            failed: None,
        })
    }

    fn push(&mut self, step: u64, command: &Command) {
        if self.failed.is_some() {
            return;
        }
        let written = serde_json::to_writer(&mut self.file, &(step, command))
            .map_err(std::io::Error::from)
            .and_then(|()| self.file.write_all(b"\n"));
        if let Err(e) = written {
            self.failed = Some(e);
        }
    }

    /// Every command so far, in order; the file is left at its end for the next ones.
    fn read_all(&mut self) -> std::io::Result<Vec<(u64, Command)>> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        self.file.flush()?;
        let file = self.file.get_mut();
        file.seek(SeekFrom::Start(0))?;
        let commands = serde_json::Deserializer::from_reader(BufReader::new(&*file))
            .into_iter::<(u64, Command)>()
            .collect::<Result<Vec<_>, _>>()
            .map_err(std::io::Error::from);
        file.seek(SeekFrom::End(0))?;
        commands
    }
}

/// The name a recording's files start with: the world's and the seed.
pub fn stem(scenario: &Scenario) -> String {
    format!("{}-seed{}", scenario.world().spec().name, scenario.seed())
}

impl std::fmt::Debug for Recording {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recording")
            .field("dir", &self.dir)
            .field("next", &self.next)
            .finish_non_exhaustive()
    }
}

impl Recording {
    /// A recording into `dir` (created if missing) of files named `STEM-NNN.mcap`, each up
    /// to `max_bytes` and `every` simulated seconds. Refuses, before anything runs, a
    /// directory that cannot be written and (unless `force`) one holding files of an
    /// earlier recording with the same stem.
    pub fn new(
        dir: &Path,
        stem: &str,
        max_bytes: u64,
        every: Option<f64>,
        scenario: &Scenario,
        options: &LogOptions,
        force: bool,
    ) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--record {}: cannot create the directory", dir.display()))?;
        if !force {
            let earlier = std::fs::read_dir(dir)
                .with_context(|| format!("--record {}: cannot read the directory", dir.display()))?
                .filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .find(|n| n.starts_with(&format!("{stem}-")) && n.ends_with(".mcap"));
            if let Some(name) = earlier {
                return Err(Usage(format!(
                    "--record {}: {name} is from an earlier recording of this world and seed: \
                     pass --force to overwrite, or record elsewhere",
                    dir.display()
                ))
                .into());
            }
        }
        if let Some(e) = every
            && !(e.is_finite() && e > 0.0)
        {
            return Err(Usage(format!(
                "--rotate-every {e} is out of range: expected a positive number of seconds"
            ))
            .into());
        }
        let spill = Spill::new(dir).with_context(|| {
            format!(
                "--record {}: cannot make a temporary file for the run's commands",
                dir.display()
            )
        })?;
        Ok(Self {
            dir: dir.to_owned(),
            stem: stem.to_owned(),
            next: 0,
            open: None,
            finished: Vec::new(),
            max_bytes,
            every,
            scenario: scenario.clone(),
            options: options.clone(),
            force,
            spill,
        })
    }

    /// Refuses a reset to `scenario` whose first file would overwrite one (unless
    /// `--force`): the numbering goes on across resets, the stem follows the seed.
    pub fn check_next(&self, scenario: &Scenario) -> anyhow::Result<()> {
        let path = self
            .dir
            .join(format!("{}-{:03}.mcap", stem(scenario), self.next));
        if !self.force && path.exists() {
            return Err(Usage(format!(
                "--record {}: {} exists: the reset's recording would overwrite it (pass                  --force, or record elsewhere)",
                self.dir.display(),
                path.display()
            ))
            .into());
        }
        Ok(())
    }

    /// Goes on with a new run (a reset): the next file is the new run's, from its start,
    /// named after its world and seed; the commands of the old run are forgotten.
    /// Call [`Self::finish`] first.
    pub fn restart(&mut self, scenario: &Scenario, options: &LogOptions) -> anyhow::Result<()> {
        self.spill = Spill::new(&self.dir).with_context(|| {
            format!(
                "--record {}: cannot make a temporary file for the run's commands",
                self.dir.display()
            )
        })?;
        self.stem = stem(scenario);
        self.scenario = scenario.clone();
        self.options = options.clone();
        Ok(())
    }

    fn path(&self, index: u32) -> PathBuf {
        self.dir.join(format!("{}-{index:03}.mcap", self.stem))
    }

    /// Keeps `command`, applied at `step`, for the files started after it. A failed write
    /// is reported by the next [`Self::start`].
    pub fn push_command(&mut self, step: u64, command: &Command) {
        self.spill.push(step, command);
    }

    /// Starts the next file on `ctx` at `sim`'s step, with the commands taken so far.
    /// The caller publishes the full state next, so the file opens with it.
    pub fn start(&mut self, ctx: &Arc<Context>, sim: &Simulation) -> anyhow::Result<()> {
        let path = self.path(self.next);
        crate::output_file::refuse_special_log("--record", &path)?;
        let start = if sim.steps() > 0 {
            let commands = self.spill.read_all().with_context(|| {
                format!(
                    "--record {}: cannot read back the run's commands from their temporary file",
                    self.dir.display()
                )
            })?;
            Some(Start {
                step: sim.steps(),
                commands,
            })
        } else {
            None
        };
        let (file, writer) = LogFile::create(&path, self.force).context("--record")?;
        let bytes = Arc::new(AtomicU64::new(0));
        let writer = Counting {
            inner: writer,
            bytes: Arc::clone(&bytes),
        };
        let handle = start_file(ctx, writer, &self.scenario, &self.options, start.as_ref())
            .with_context(|| format!("--record {}", path.display()))?;
        self.next += 1;
        self.open = Some(Open {
            file,
            handle,
            bytes,
            started: sim.time(),
        });
        Ok(())
    }

    /// Whether the current file is full: at its size limit or its span of time.
    pub fn is_due(&self, sim: &Simulation) -> bool {
        self.open.is_some() && (self.bytes() >= self.max_bytes || self.steps_to_rotation(sim) == 0)
    }

    /// Steps until the current file has covered its span of simulated time (`u64::MAX`
    /// without one), so the file ends on that step.
    pub fn steps_to_rotation(&self, sim: &Simulation) -> u64 {
        match (&self.open, self.every) {
            (Some(o), Some(every)) => {
                let end = ((o.started + every) / sim.dt()).round() as u64;
                end.saturating_sub(sim.steps())
            }
            _ => u64::MAX,
        }
    }

    /// Finishes the current file (`reason`: why, for its end record) and renames it into
    /// place; its final name comes back.
    pub fn finish(&mut self, sim: &Simulation, reason: &str) -> anyhow::Result<Option<PathBuf>> {
        let Some(open) = self.open.take() else {
            return Ok(None);
        };
        let name = open.file.path().display().to_string();
        let writer =
            finish_file(open.handle, sim, reason).with_context(|| format!("--record {name}"))?;
        let path = open.file.commit(writer.inner).context("--record")?;
        self.finished.push(path.clone());
        Ok(Some(path))
    }

    /// Bytes written to the current file so far (buffered ones included).
    pub fn bytes(&self) -> u64 {
        self.open
            .as_ref()
            .map_or(0, |o| o.bytes.load(Ordering::Relaxed))
    }

    /// Files finished so far.
    pub fn finished(&self) -> &[PathBuf] {
        &self.finished
    }

    /// What `GET /status` shows.
    pub fn status(&self) -> Option<RecordingStatus> {
        Some(RecordingStatus {
            file: self.open.as_ref()?.file.path().display().to_string(),
            bytes: self.bytes(),
            finished: self
                .finished
                .iter()
                .map(|p| p.display().to_string())
                .collect(),
        })
    }
}
