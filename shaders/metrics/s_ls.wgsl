// Metric `s_ls` (Rust twin: crates/core/src/metric/s_ls.rs).
fn metric_s_ls(pt: PointValues) -> f32 {
    return pt.s_ls;
}
