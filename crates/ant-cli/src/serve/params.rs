//! The run as Foxglove parameters: the simulation rate, the robots' speed factor and the
//! controller's parameters, readable and settable, and the world's fixed fields,
//! readable only. Setting one is turned into what the HTTP API would do: a change of
//! rate, or a `set_speed_factor` or `set_controller` command applied (and recorded)
//! like any other.

use std::collections::BTreeMap;

use ant_core::controller::PebblesParams;
use ant_sim::command::Command;
use ant_sim::schema::ControllerKind;
use ant_sim::sim::Simulation;
use foxglove::websocket::{Parameter, ParameterType, ParameterValue};
use serde_json::Value;

use super::pace::Rate;

/// The simulation rate: a number (times real time) or `"max"`.
pub const RATE: &str = "antcov/rate";
/// The robots' speed factor.
pub const SPEED_FACTOR: &str = "antcov/speed_factor";
/// The controller of every robot (`pebbles`, `no-trails`, `external`).
pub const CONTROLLER: &str = "antcov/controller";
/// Prefix of the controller's parameters (`antcov/controller/trail_weight`, ...).
pub const CONTROLLER_PREFIX: &str = "antcov/controller/";
/// Prefix of the world's fixed fields.
pub const WORLD_PREFIX: &str = "antcov/world/";

/// Controller fields that stay the run's whatever `set_controller` says (the IR layout,
/// the command-to-tracks mapping): shown, not settable.
const FIXED_CONTROLLER: [&str; 2] = ["layout", "drive"];

/// What a set of parameters turns into, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// A new simulation rate.
    Rate(Rate),
    /// A command to apply.
    Command(Command),
}

fn float(name: impl Into<String>, v: f64) -> Parameter {
    Parameter {
        name: name.into(),
        r#type: Some(ParameterType::Float64),
        value: Some(ParameterValue::Float64(v)),
    }
}

fn string(name: impl Into<String>, v: impl Into<String>) -> Parameter {
    Parameter {
        name: name.into(),
        r#type: None,
        value: Some(ParameterValue::String(v.into())),
    }
}

/// `value` as a parameter (numbers as floats, so that whole numbers keep their type).
fn from_json(name: String, value: &Value) -> Option<Parameter> {
    match value {
        Value::Number(n) => n.as_f64().map(|v| float(name, v)),
        Value::Bool(b) => Some(Parameter {
            name,
            r#type: None,
            value: Some(ParameterValue::Bool(*b)),
        }),
        Value::String(s) => Some(string(name, s.clone())),
        _ => None,
    }
}

/// The leaves of a JSON object as `prefix` + dotted path.
fn leaves(prefix: &str, value: &Value, out: &mut Vec<Parameter>) {
    match value {
        Value::Object(m) => {
            for (k, v) in m {
                let name = if prefix.ends_with('/') {
                    format!("{prefix}{k}")
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(&name, v, out);
            }
        }
        other => {
            if let Some(p) = from_json(prefix.to_owned(), other) {
                out.push(p);
            }
        }
    }
}

/// Every parameter of the run.
pub fn all(
    sim: &Simulation,
    rate: Rate,
    controller: ControllerKind,
    params: &PebblesParams,
) -> Vec<Parameter> {
    let mut out = vec![
        match rate {
            Rate::RealTime(v) => float(RATE, v),
            Rate::Max(_) => string(RATE, "max"),
        },
        float(SPEED_FACTOR, sim.speed_factor()),
        string(CONTROLLER, controller.name()),
    ];
    if let Ok(v) = serde_json::to_value(params) {
        leaves(CONTROLLER_PREFIX, &v, &mut out);
    }
    let spec = sim.world().spec();
    out.extend([
        string(format!("{WORLD_PREFIX}name"), spec.name.clone()),
        string(
            format!("{WORLD_PREFIX}seed"),
            sim.scenario().seed().to_string(),
        ),
        float(format!("{WORLD_PREFIX}dt"), spec.run.dt),
        float(
            format!("{WORLD_PREFIX}robots"),
            sim.robot_ids().count() as f64,
        ),
        float(format!("{WORLD_PREFIX}patch_size"), spec.coverage.patch),
    ]);
    out
}

/// The parameters named (all of them for none), an unknown name refused.
pub fn named(all: Vec<Parameter>, names: &[String]) -> Result<Vec<Parameter>, String> {
    if names.is_empty() {
        return Ok(all);
    }
    names
        .iter()
        .map(|n| {
            all.iter()
                .find(|p| p.name == *n)
                .cloned()
                .ok_or_else(|| unknown(n))
        })
        .collect()
}

fn unknown(name: &str) -> String {
    format!(
        "no parameter {name}: expected {RATE}, {SPEED_FACTOR}, {CONTROLLER}, \
         {CONTROLLER_PREFIX}FIELD or {WORLD_PREFIX}FIELD (read-only)"
    )
}

fn type_name(v: &ParameterValue) -> &'static str {
    match v {
        ParameterValue::Integer(_) | ParameterValue::Float64(_) => "a number",
        ParameterValue::Bool(_) => "a boolean",
        ParameterValue::String(_) => "a string",
        ParameterValue::Array(_) => "an array",
        ParameterValue::Dict(_) => "a dictionary",
    }
}

fn number(name: &str, v: &ParameterValue) -> Result<f64, String> {
    match v {
        ParameterValue::Float64(x) => Ok(*x),
        ParameterValue::Integer(i) => Ok(*i as f64),
        other => Err(format!(
            "{name}: expected a number, got {}",
            type_name(other)
        )),
    }
}

/// What setting `params` does, checked before anything changes: a wrong name or type,
/// a read-only field or a value out of range refuses the whole set. Controller fields set
/// together become one `set_controller` command.
pub fn plan(
    params: &[Parameter],
    controller: ControllerKind,
    current: &PebblesParams,
) -> Result<Vec<Change>, String> {
    let mut changes = Vec::new();
    let mut kind = None;
    let mut fields: BTreeMap<String, &ParameterValue> = BTreeMap::new();
    for p in params {
        let name = p.name.as_str();
        let Some(v) = &p.value else {
            return Err(format!("{name}: a parameter cannot be unset"));
        };
        match name {
            RATE => {
                let rate = match v {
                    ParameterValue::String(s) => Rate::parse(s),
                    other => Rate::RealTime(number(name, other)?).checked(),
                }
                .map_err(|e| format!("{name} {e}"))?;
                changes.push(Change::Rate(rate));
            }
            SPEED_FACTOR => changes.push(Change::Command(Command::SetSpeedFactor {
                factor: number(name, v)?,
            })),
            CONTROLLER => {
                let ParameterValue::String(s) = v else {
                    return Err(format!(
                        "{name}: expected a string (pebbles, no-trails or external), got {}",
                        type_name(v)
                    ));
                };
                let k: ControllerKind =
                    serde_json::from_value(Value::String(s.clone())).map_err(|_| {
                        format!("{name} = {s}: expected pebbles, no-trails or external")
                    })?;
                kind = Some(k);
            }
            _ if name.starts_with(WORLD_PREFIX) => {
                return Err(format!(
                    "{name} is read-only: the world's fields are fixed for the run (reset to \
                     change them)"
                ));
            }
            _ => match name.strip_prefix(CONTROLLER_PREFIX) {
                Some(field) => {
                    let top = field.split('.').next().unwrap_or_default();
                    if FIXED_CONTROLLER.contains(&top) {
                        return Err(format!(
                            "{name} is read-only: the IR layout and the command-to-tracks \
                             mapping stay the run's"
                        ));
                    }
                    fields.insert(field.to_owned(), v);
                }
                None => return Err(unknown(name)),
            },
        }
    }
    if kind.is_some() || !fields.is_empty() {
        let mut json = serde_json::to_value(current).map_err(|e| e.to_string())?;
        for (field, v) in &fields {
            let name = format!("{CONTROLLER_PREFIX}{field}");
            let mut slot = &mut json;
            for part in field.split('.') {
                slot = slot.get_mut(part).ok_or_else(|| unknown(&name))?;
            }
            *slot = match (&*slot, v) {
                (Value::Number(_), v) => serde_json::Number::from_f64(number(&name, v)?)
                    .map(Value::Number)
                    .ok_or_else(|| format!("{name}: expected a finite number"))?,
                (Value::Bool(_), ParameterValue::Bool(b)) => Value::Bool(*b),
                (Value::String(_), ParameterValue::String(s)) => Value::String(s.clone()),
                (Value::Bool(_), v) => {
                    return Err(format!("{name}: expected a boolean, got {}", type_name(v)));
                }
                (Value::String(_), v) => {
                    return Err(format!("{name}: expected a string, got {}", type_name(v)));
                }
                _ => return Err(unknown(&name)),
            };
        }
        let params: PebblesParams =
            serde_json::from_value(json).map_err(|e| format!("{CONTROLLER_PREFIX}: {e}"))?;
        ant_sim::command::check_controller(&params, "controller").map_err(|e| e.to_string())?;
        params
            .validate()
            .map_err(|e| format!("{CONTROLLER_PREFIX}: {e}"))?;
        changes.push(Change::Command(Command::SetController {
            robot: None,
            controller: kind.unwrap_or(controller),
            params: Some(Box::new(params)),
        }));
    }
    Ok(changes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(name: &str, value: ParameterValue) -> Parameter {
        Parameter {
            name: name.into(),
            r#type: None,
            value: Some(value),
        }
    }

    #[test]
    fn sets_are_checked_whole_before_anything_changes() {
        let current = PebblesParams::default();
        let k = ControllerKind::Pebbles;
        let ok = plan(
            &[
                p(RATE, ParameterValue::String("max".into())),
                p(SPEED_FACTOR, ParameterValue::Float64(0.5)),
                p(
                    "antcov/controller/trail_weight",
                    ParameterValue::Float64(0.25),
                ),
            ],
            k,
            &current,
        )
        .unwrap();
        assert_eq!(ok[0], Change::Rate(Rate::MAX));
        assert_eq!(
            ok[1],
            Change::Command(Command::SetSpeedFactor { factor: 0.5 })
        );
        let Change::Command(Command::SetController {
            params: Some(set), ..
        }) = &ok[2]
        else {
            panic!("{ok:?}")
        };
        assert_eq!(set.trail_weight, 0.25);
        assert_eq!(set.obstacle_weight, current.obstacle_weight);

        let wrong = plan(
            &[p(SPEED_FACTOR, ParameterValue::String("fast".into()))],
            k,
            &current,
        )
        .unwrap_err();
        assert!(wrong.contains("expected a number, got a string"), "{wrong}");
        let e = plan(&[p(RATE, ParameterValue::Float64(0.0))], k, &current).unwrap_err();
        assert!(e.contains("0.001 to 100000"), "{e}");
        let e = plan(
            &[p("antcov/world/dt", ParameterValue::Float64(0.1))],
            k,
            &current,
        )
        .unwrap_err();
        assert!(e.contains("read-only"), "{e}");
        let e = plan(
            &[p("antcov/controller/nope", ParameterValue::Float64(1.0))],
            k,
            &current,
        )
        .unwrap_err();
        assert!(e.contains("no parameter antcov/controller/nope"), "{e}");
        let e = plan(
            &[p(
                "antcov/controller/max_speed",
                ParameterValue::Float64(-1.0),
            )],
            k,
            &current,
        )
        .unwrap_err();
        assert!(e.contains("max_speed"), "{e}");
    }
}
