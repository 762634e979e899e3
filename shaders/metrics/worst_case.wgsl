// Metric `worst_case` (Rust twin: crates/core/src/metric/worst_case.rs; the box terms of the facet loop).
fn metric_worst_case(pt: PointValues) -> f32 {
    return pt.worst;
}
