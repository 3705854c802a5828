//! `--set key=value`: one field of a world file changed from the command line (or from
//! Python), so a bundled world — and with it every experiment — can be run with other
//! parameters without copying its file.
//!
//! A setting is applied to the file's TOML before the world is validated, so it passes
//! the same checks and the same defaults as the field written into the file would (a
//! resized body, for example, still gets the default ranger layout moved onto it).

use std::fmt;
use std::str::FromStr;

/// One `key=value` setting: a dotted path of table keys (`robot.ir.max_range`) and a TOML
/// value (`0.3`, `true`, `"private"`, `[0.1, 0.2]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The dotted key path, as in the world file's tables.
    pub key: String,
    /// The value, as TOML.
    pub value: toml::Value,
}

impl FromStr for Setting {
    type Err = String;

    /// Parses `key=value`; the value is TOML, and a bare word that is not TOML is taken as
    /// a string (`run.trails=private`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        // One setting is one line: a newline would let the TOML parsed below hold more
        // keys than the one named (the rest were dropped); on one line TOML allows one.
        if s.chars().any(char::is_control) {
            return Err(format!(
                "{s:?}: a setting is one key=value on one line (no newline or other control \
                 character); pass --set once per key"
            ));
        }
        let (key, raw) = s
            .split_once('=')
            .ok_or_else(|| format!("{s:?}: expected key=value, e.g. robot.track_slip=0.1"))?;
        let key = key.trim();
        let valid_part = |p: &str| {
            !p.is_empty()
                && p.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        };
        if !key.split('.').all(valid_part) {
            return Err(format!(
                "{s:?}: the key must be table keys joined by dots, e.g. robot.ir.max_range"
            ));
        }
        let raw = raw.trim();
        let value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
            Ok(mut t) => t.remove("v"),
            Err(_) => None,
        };
        let value = match value {
            Some(v) => v,
            None if !raw.is_empty() && valid_part(raw) => toml::Value::String(raw.to_owned()),
            None => {
                return Err(format!(
                    "{s:?}: the value must be TOML: a number, true or false, a quoted string \
                     or an array"
                ));
            }
        };
        Ok(Self {
            key: key.to_owned(),
            value,
        })
    }
}

impl fmt::Display for Setting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.value {
            // As a user would write it (`1e-9`, not `0.000000001`).
            toml::Value::Float(v) => write!(f, "{}={}", self.key, crate::field::short(*v)),
            v => write!(f, "{}={v}", self.key),
        }
    }
}

/// A setting reads and writes as its `key=value` text, as `--set` takes it.
impl serde::Serialize for Setting {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for Setting {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

impl Setting {
    /// Writes the value into `table`, creating the tables on its path that the file left
    /// out; `Err` names the key when a step of the path is not a table.
    pub(crate) fn apply(&self, table: &mut toml::Table) -> Result<(), String> {
        let mut parts: Vec<&str> = self.key.split('.').collect();
        let Some(last) = parts.pop() else {
            return Err(format!("{self}: empty key"));
        };
        let mut at = table;
        let mut walked = String::new();
        for part in parts {
            if !walked.is_empty() {
                walked.push('.');
            }
            walked.push_str(part);
            let next = at
                .entry(part)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            at = next.as_table_mut().ok_or_else(|| {
                format!("{self}: {walked} is not a table in the world file, so it has no fields")
            })?;
        }
        at.insert(last.to_owned(), self.value.clone());
        Ok(())
    }
}

/// The settings as the command line wrote them, comma-separated.
pub fn describe(settings: &[Setting]) -> String {
    settings
        .iter()
        .map(Setting::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(s: &str) -> Setting {
        s.parse().unwrap()
    }

    #[test]
    fn one_setting_is_one_key_on_one_line() {
        for bad in [
            "robot.mass=3\nrobot.width=0.2",
            "robot.mass=3\r",
            "robot.mass=3\u{7}",
        ] {
            let e = bad.parse::<Setting>().unwrap_err();
            assert!(e.contains("one line"), "{e}");
        }
        assert_eq!(set("run.dt=1e-9").to_string(), "run.dt=1e-9");
        assert_eq!(set("run.dt=0.05").to_string(), "run.dt=0.05");
    }

    #[test]
    fn values_are_toml_and_bare_words_are_strings() {
        assert_eq!(set("robot.track_slip=0.1").value, toml::Value::Float(0.1));
        assert_eq!(set("run.seed = 7").value, toml::Value::Integer(7));
        assert_eq!(
            set("trail.cleaning.enabled=true").value,
            toml::Value::Boolean(true)
        );
        assert_eq!(
            set("run.trails=private").value,
            toml::Value::String("private".into())
        );
        assert_eq!(
            set("run.trails=\"private\"").value,
            toml::Value::String("private".into())
        );
        assert_eq!(
            set("robot.track_slip=0.1").to_string(),
            "robot.track_slip=0.1"
        );
    }

    #[test]
    fn malformed_settings_say_what_is_expected() {
        for (bad, says) in [
            ("robot.track_slip", "expected key=value"),
            ("robot..slip=1", "table keys joined by dots"),
            ("=1", "table keys joined by dots"),
            ("robot.track_slip=", "the value must be TOML"),
            ("robot.track_slip=1 2", "the value must be TOML"),
        ] {
            let e = bad.parse::<Setting>().unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn applies_into_nested_tables_creating_missing_ones() {
        let mut t: toml::Table = toml::from_str("[robot]\nmass = 2.0\n").unwrap();
        set("robot.ir.max_range=0.3").apply(&mut t).unwrap();
        set("robot.mass=4.0").apply(&mut t).unwrap();
        assert_eq!(t["robot"]["ir"]["max_range"].as_float(), Some(0.3));
        assert_eq!(t["robot"]["mass"].as_float(), Some(4.0));
        let e = set("robot.mass.x=1").apply(&mut t).unwrap_err();
        assert!(e.contains("robot.mass is not a table"), "{e}");
    }
}
