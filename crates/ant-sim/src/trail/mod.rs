//! Trails on the terrain: the ink raster, the pen that lays trails, the proximeters that
//! sense them, and the cleaning areas that remove them — everything of paper sections IV,
//! VI-B and VIII that is not rigid-body physics. This module knows nothing about rapier:
//! the physics fills a [`RobotPose`] from each rigid body every step and calls
//! [`TrailRig::step`]; the controller's 5 Hz tick calls [`TrailRig::read`]. Work follows
//! distance driven, not the physics rate ([`rig`]).
//!
//! - [`raster`]: [`TrailRaster`], darkness in 5 mm cells, saturation, erasure,
//!   evaporation, queries for recording.
//! - [`pen`]: [`Pen`], ink deposit along the swept stroke; ink level, pressure, unevenness,
//!   the faint pen.
//! - [`proximeter`]: [`ProximeterBank`], two arrays of four sensors with max-hold.
//! - [`dropper`]: [`Dropper`], the simulated Pebbles' drops of sections VII–VIII: round
//!   markings at a frequency, adding graded density that saturates.
//! - [`sensor_field`]: [`SensorField`], the simulated Pebbles' 2-D trail sensor below the
//!   body: markings per front, rear, left and right partition.
//! - [`cleaning`]: [`Cleaner`], trail removal under areas of the body.
//! - [`pose`]: [`RobotPose`] and the robot frame.
//! - [`rig`]: [`TrailRig`], one robot's pen and proximeters (or dropper and sensor
//!   field) and cleaner stepped together.
//!
//! Two trail models, one [`TrailModel`] per trial: the physical Pebbles' pen and
//! proximeters ([`TrailKind::Pen`], the default, sections IV–VI) and the simulated
//! Pebbles' drops and sensor field ([`TrailKind::Drops`], sections VII–VIII). Both mark
//! the same raster, so cleaning, evaporation, faults that erase trails and the recorded
//! views work on either.
//! - [`view`]: [`TrailView`], a downsampled view updated only where the raster was
//!   written since.
//! - `occupancy` (internal): which small blocks of the raster hold ink, so sensors and
//!   cleaning areas over white floor read nothing.
//! - `written` (internal): where the raster was last written, tile by tile, for the view.
//!
//! Coordinates are world metres in `f32` (rapier2d's precision: 2 µm at 25 m), time is
//! `f64` seconds. Per step, in this order: `raster.set_time(t)` once, then for each robot
//! in a fixed order: cleaning, pen, proximeters ([`TrailRig::step`]).
//!
//! ```
//! use ant_core::rng::{self, Purpose};
//! use ant_sim::trail::{Bounds, RobotPose, TrailParams, TrailRaster, TrailRig};
//!
//! let params = TrailParams::default();
//! params.validate_for_body(0.41, 0.30).unwrap();
//! let mut raster = TrailRaster::from_params(Bounds::new([0.0, 0.0], [2.0, 2.5]), &params).unwrap();
//! let mut rig = TrailRig::new(&params, rng::stream(7, Purpose::Ink));
//! let dt = 1.0 / 60.0;
//! for i in 0..120 {
//!     raster.set_time(f64::from(i) * f64::from(dt));
//!     rig.step(&mut raster, RobotPose::new(0.5 + i as f32 * 0.25 * dt, 1.0, 0.0), dt);
//! }
//! assert!(raster.intensity(1.0, 1.0) > 0.25); // the line behind the pen
//! assert_eq!(rig.read(&raster), (0, 0)); // …which the robot does not sense itself
//! ```

pub mod cleaning;
pub mod dropper;
pub mod error;
mod occupancy;
pub mod pen;
pub mod pose;
pub mod proximeter;
pub mod raster;
pub mod rig;
mod scan;
pub mod sensor_field;
mod table;
pub mod view;
mod written;

pub use cleaning::{Cleaner, CleaningArea, CleaningParams};
pub use dropper::{DropParams, Dropper};
pub use error::TrailError;
pub use pen::{Pen, PenParams};
pub use pose::RobotPose;
pub use proximeter::{
    DEFAULT_MISS, ProximeterBank, ProximeterParams, READ_RATE_HZ, SAMPLE_RATE_HZ,
};
pub use raster::{Bounds, DownsampledView, TrailRaster, WorldRect};
pub use rig::{FLUSH_DISTANCE_M, TrailRig};
pub use sensor_field::{SensorField, SensorFieldParams};
pub use view::TrailView;

use error::check_range;
use serde::{Deserialize, Serialize};

/// Size of the paper's erased sheets, `[width, length]`: "three sheets of paper of size
/// 15 by 20 centimeters" (section VI-B-3).
pub const PAPER_SHEET_SIZE_M: [f32; 2] = [0.15, 0.20];

/// Number of sheets the paper lays over covered terrain (section VI-B-3).
pub const PAPER_SHEET_COUNT: usize = 3;

/// The body footprint `[length, width]` the default placements of pen, proximeters and
/// cleaning areas are designed for: Pebbles III, 0.41 m long (the journal version) and
/// 0.30 m wide. The physics owns the real footprint and validates against it
/// ([`TrailParams::validate_for_body`]).
pub const REFERENCE_BODY_M: [f32; 2] = [0.41, 0.30];

/// Which trail hardware the robots carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrailKind {
    /// The physical Pebbles (sections IV–VI): a pen draws a line, two arrays of binary
    /// proximeters sense it. The default, so every world that does not say keeps its
    /// results.
    #[default]
    Pen,
    /// The simulated Pebbles of sections VII–VIII: drops of a glowing substance at a
    /// frequency ([`DropParams`]) and a 2-D sensor field below the body
    /// ([`SensorFieldParams`]).
    Drops,
}

impl TrailKind {
    /// Whether this is the pen (the default, left out when written).
    pub fn is_pen(&self) -> bool {
        *self == TrailKind::Pen
    }

    /// The raster cell this model runs on unless `cell_size_m` is set: 5 mm for the pen
    /// ([`raster::DEFAULT_CELL_SIZE_M`]), 1 cm for drops
    /// ([`raster::DEFAULT_DROP_CELL_SIZE_M`]).
    pub fn default_cell_size_m(self) -> f32 {
        match self {
            TrailKind::Pen => raster::DEFAULT_CELL_SIZE_M,
            TrailKind::Drops => raster::DEFAULT_DROP_CELL_SIZE_M,
        }
    }
}

/// The trail hardware the robots carry, with its parameters: one model or the other,
/// never both, so a pen setting cannot reach a drops run (or the reverse).
#[derive(Debug, Clone, PartialEq)]
pub enum TrailModel {
    /// The physical Pebbles (sections IV–VI): a pen draws a line, two arrays of binary
    /// proximeters sense it.
    Pen {
        /// The pen.
        pen: PenParams,
        /// The trail sensors.
        proximeters: ProximeterParams,
    },
    /// The simulated Pebbles of sections VII–VIII: drops of a glowing substance at a
    /// frequency and a 2-D sensor field below the body.
    Drops {
        /// The dropper.
        drops: DropParams,
        /// The 2-D trail-sensor field.
        sensor_field: SensorFieldParams,
    },
}

impl TrailModel {
    /// The pen and proximeters with their defaults.
    pub fn pen() -> Self {
        TrailModel::Pen {
            pen: PenParams::default(),
            proximeters: ProximeterParams::default(),
        }
    }

    /// The dropper and sensor field with their defaults.
    pub fn drops() -> Self {
        TrailModel::Drops {
            drops: DropParams::default(),
            sensor_field: SensorFieldParams::default(),
        }
    }

    /// Which model this is.
    pub fn kind(&self) -> TrailKind {
        match self {
            TrailModel::Pen { .. } => TrailKind::Pen,
            TrailModel::Drops { .. } => TrailKind::Drops,
        }
    }
}

impl Default for TrailModel {
    fn default() -> Self {
        TrailModel::pen()
    }
}

/// All trail parameters of a trial: a world file's trail table.
///
/// Written and read as the flat table of a world file (`kind`, then the shared fields,
/// then the tables of the pen, proximeters, cleaning, drops and sensor field). Under `kind = "drops"` the pen's and
/// proximeters' tables are written with their defaults, which configure nothing, so that
/// a scenario reads the same as before the model was a sum type; on reading, a table of
/// the model that does not run is refused unless it holds only defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "table::TrailTable", into = "table::TrailTable")]
pub struct TrailParams {
    /// The trail model and its hardware's parameters: the pen (default) or drops
    /// ([`TrailModel`]). Cleaning, evaporation and the raster serve both.
    pub model: TrailModel,
    /// Whether the robots carry trail hardware at all. Default `true`. With `false`
    /// nothing is drawn, sensed or cleaned (the raster stays as faults and the API leave
    /// it, and the proximeters read nothing): a robot that knows no trails, and a
    /// measure of what a run costs without them (`antcov sim WORLD --set
    /// trail.enabled=false`). The no-trail baseline does not need it: its lifted pen
    /// leaves the floor white, so its runs come out the same either way (tested), only
    /// faster.
    pub enabled: bool,
    /// Edge of a raster cell, metres. Default: the model's
    /// ([`TrailKind::default_cell_size_m`]: 0.005 for the pen, [`raster`] explains why;
    /// 0.01 for drops).
    pub cell_size_m: f32,
    /// Half-life of trail darkness, seconds; omit for trails that last. Default: omitted —
    /// ink on paper does not fade, and the paper argues against evaporation because its
    /// rate must be tuned to each terrain (section VIII).
    pub evaporation_half_life_s: Option<f64>,
    /// Cleaning.
    pub cleaning: CleaningParams,
}

/// The smallest `cell_size_m` a trail model accepts, metres.
pub const MIN_CELL_SIZE_M: f64 = 0.001;

/// The largest `cell_size_m` a trail model accepts, metres.
pub const MAX_CELL_SIZE_M: f64 = 0.05;

impl TrailParams {
    /// Checks every range that does not depend on the robot's body.
    pub fn validate(&self) -> Result<(), TrailError> {
        check_range(
            "cell_size_m",
            error::wide(self.cell_size_m),
            MIN_CELL_SIZE_M,
            MAX_CELL_SIZE_M,
            "metres",
        )?;
        raster::check_half_life(self.evaporation_half_life_s)?;
        // The hardware in the order a world file lists it: pen, proximeters, cleaning,
        // drops, sensor field.
        match &self.model {
            TrailModel::Pen { pen, proximeters } => {
                pen.validate(self.cell_size_m)?;
                proximeters.validate(self.cell_size_m)?;
                self.cleaning.validate()
            }
            TrailModel::Drops {
                drops,
                sensor_field,
            } => {
                self.cleaning.validate()?;
                drops.validate(self.cell_size_m)?;
                sensor_field.validate(self.cell_size_m)
            }
        }
    }

    /// [`Self::validate`], and that pen, proximeters and cleaning areas all lie on a body
    /// `length_m` × `width_m` centred on the robot frame's origin. A world loader calls
    /// this with the robot's footprint.
    pub fn validate_for_body(&self, length_m: f32, width_m: f32) -> Result<(), TrailError> {
        self.validate()?;
        match &self.model {
            TrailModel::Pen { pen, proximeters } => {
                let [x, y] = pen.position_m;
                error::check_point_on_body("pen.position_m[0]", x, length_m)?;
                error::check_point_on_body("pen.position_m[1]", y, width_m)?;
                proximeters.validate_for_body(length_m, width_m)?;
                self.cleaning.validate_for_body(length_m, width_m)
            }
            TrailModel::Drops {
                drops,
                sensor_field,
            } => {
                self.cleaning.validate_for_body(length_m, width_m)?;
                drops.validate_for_body(length_m, width_m)?;
                sensor_field.validate_for_body(length_m, width_m)
            }
        }
    }

    /// Which model runs.
    pub fn kind(&self) -> TrailKind {
        self.model.kind()
    }

    /// Runs `model` on the cell its kind defaults to
    /// ([`TrailKind::default_cell_size_m`]), keeping the other fields, as a world file
    /// that sets only `kind` does.
    pub fn switch_to(&mut self, model: TrailModel) {
        self.cell_size_m = model.kind().default_cell_size_m();
        self.model = model;
    }

    /// The pen's parameters, when the pen runs.
    pub fn pen(&self) -> Option<&PenParams> {
        match &self.model {
            TrailModel::Pen { pen, .. } => Some(pen),
            TrailModel::Drops { .. } => None,
        }
    }

    /// [`Self::pen`], to change.
    pub fn pen_mut(&mut self) -> Option<&mut PenParams> {
        match &mut self.model {
            TrailModel::Pen { pen, .. } => Some(pen),
            TrailModel::Drops { .. } => None,
        }
    }

    /// The proximeters' parameters, when the pen runs.
    pub fn proximeters(&self) -> Option<&ProximeterParams> {
        match &self.model {
            TrailModel::Pen { proximeters, .. } => Some(proximeters),
            TrailModel::Drops { .. } => None,
        }
    }

    /// [`Self::proximeters`], to change.
    pub fn proximeters_mut(&mut self) -> Option<&mut ProximeterParams> {
        match &mut self.model {
            TrailModel::Pen { proximeters, .. } => Some(proximeters),
            TrailModel::Drops { .. } => None,
        }
    }

    /// The dropper's parameters, when drops run.
    pub fn drops(&self) -> Option<&DropParams> {
        match &self.model {
            TrailModel::Drops { drops, .. } => Some(drops),
            TrailModel::Pen { .. } => None,
        }
    }

    /// The sensor field's parameters, when drops run.
    pub fn sensor_field(&self) -> Option<&SensorFieldParams> {
        match &self.model {
            TrailModel::Drops { sensor_field, .. } => Some(sensor_field),
            TrailModel::Pen { .. } => None,
        }
    }
}

impl Default for TrailParams {
    fn default() -> Self {
        let model = TrailModel::default();
        TrailParams {
            cell_size_m: model.kind().default_cell_size_m(),
            model,
            enabled: true,
            evaporation_half_life_s: None,
            cleaning: CleaningParams::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_on_the_reference_body() {
        let p = TrailParams::default();
        let [l, w] = REFERENCE_BODY_M;
        assert!(p.validate_for_body(l, w).is_ok());
        assert_eq!(p.cell_size_m, 0.005);
        assert_eq!(p.kind(), TrailKind::Pen);
        assert_eq!(p.proximeters().unwrap().miss, DEFAULT_MISS);
        assert_eq!(DEFAULT_MISS, 0.05);
        // The paper's numbers (section IV, VI-B-3, VIII).
        assert_eq!((SAMPLE_RATE_HZ, READ_RATE_HZ), (2000.0, 5.0));
        assert_eq!(proximeter::PROXIMETERS_PER_ARRAY, 4);
        assert_eq!(proximeter::ARRAY_SIZE_M, [0.04, 0.01]);
        assert_eq!((PAPER_SHEET_SIZE_M, PAPER_SHEET_COUNT), ([0.15, 0.20], 3));
        assert_eq!(p.cleaning.areas.len(), cleaning::PAPER_CLEANING_AREAS);
        // A saturated cell always reads as trail.
        assert!(p.proximeters().unwrap().threshold < 1.0);
        // The real robot samples far finer than a cell, so sweeping is its limit.
        assert!(0.25 / SAMPLE_RATE_HZ < f64::from(p.cell_size_m) / 10.0);
    }

    #[test]
    fn params_round_trip_through_toml_and_fill_defaults() {
        let p = TrailParams::default();
        let text = toml::to_string(&p).unwrap();
        let back: TrailParams = toml::from_str(&text).unwrap();
        assert_eq!(back, p);
        let partial: TrailParams = toml::from_str(
            "evaporation_half_life_s = 600.0\n[pen]\nwidth_m = 0.006\n[cleaning]\nenabled = true\n",
        )
        .unwrap();
        assert_eq!(partial.pen().unwrap().width_m, 0.006);
        assert_eq!(partial.pen().unwrap().deposit, PenParams::default().deposit);
        assert_eq!(partial.evaporation_half_life_s, Some(600.0));
        assert!(partial.cleaning.enabled && partial.cleaning.areas.len() == 2);
        let areas: TrailParams =
            toml::from_str("[cleaning]\nareas = [{ x_m = [0.1, 0.16], y_m = [-0.02, 0.02] }]\n")
                .unwrap();
        assert_eq!(areas.cleaning.areas.len(), 1);
        assert!(areas.enabled);
        let off: TrailParams = toml::from_str("enabled = false\n").unwrap();
        assert!(!off.enabled && off.validate_for_body(0.41, 0.30).is_ok());
    }

    #[test]
    fn the_kind_defaults_to_the_pen_and_is_written_only_for_drops() {
        let p = TrailParams::default();
        assert_eq!(p.kind(), TrailKind::Pen);
        let text = toml::to_string(&p).unwrap();
        assert!(
            !text.contains("kind") && !text.contains("drops") && !text.contains("sensor_field")
        );
        let d: TrailParams = toml::from_str(
            "kind = \"drops\"\n[drops]\nfrequency_hz = 10.0\n[sensor_field]\nsize_m = [0.2, 0.1]\n",
        )
        .unwrap();
        assert_eq!(d.kind(), TrailKind::Drops);
        assert!(d.pen().is_none() && d.proximeters().is_none());
        let drops = d.drops().unwrap();
        assert_eq!(drops.frequency_hz, 10.0);
        assert_eq!(drops.diameter_m, dropper::DEFAULT_DIAMETER_M);
        assert_eq!(d.sensor_field().unwrap().size_m, [0.2, 0.1]);
        assert!(d.validate_for_body(0.41, 0.30).is_ok());
        let back: TrailParams = toml::from_str(&toml::to_string(&d).unwrap()).unwrap();
        assert_eq!(back, d);
        let e = toml::from_str::<TrailParams>("kind = \"ink\"\n").unwrap_err();
        assert!(
            e.to_string().contains("pen") && e.to_string().contains("drops"),
            "{e}"
        );
        // Each model has its own default cell, and a cell that is set is kept.
        assert_eq!(d.cell_size_m, 0.01);
        let set: TrailParams = toml::from_str("kind = \"drops\"\ncell_size_m = 0.005\n").unwrap();
        assert_eq!(set.cell_size_m, 0.005);
        let mut switched = TrailParams::default();
        switched.switch_to(TrailModel::drops());
        assert_eq!(
            (switched.kind(), switched.cell_size_m),
            (TrailKind::Drops, 0.01)
        );
        switched.switch_to(TrailModel::pen());
        assert_eq!(switched, TrailParams::default());
    }

    #[test]
    fn a_table_of_the_model_that_does_not_run_is_refused_unless_it_holds_only_defaults() {
        // Written drops scenarios carry the pen's and proximeters' defaults: read back.
        let d = TrailParams {
            model: TrailModel::drops(),
            ..TrailParams::default()
        };
        let text = toml::to_string(&d).unwrap();
        assert!(
            text.contains("[pen]") && text.contains("[proximeters]"),
            "{text}"
        );
        assert_eq!(toml::from_str::<TrailParams>(&text).unwrap(), d);
        for (text, key) in [
            ("kind = \"drops\"\n[pen]\nwidth_m = 0.006\n", "trail.pen"),
            (
                "kind = \"drops\"\n[proximeters]\nmiss = 0.1\n",
                "trail.proximeters",
            ),
            ("[drops]\nfrequency_hz = 10.0\n", "trail.drops"),
            (
                "kind = \"pen\"\n[sensor_field]\nsize_m = [0.2, 0.1]\n",
                "trail.sensor_field",
            ),
        ] {
            let e = toml::from_str::<TrailParams>(text).unwrap_err().to_string();
            assert!(e.contains(&format!("{key} configures the")), "{text}: {e}");
        }
        // Only the running model's hardware is checked: a cell too coarse for the pen's
        // width is fine where no pen draws.
        let coarse = TrailParams {
            cell_size_m: 0.01,
            ..d
        };
        assert!(coarse.validate().is_ok());
    }

    #[test]
    fn unknown_fields_are_rejected() {
        for text in [
            "colour = 1\n",
            "[pen]\nwidht_m = 0.008\n",
            "[cleaning]\nareas = [{ x_m = [0.0, 0.1], y_m = [0.0, 0.1], z_m = 1 }]\n",
        ] {
            let e = toml::from_str::<TrailParams>(text).unwrap_err();
            assert!(e.to_string().contains("unknown field"), "{e}");
        }
    }

    #[test]
    fn invalid_params_name_the_field_and_the_range() {
        let body = |p: &TrailParams| p.validate_for_body(0.41, 0.30).unwrap_err();
        let mut p = TrailParams::default();
        p.cleaning.areas[0].x_m = [0.17, 0.25];
        let e = body(&p);
        assert_eq!(e.field(), Some("cleaning.areas[0].x_m"));
        assert!(
            e.to_string().contains("outside the robot body")
                && e.to_string().contains("[-0.205, 0.205]"),
            "{e}"
        );

        let mut p = TrailParams::default();
        p.pen_mut().unwrap().position_m = [0.3, 0.0];
        assert_eq!(
            body(&p).to_string(),
            "pen.position_m[0] = 0.3 lies outside the robot body: expected within [-0.205, 0.205]"
        );

        let p = TrailParams {
            cell_size_m: 0.2,
            ..TrailParams::default()
        };
        assert_eq!(
            p.validate().unwrap_err().to_string(),
            "cell_size_m = 0.2 is out of range: expected [0.001, 0.05] (metres)"
        );

        let p = TrailParams {
            evaporation_half_life_s: Some(0.0),
            ..TrailParams::default()
        };
        assert_eq!(
            p.validate().unwrap_err().field(),
            Some("evaporation_half_life_s")
        );

        // The pen must be at least a cell wide, whatever the cell size.
        let p = TrailParams {
            cell_size_m: 0.01,
            ..TrailParams::default()
        };
        let e = p.validate().unwrap_err();
        assert_eq!(e.field(), Some("pen.width_m"));
        assert!(e.to_string().contains("[0.01, 0.05]"), "{e}");
    }
}
