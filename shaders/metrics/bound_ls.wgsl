// Metric `bound_ls` (Rust twin: crates/core/src/metric/bound_ls.rs): k₁ + k₂‖τ‖∞.
fn metric_bound_ls(pt: PointValues) -> f32 {
    return pt.k1 + pt.k2 * pt.tau_inf;
}
