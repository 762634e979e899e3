// Metric `ls_spread` (Rust twin: crates/core/src/metric/ls_spread.rs): half the spread of D t₂ − e.
fn metric_ls_spread(pt: PointValues) -> f32 {
    return 0.5 * (pt.ls_hi - pt.ls_lo);
}
