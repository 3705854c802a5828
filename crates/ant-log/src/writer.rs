//! [`McapLog`]: the recorder that writes a run's topics into an MCAP file, and the file
//! itself, written under a temporary name and renamed into place when it is finished.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use ant_sim::command::Command;
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Event, Recorder, Simulation, StopReason, recorded_commands};
use foxglove::{Context, McapCompression, McapWriteOptions, McapWriterHandle};
use serde::{Deserialize, Serialize};

use super::publisher::Publisher;
use super::topics::LogOptions;
use super::{META_END, META_RUN};
use crate::error::{LogError, Result};

/// Logs a run into an MCAP file as it goes (see the module docs of [`super`]): a
/// [`Publisher`] on a context whose one sink is the file.
pub struct McapLog<W: Write + Seek + Send + 'static> {
    ctx: Arc<Context>,
    handle: Option<McapWriterHandle<W>>,
    publisher: Publisher,
}

impl<W: Write + Seek + Send + 'static> std::fmt::Debug for McapLog<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLog")
            .field("publisher", &self.publisher)
            .finish_non_exhaustive()
    }
}

/// Where a log starts in its run, when not at the run's start (a server's rotated
/// recording): its first step, and the commands the run took before it, so a replay can
/// reach that step unseen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Start {
    /// The step the log's first messages are at.
    pub step: u64,
    /// The commands applied before that step, with their steps.
    pub commands: Vec<(u64, Command)>,
}

/// A writer that keeps the first error its inner writer gave: the MCAP writer says only
/// `attempted another write after a write method failed` for every write after one that
/// failed (a full disk while messages were being logged), and the SDK's sink does not
/// pass the first one on.
#[derive(Debug)]
pub struct FirstError<W> {
    inner: W,
    first: Arc<std::sync::Mutex<Option<std::io::Error>>>,
}

/// Where a [`FirstError`] keeps its error, for its owner to read.
#[derive(Debug, Clone)]
pub struct FirstErrorSlot(Arc<std::sync::Mutex<Option<std::io::Error>>>);

impl FirstErrorSlot {
    /// `e`, or the first write error if one was kept (the cause `e` hides).
    pub fn explain(&self, e: LogError) -> LogError {
        match self.0.lock().ok().and_then(|mut f| f.take()) {
            Some(io) => LogError::Foxglove(format!("cannot write: {io}")),
            None => e,
        }
    }
}

impl<W> FirstError<W> {
    /// `inner`, and where its first error will be.
    pub fn wrap(inner: W) -> (Self, FirstErrorSlot) {
        let first = Arc::new(std::sync::Mutex::new(None));
        let slot = FirstErrorSlot(Arc::clone(&first));
        (Self { inner, first }, slot)
    }

    /// The inner writer.
    pub fn into_inner(self) -> W {
        self.inner
    }

    fn keep<T>(&self, r: std::io::Result<T>) -> std::io::Result<T> {
        if let Err(e) = &r
            && let Ok(mut first) = self.first.lock()
            && first.is_none()
        {
            *first = Some(std::io::Error::new(e.kind(), e.to_string()));
        }
        r
    }
}

impl<W: Write> Write for FirstError<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.inner.write(buf);
        self.keep(r)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.inner.flush();
        self.keep(r)
    }
}

impl<W: Seek> Seek for FirstError<W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        let r = self.inner.seek(pos);
        self.keep(r)
    }
}

/// zstd level of the chunks: 1, zstd's fastest, since compressing the chunks is the
/// largest single part of what writing a log costs.
pub const ZSTD_LEVEL: u32 = 1;

/// The writer options every log uses: zstd chunks compressed on the writing thread, so the
/// same messages give the same bytes.
pub fn write_options() -> McapWriteOptions {
    McapWriteOptions::new()
        .compression(Some(McapCompression::Zstd))
        .compression_level(ZSTD_LEVEL)
        .chunk_size(Some(1 << 20))
        .compression_threads(0)
        .profile("")
}

/// Starts an MCAP file on `ctx`, in `writer`, with the record of what replays the run:
/// the antcov version, `scenario`, `options` and, for a log that starts in the middle of
/// its run, `start`.
pub fn start_file<W: Write + Seek + Send + 'static>(
    ctx: &Arc<Context>,
    writer: W,
    scenario: &Scenario,
    options: &LogOptions,
    start: Option<&Start>,
) -> Result<McapWriterHandle<W>> {
    let handle = ctx
        .mcap_writer_with_options(write_options())
        .create(writer)?;
    let mut meta = BTreeMap::new();
    meta.insert("antcov".to_owned(), env!("CARGO_PKG_VERSION").to_owned());
    meta.insert("scenario".to_owned(), scenario.to_json()?);
    meta.insert("options".to_owned(), serde_json::to_string(options)?);
    if let Some(start) = start {
        meta.insert("start".to_owned(), serde_json::to_string(start)?);
    }
    handle.write_metadata(META_RUN, meta)?;
    Ok(handle)
}

/// Writes the end record of a file (`reason`: why the run stopped, as [`end_reason`]
/// spells it, or why the file was closed) and closes it; the writer comes back.
pub fn finish_file<W: Write + Seek + Send + 'static>(
    handle: McapWriterHandle<W>,
    sim: &Simulation,
    reason: &str,
) -> Result<W> {
    let mut meta = BTreeMap::new();
    meta.insert("steps".to_owned(), sim.steps().to_string());
    meta.insert("time".to_owned(), format!("{}", sim.time()));
    meta.insert("reason".to_owned(), reason.to_owned());
    handle.write_metadata(META_END, meta)?;
    Ok(handle.close()?)
}

impl<W: Write + Seek + Send + 'static> McapLog<W> {
    /// A log of the run of `scenario` into `writer`, holding `options`' topics. Its
    /// [`Recorder::on_begin`] logs the start; call [`Self::finish`] after the last step.
    pub fn create(writer: W, scenario: &Scenario, options: &LogOptions) -> Result<Self> {
        Self::create_at(writer, scenario, options, None)
    }

    /// As [`Self::create`], for a log that starts at `start` in its run when given.
    pub fn create_at(
        writer: W,
        scenario: &Scenario,
        options: &LogOptions,
        start: Option<&Start>,
    ) -> Result<Self> {
        let ctx = Context::new();
        let handle = start_file(&ctx, writer, scenario, options, start)?;
        let publisher = Publisher::new(&ctx, scenario.world().spec().run.dt, options)?;
        Ok(Self {
            ctx,
            handle: Some(handle),
            publisher,
        })
    }

    /// Wall time spent logging so far: what logging adds to the run's own time.
    pub fn spent(&self) -> Duration {
        self.publisher.spent()
    }

    /// Writes the end record (`reason`: why the run stopped, as [`end_reason`] spells it)
    /// and closes the file; the writer comes back.
    pub fn finish(mut self, sim: &Simulation, reason: &str) -> Result<W> {
        if let Some(e) = self.publisher.take_encode_error() {
            return Err(LogError::Format(format!(
                "log: cannot encode a message: {e}"
            )));
        }
        let handle = self
            .handle
            .take()
            .ok_or_else(|| LogError::Invalid("log: already finished".into()))?;
        let writer = finish_file(handle, sim, reason)?;
        drop(self.ctx);
        Ok(writer)
    }
}

impl<W: Write + Seek + Send + 'static> Recorder for McapLog<W> {
    fn on_begin(&mut self, sim: &Simulation) {
        self.publisher.on_begin(sim);
    }

    fn on_step(&mut self, sim: &Simulation) {
        self.publisher.on_step(sim);
    }

    fn on_event(&mut self, sim: &Simulation, event: &Event) {
        self.publisher.on_event(sim, event);
    }
}

/// Why a run stopped, as its log's end record says it.
pub fn end_reason(reason: StopReason) -> String {
    serde_json::to_value(reason)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_else(|| format!("{reason:?}"))
}

/// A log file being written: a temporary file beside its final name, renamed into place
/// by [`LogFile::commit`], so no truncated log is ever left under the name asked for.
#[derive(Debug)]
pub struct LogFile {
    path: PathBuf,
    tmp: PathBuf,
    done: bool,
}

/// A log dropped before [`LogFile::commit`] renamed it (a write failed, a full disk)
/// leaves no temporary file behind.
impl Drop for LogFile {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl LogFile {
    /// Starts writing the log `path`; refuses an existing file unless `force`.
    pub fn create(path: &Path, force: bool) -> Result<(Self, BufWriter<File>)> {
        if path.exists() && !force {
            return Err(LogError::Invalid(format!(
                "{}: the file exists: pass --force to overwrite it",
                path.display()
            )));
        }
        let name = path
            .file_name()
            .ok_or_else(|| LogError::Invalid(format!("{}: not a file name", path.display())))?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{}.tmp", std::process::id()));
        let tmp = path.with_file_name(tmp_name);
        let file =
            File::create(&tmp).map_err(|e| LogError::file(path, "cannot create the file", e))?;
        Ok((
            Self {
                path: path.to_owned(),
                tmp,
                done: false,
            },
            BufWriter::new(file),
        ))
    }

    /// The name the file gets when finished.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes `writer` to disk and renames the file into place.
    pub fn commit(mut self, writer: BufWriter<File>) -> Result<PathBuf> {
        let file = writer
            .into_inner()
            .map_err(|e| LogError::file(&self.path, "cannot write", e.into_error()))?;
        file.sync_all()
            .map_err(|e| LogError::file(&self.path, "cannot write", e))?;
        std::fs::rename(&self.tmp, &self.path)
            .map_err(|e| LogError::file(&self.path, "cannot rename into place", e))?;
        self.done = true;
        Ok(self.path.clone())
    }
}

/// A run logged into a file: a [`McapLog`] on a [`LogFile`], so the file appears under
/// its name only once finished. The recorder of a run stepped from Python, and of a
/// Monte Carlo run's first trial.
#[derive(Debug)]
pub struct FileLog {
    file: LogFile,
    log: McapLog<BufWriter<File>>,
}

impl FileLog {
    /// Starts the log `path` of the run of `scenario` (refusing an existing file unless
    /// `force`), holding `options`' topics. Show it the start with
    /// [`Recorder::on_begin`].
    pub fn create(
        path: &Path,
        force: bool,
        scenario: &Scenario,
        options: &LogOptions,
    ) -> Result<Self> {
        let (file, writer) = LogFile::create(path, force)?;
        let log = McapLog::create(writer, scenario, options)?;
        Ok(Self { file, log })
    }

    /// The name the file gets when finished.
    pub fn path(&self) -> &Path {
        self.file.path()
    }

    /// Writes the log `path` of `sim`'s run so far (refusing an existing file unless
    /// `force`), for a run stepped without a recorder, such as one env of a vector env:
    /// the run is rebuilt from its scenario and the commands its events recorded, and
    /// the log is the rebuilt run's. The rebuilt run must end as `sim` is (its step,
    /// events and poses), or nothing is written.
    pub fn rebuild(
        path: &Path,
        force: bool,
        sim: &Simulation,
        options: &LogOptions,
    ) -> Result<PathBuf> {
        if sim.events_dropped() > 0 {
            return Err(LogError::Invalid(format!(
                "log: the run dropped {} of its oldest events, so its commands cannot be \
                 replayed into a log",
                sim.events_dropped()
            )));
        }
        let scenario = sim.scenario();
        let commands = recorded_commands(sim.events());
        let mut log = Self::create(path, force, scenario, options)?;
        let mut rebuilt = Simulation::replay(scenario, &commands, sim.steps(), &mut log)?;
        let same = rebuilt.steps() == sim.steps()
            && rebuilt.events() == sim.events()
            && rebuilt.poses().eq(sim.poses());
        if !same {
            return Err(LogError::Invalid(format!(
                "log: the run rebuilt from its scenario and commands differs from the run at \
                 step {} (a change made outside its commands?)",
                sim.steps()
            )));
        }
        log.finish(&mut rebuilt, "written")
    }

    /// Shows the log the events since the last step (commands applied after it), writes
    /// the end record (`reason`, as [`end_reason`] spells a stop) and renames the file
    /// into place.
    pub fn finish(mut self, sim: &mut Simulation, reason: &str) -> Result<PathBuf> {
        sim.show_events(&mut self.log);
        let writer = self.log.finish(sim, reason)?;
        self.file.commit(writer)
    }
}

impl Recorder for FileLog {
    fn on_begin(&mut self, sim: &Simulation) {
        self.log.on_begin(sim);
    }

    fn on_step(&mut self, sim: &Simulation) {
        self.log.on_step(sim);
    }

    fn on_event(&mut self, sim: &Simulation, event: &Event) {
        self.log.on_event(sim, event);
    }
}
