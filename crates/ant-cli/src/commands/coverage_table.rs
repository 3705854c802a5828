//! The per-coverage table that `antcov grid` and `antcov sim` print.

use std::io::Write;

use ant_sim::monte_carlo::CoverageSummary;

/// Writes a header and one row per coverage index: n, mean, std, median, 95 % CI, and
/// how many trials did not complete it; "not measured" where none did.
pub fn write(out: &mut impl Write, rows: &[CoverageSummary]) -> std::io::Result<()> {
    writeln!(
        out,
        "{:>8} {:>6} {:>12} {:>12} {:>12} {:>27}",
        "coverage", "n", "mean", "std", "median", "95% CI"
    )?;
    for c in rows {
        let missing = if c.not_completed > 0 {
            format!("  ({} not completed)", c.not_completed)
        } else {
            String::new()
        };
        if c.n == 0 {
            // No trial completed this coverage: there is nothing to summarise.
            writeln!(
                out,
                "{:>8} {:>6} {:>12}{missing}",
                c.index, c.n, "not measured"
            )?;
            continue;
        }
        writeln!(
            out,
            "{:>8} {:>6} {:>12.1} {:>12.1} {:>12.1}   [{:>10.1}, {:>10.1}]{missing}",
            c.index, c.n, c.mean, c.std, c.median, c.ci95[0], c.ci95[1]
        )?;
    }
    Ok(())
}
