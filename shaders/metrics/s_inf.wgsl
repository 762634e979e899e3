// Metric `s_inf` (Rust twin: crates/core/src/metric/s_inf.rs).
fn metric_s_inf(pt: PointValues) -> f32 {
    return pt.s_inf;
}
