// Metric `margin` (Rust twin: crates/core/src/metric/margin.rs).
fn metric_margin(pt: PointValues) -> f32 {
    return (1.0 - pt.s_inf) * pt.fy_min * 0.5;
}
