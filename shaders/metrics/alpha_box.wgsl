// Metric `alpha_box` (Rust twin: crates/core/src/metric/alpha_box.rs; the box terms of the facet loop).
fn metric_alpha_box(pt: PointValues) -> f32 {
    return pt.alpha_box;
}
