//! Values pinned to a committed reference: a JSON file under the tests' `data/` maps a
//! name to the number a run gave. A test compares what it measures with the reference
//! within a tolerance it states; the runs are seeded and bit-reproducible, so the
//! tolerance only has to absorb the rounding a report applies. When a change of the model
//! moves a value on purpose, regenerate the file and review its diff before committing:
//!
//! ```sh
//! ANTCOV_PIN_UPDATE=1 cargo test --release -p ant-sim --test integration sim_runs::
//! ```
//!
//! (Then every pinned value of the tests that run is written instead of compared.) The
//! CLI's tests include this file too, with their own reference.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;

/// Tests of one binary run in parallel threads: one read-modify-write of a reference at
/// a time.
static LOCK: Mutex<()> = Mutex::new(());

/// Whether this run writes the measured values into the references.
pub fn updating() -> bool {
    std::env::var_os("ANTCOV_PIN_UPDATE").is_some_and(|v| v == "1")
}

fn read(file: &Path) -> BTreeMap<String, f64> {
    match std::fs::read_to_string(file) {
        Ok(text) => serde_json::from_str(&text)
            .unwrap_or_else(|e| panic!("{}: not a reference: {e}", file.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => BTreeMap::new(),
        Err(e) => panic!("{}: {e}", file.display()),
    }
}

/// Asserts that `measured` lies within `tolerance` of the value `file` holds for `name`
/// (or, with `ANTCOV_PIN_UPDATE=1`, records it there).
pub fn pin(file: &Path, name: &str, measured: f64, tolerance: f64) {
    assert!(measured.is_finite(), "{name}: measured {measured}");
    let _guard = LOCK
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let mut values = read(file);
    if updating() {
        values.insert(name.to_string(), measured);
        let text = serde_json::to_string_pretty(&values).expect("a map of numbers") + "\n";
        let tmp = file.with_extension("json.tmp");
        std::fs::write(&tmp, text).expect("the reference is writable");
        std::fs::rename(&tmp, file).expect("the reference is replaced");
        return;
    }
    let Some(&expected) = values.get(name) else {
        panic!(
            "{}: no reference value for {name:?} (measured {measured}); \
             regenerate with ANTCOV_PIN_UPDATE=1",
            file.display()
        );
    };
    assert!(
        (measured - expected).abs() <= tolerance,
        "{name}: measured {measured}, the reference in {} holds {expected} (tolerance \
         {tolerance}); if the model changed on purpose, regenerate with ANTCOV_PIN_UPDATE=1",
        file.display()
    );
}
