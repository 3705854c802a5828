//! Every criterion benchmark of antcov, one module per area; each module's own overview
//! says what it measures and how.

mod coverage_patches;
mod grid_rules;
mod monte_carlo;
mod physics_step;
mod trail_drops;
mod trail_raster;

criterion::criterion_main!(
    coverage_patches::benches,
    grid_rules::benches,
    monte_carlo::benches,
    physics_step::benches,
    trail_drops::benches,
    trail_raster::benches,
);
