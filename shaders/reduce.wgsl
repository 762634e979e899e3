// Per-run aggregates of one metric over a chunk, in f32: one workgroup per
// run of consecutive points that share a reduction cell (the trailing
// internal axes are all reduced), so only the aggregates are read back.
//
// Mirrors engine::Agg::push_slice: points, numeric (status OK), feasible
// (by the metric's rule), sum, min, max. Points the saturation kernel handed
// to the host (STATUS_CPU) are left out here; the host adds them as partials.

// The constants (limits MAX_*, WG, status, metric and rule codes, the record
// head T_*, FLAG_HOST, BIG, the f32 tolerances) are not declared here: the
// host puts engine::gpu::encode::wgsl_prelude before this file, generated
// from the Rust values (WGSL_CONSTANTS).
// The feasibility rules RULE_* are encode::rule_code of study::FeasibleRule.

struct RunHeader {
    chunk_len: u32,
    run_len: u32,
    first_len: u32,     // length of run 0 (the chunk may start inside a run)
    nruns: u32,
    slot: u32,          // metric slot in `values`
    rule: u32,          // 0: v < 1, 1: v > 0, 2: v ≥ 1, 3: never
    groups_x: u32,
    _pad: u32,
}

struct RunAgg {
    points: u32,
    numeric: u32,
    feasible: u32,
    _pad: u32,
    sum: f32,
    min_v: f32,
    max_v: f32,
    _pad2: f32,
}

@group(0) @binding(0) var<uniform> rh: RunHeader;
@group(0) @binding(1) var<storage, read> values: array<f32>;
@group(0) @binding(2) var<storage, read> status: array<u32>;
@group(0) @binding(3) var<storage, read_write> aggs: array<RunAgg>;

var<workgroup> w_points: array<u32, 64>;
var<workgroup> w_numeric: array<u32, 64>;
var<workgroup> w_feasible: array<u32, 64>;
var<workgroup> w_sum: array<f32, 64>;
var<workgroup> w_min: array<f32, 64>;
var<workgroup> w_max: array<f32, 64>;

// Rust twin: study::FeasibleRule::test.
fn feasible(v: f32) -> bool {
    switch rh.rule {
        case RULE_BELOW_ONE: { return v < 1.0; }
        case RULE_POSITIVE: { return v > 0.0; }
        case RULE_AT_LEAST_ONE: { return v >= 1.0; }
        default: { return false; }
    }
}

// Rust twin: engine::Agg::push_slice per run, engine::line::reduce_values.
@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let run = wid.y * rh.groups_x + wid.x;
    // uniform control flow: every invocation of a workgroup takes the same branch
    if (run >= rh.nruns) {
        return;
    }
    var lo = 0u;
    var hi = rh.first_len;
    if (run > 0u) {
        lo = rh.first_len + (run - 1u) * rh.run_len;
        hi = lo + rh.run_len;
    }
    hi = min(hi, rh.chunk_len);
    var points = 0u;
    var numeric = 0u;
    var feas = 0u;
    var sum = 0.0;
    var mn = 3.0e38;
    var mx = -3.0e38;
    for (var i = lo + lid; i < hi; i += WG) {
        let st = status[i];
        if (st == STATUS_CPU) {
            continue;
        }
        points += 1u;
        if (st == STATUS_OK) {
            let v = values[rh.slot * rh.chunk_len + i];
            numeric += 1u;
            if (feasible(v)) { feas += 1u; }
            sum += v;
            mn = min(mn, v);
            mx = max(mx, v);
        }
    }
    w_points[lid] = points;
    w_numeric[lid] = numeric;
    w_feasible[lid] = feas;
    w_sum[lid] = sum;
    w_min[lid] = mn;
    w_max[lid] = mx;
    workgroupBarrier();
    for (var stride = WG / 2u; stride > 0u; stride /= 2u) {
        if (lid < stride) {
            w_points[lid] += w_points[lid + stride];
            w_numeric[lid] += w_numeric[lid + stride];
            w_feasible[lid] += w_feasible[lid + stride];
            w_sum[lid] += w_sum[lid + stride];
            w_min[lid] = min(w_min[lid], w_min[lid + stride]);
            w_max[lid] = max(w_max[lid], w_max[lid + stride]);
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        var a: RunAgg;
        a.points = w_points[0];
        a.numeric = w_numeric[0];
        a.feasible = w_feasible[0];
        a._pad = 0u;
        a.sum = w_sum[0];
        a.min_v = w_min[0];
        a.max_v = w_max[0];
        a._pad2 = 0.0;
        aggs[run] = a;
    }
}
