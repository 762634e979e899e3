// Metric `ratio` (Rust twin: crates/core/src/metric/ratio.rs); BIG stands for +∞.
fn metric_ratio(pt: PointValues) -> f32 {
    if (pt.s_inf == 0.0) {
        if (pt.s_ls == 0.0) { return 1.0; }
        return BIG;
    }
    return pt.s_ls / pt.s_inf;
}
