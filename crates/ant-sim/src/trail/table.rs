//! The trail table as a world file and a scenario write it: flat, with `kind` naming the
//! model and a table per piece of hardware. [`TrailParams`] is read and written through
//! it, so the sum type changes nothing on disk.

use super::{
    CleaningParams, DropParams, PenParams, ProximeterParams, SensorFieldParams, TrailKind,
    TrailModel, TrailParams,
};
use serde::{Deserialize, Serialize};

/// The fields of a world file's `[trail]` table, in the order they are written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(super) struct TrailTable {
    #[serde(skip_serializing_if = "TrailKind::is_pen")]
    kind: TrailKind,
    enabled: bool,
    /// Left out: the model's default ([`TrailKind::default_cell_size_m`]).
    cell_size_m: Option<f32>,
    evaporation_half_life_s: Option<f64>,
    pen: PenParams,
    proximeters: ProximeterParams,
    cleaning: CleaningParams,
    #[serde(skip_serializing_if = "DropParams::is_default")]
    drops: DropParams,
    #[serde(skip_serializing_if = "SensorFieldParams::is_default")]
    sensor_field: SensorFieldParams,
}

impl Default for TrailTable {
    /// The defaults of [`TrailParams`], with the cell left to the model.
    fn default() -> Self {
        let mut table = TrailTable::from(TrailParams::default());
        table.cell_size_m = None;
        table
    }
}

impl From<TrailParams> for TrailTable {
    fn from(p: TrailParams) -> Self {
        let kind = p.model.kind();
        let (pen, proximeters, drops, sensor_field) = match p.model {
            TrailModel::Pen { pen, proximeters } => (
                pen,
                proximeters,
                DropParams::default(),
                SensorFieldParams::default(),
            ),
            TrailModel::Drops {
                drops,
                sensor_field,
            } => (
                PenParams::default(),
                ProximeterParams::default(),
                drops,
                sensor_field,
            ),
        };
        TrailTable {
            kind,
            enabled: p.enabled,
            cell_size_m: Some(p.cell_size_m),
            evaporation_half_life_s: p.evaporation_half_life_s,
            pen,
            proximeters,
            cleaning: p.cleaning,
            drops,
            sensor_field,
        }
    }
}

impl TryFrom<TrailTable> for TrailParams {
    type Error = String;

    /// Refuses a table of the model that does not run unless it holds only defaults (as
    /// a written drops scenario's pen and proximeters do).
    fn try_from(t: TrailTable) -> Result<Self, String> {
        let foreign = |tables: [(&str, bool); 2], model: &str, other: &str| {
            tables.iter().find(|(_, default)| !default).map(|(key, _)| {
                format!(
                    "trail.{key} configures the {other} trail model, but trail.kind = \
                     \"{model}\": expected no trail.{key} settings (set trail.kind = \
                     \"{other}\" to run that model)"
                )
            })
        };
        let model = match t.kind {
            TrailKind::Pen => {
                let tables = [
                    ("drops", t.drops.is_default()),
                    ("sensor_field", t.sensor_field.is_default()),
                ];
                if let Some(e) = foreign(tables, "pen", "drops") {
                    return Err(e);
                }
                TrailModel::Pen {
                    pen: t.pen,
                    proximeters: t.proximeters,
                }
            }
            TrailKind::Drops => {
                let tables = [
                    ("pen", t.pen == PenParams::default()),
                    ("proximeters", t.proximeters == ProximeterParams::default()),
                ];
                if let Some(e) = foreign(tables, "drops", "pen") {
                    return Err(e);
                }
                TrailModel::Drops {
                    drops: t.drops,
                    sensor_field: t.sensor_field,
                }
            }
        };
        Ok(TrailParams {
            model,
            enabled: t.enabled,
            cell_size_m: t.cell_size_m.unwrap_or(t.kind.default_cell_size_m()),
            evaporation_half_life_s: t.evaporation_half_life_s,
            cleaning: t.cleaning,
        })
    }
}
