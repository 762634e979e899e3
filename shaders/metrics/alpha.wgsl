// Metric `alpha` (Rust twin: crates/core/src/metric/alpha.rs; the box terms of the facet loop).
fn metric_alpha(pt: PointValues) -> f32 {
    return pt.alpha;
}
