//! [`McapLog`]: the recorder that writes a run's topics into an MCAP file, and the file
//! itself, written under a temporary name and renamed into place when it is finished.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ant_core::controller::CONTROL_HZ;
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Event, EventKind, Recorder, RobotId, Simulation, StopReason};
use anyhow::Context as _;
use foxglove::messages::{FrameTransforms, Grid, Log, SceneUpdate};
use foxglove::{
    Channel, Context, McapCompression, McapWriteOptions, McapWriterHandle, PartialMetadata,
    RawChannel, Schema,
};

use super::topics::{self, LogOptions, Topic};
use super::{META_END, META_RUN};

/// The channels of a log; `None` for a topic not logged.
struct Channels {
    scene: Option<Channel<SceneUpdate>>,
    tf: Option<Channel<FrameTransforms>>,
    trail: Option<Channel<Grid>>,
    coverage: Option<Channel<Grid>>,
    readings: Option<Arc<RawChannel>>,
    fraction: Option<Arc<RawChannel>>,
    log: Option<Channel<Log>>,
    events: Arc<RawChannel>,
}

/// Steps between messages of each periodic topic.
#[derive(Debug, Clone, Copy)]
struct Every {
    poses: u64,
    grids: u64,
    scene: u64,
    readings: u64,
    fraction: u64,
}

/// Logs a run into an MCAP file as it goes (see the module docs of [`super`]).
pub struct McapLog<W: Write + Seek + Send + 'static> {
    ctx: Arc<Context>,
    handle: Option<McapWriterHandle<W>>,
    ch: Channels,
    every: Every,
    started: bool,
    scene_due: bool,
    robots: Vec<RobotId>,
    gone: Vec<RobotId>,
    encode_error: Option<String>,
}

impl<W: Write + Seek + Send + 'static> std::fmt::Debug for McapLog<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLog")
            .field("started", &self.started)
            .finish_non_exhaustive()
    }
}

fn json_channel(
    ctx: &Arc<Context>,
    topic: &str,
    schema_name: &str,
    schema: &'static str,
) -> anyhow::Result<Arc<RawChannel>> {
    Ok(ctx
        .channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(schema_name, "jsonschema", schema.as_bytes()))
        .build_raw()?)
}

/// The writer options every log uses: zstd chunks compressed on the writing thread, so the
/// same messages give the same bytes.
pub fn write_options() -> McapWriteOptions {
    McapWriteOptions::new()
        .compression(Some(McapCompression::Zstd))
        .chunk_size(Some(1 << 20))
        .compression_threads(0)
        .profile("")
}

impl<W: Write + Seek + Send + 'static> McapLog<W> {
    /// A log of the run of `scenario` into `writer`, holding `options`' topics. Its
    /// [`Recorder::on_begin`] logs the start; call [`Self::finish`] after the last step.
    pub fn create(writer: W, scenario: &Scenario, options: &LogOptions) -> anyhow::Result<Self> {
        let ctx = Context::new();
        let handle = ctx
            .mcap_writer_with_options(write_options())
            .create(writer)?;
        let mut meta = BTreeMap::new();
        meta.insert("antcov".to_owned(), env!("CARGO_PKG_VERSION").to_owned());
        meta.insert("scenario".to_owned(), scenario.to_json()?);
        meta.insert("options".to_owned(), serde_json::to_string(options)?);
        handle.write_metadata(META_RUN, meta)?;
        let dt = scenario.world().spec().run.dt;
        let steps = |seconds: f64| ((seconds / dt).round() as u64).max(1);
        let has = |t| options.has(t);
        let ch = Channels {
            scene: has(Topic::Scene).then(|| ctx.channel_builder("/scene").build()),
            tf: has(Topic::Tf).then(|| ctx.channel_builder("/tf").build()),
            trail: has(Topic::Trail).then(|| ctx.channel_builder("/trail").build()),
            coverage: has(Topic::Coverage).then(|| ctx.channel_builder("/coverage").build()),
            readings: if has(Topic::Readings) {
                Some(json_channel(
                    &ctx,
                    Topic::Readings.name(),
                    "antcov.Readings",
                    topics::READINGS_SCHEMA,
                )?)
            } else {
                None
            },
            fraction: if has(Topic::Fraction) {
                Some(json_channel(
                    &ctx,
                    Topic::Fraction.name(),
                    "antcov.CoveredFraction",
                    topics::FRACTION_SCHEMA,
                )?)
            } else {
                None
            },
            log: has(Topic::Events).then(|| ctx.channel_builder("/events").build()),
            events: json_channel(&ctx, topics::EVENTS, "antcov.Event", topics::EVENT_SCHEMA)?,
        };
        Ok(Self {
            ctx,
            handle: Some(handle),
            ch,
            every: Every {
                poses: steps(1.0 / options.poses_hz),
                grids: steps(options.grid_every),
                scene: steps(options.scene_every),
                readings: steps(1.0 / CONTROL_HZ),
                fraction: steps(1.0),
            },
            started: false,
            scene_due: true,
            robots: Vec::new(),
            gone: Vec::new(),
            encode_error: None,
        })
    }

    /// Writes the end record (`reason`: why the run stopped, as [`end_reason`] spells it)
    /// and closes the file; the writer comes back.
    pub fn finish(mut self, sim: &Simulation, reason: &str) -> anyhow::Result<W> {
        if let Some(e) = self.encode_error.take() {
            anyhow::bail!("log: cannot encode a message: {e}");
        }
        let handle = self
            .handle
            .take()
            .ok_or_else(|| anyhow::anyhow!("log: already finished"))?;
        let mut meta = BTreeMap::new();
        meta.insert("steps".to_owned(), sim.steps().to_string());
        meta.insert("time".to_owned(), format!("{}", sim.time()));
        meta.insert("reason".to_owned(), reason.to_owned());
        handle.write_metadata(META_END, meta)?;
        let writer = handle.close()?;
        drop(self.ctx);
        Ok(writer)
    }

    fn json(&mut self, ch: &RawChannel, value: &impl serde::Serialize, time: f64) {
        match serde_json::to_vec(value) {
            Ok(bytes) => {
                ch.log_with_meta(&bytes, PartialMetadata::with_log_time(topics::nanos(time)));
            }
            Err(e) => {
                self.encode_error.get_or_insert(e.to_string());
            }
        }
    }

    fn event(&mut self, e: &Event) {
        let events = Arc::clone(&self.ch.events);
        self.json(&events, e, e.time);
        if let Some(log) = &self.ch.log {
            log.log_with_time(&topics::log_line(e), topics::nanos(e.time));
        }
        if let EventKind::RobotRemoved { robot } = e.kind {
            self.gone.push(robot);
            self.scene_due = true;
        }
        if let EventKind::RobotAdded { .. } = e.kind {
            self.scene_due = true;
        }
    }

    fn periodic(&mut self, sim: &Simulation, all: bool) {
        let s = sim.steps();
        let t = topics::nanos(sim.time());
        let due = |every: u64| all || s.is_multiple_of(every);
        if let Some(ch) = &self.ch.scene
            && (self.scene_due || due(self.every.scene))
        {
            ch.log_with_time(&topics::scene(sim, &self.gone), t);
            self.gone.clear();
            self.scene_due = false;
        }
        if let Some(ch) = &self.ch.tf
            && due(self.every.poses)
        {
            ch.log_with_time(&topics::transforms(sim), t);
        }
        if due(self.every.grids) {
            if let Some(ch) = &self.ch.trail {
                ch.log_with_time(&topics::trail_grid(sim), t);
            }
            if let Some(ch) = &self.ch.coverage {
                ch.log_with_time(&topics::coverage_grid(sim), t);
            }
        }
        if let Some(ch) = self.ch.readings.clone()
            && due(self.every.readings)
        {
            self.robots.clear();
            self.robots.extend(sim.robot_ids());
            for i in 0..self.robots.len() {
                if let Some(m) = topics::readings(sim, self.robots[i]) {
                    self.json(&ch, &m, sim.time());
                }
            }
        }
        if let Some(ch) = self.ch.fraction.clone()
            && due(self.every.fraction)
        {
            let m = topics::FractionMsg {
                time: sim.time(),
                fraction: sim.coverage().covered_fraction(),
                completed: sim.coverage().completed(),
            };
            self.json(&ch, &m, sim.time());
        }
    }
}

impl<W: Write + Seek + Send + 'static> Recorder for McapLog<W> {
    fn on_begin(&mut self, sim: &Simulation) {
        self.started = true;
        self.periodic(sim, true);
    }

    fn on_step(&mut self, sim: &Simulation) {
        if !self.started {
            // Started without `on_begin`: the state logged first is after one step.
            self.on_begin(sim);
            return;
        }
        self.periodic(sim, false);
    }

    fn on_event(&mut self, _sim: &Simulation, event: &Event) {
        self.event(event);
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
}

impl LogFile {
    /// Starts writing the log `path`; refuses an existing file unless `force`.
    pub fn create(path: &Path, force: bool) -> anyhow::Result<(Self, BufWriter<File>)> {
        if path.exists() && !force {
            return Err(crate::error::Usage(format!(
                "--log {}: the file exists: pass --force to overwrite it",
                path.display()
            ))
            .into());
        }
        let name = path
            .file_name()
            .ok_or_else(|| anyhow::anyhow!("--log {}: not a file name", path.display()))?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{}.tmp", std::process::id()));
        let tmp = path.with_file_name(tmp_name);
        let file = File::create(&tmp)
            .with_context(|| format!("--log {}: cannot create the file", path.display()))?;
        Ok((
            Self {
                path: path.to_owned(),
                tmp,
            },
            BufWriter::new(file),
        ))
    }

    /// Flushes `writer` to disk and renames the file into place.
    pub fn commit(self, writer: BufWriter<File>) -> anyhow::Result<PathBuf> {
        let file = writer
            .into_inner()
            .map_err(|e| anyhow::anyhow!("--log {}: {}", self.path.display(), e.error()))?;
        file.sync_all()
            .with_context(|| format!("--log {}: cannot write", self.path.display()))?;
        std::fs::rename(&self.tmp, &self.path)
            .with_context(|| format!("--log {}: cannot rename into place", self.path.display()))?;
        Ok(self.path)
    }
}
