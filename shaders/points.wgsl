// Pass 2 of the GPU engine: one invocation per grid point reads its
// geometry's record of the table pass 1 wrote (geometry.wgsl on the device,
// engine::gpu::table::cpu_records on the host) and evaluates the point's
// torque: every quantity is affine in the torque axes' values v_a, so a
// facet costs one multiply-add per torque axis and a max (MATH.md §4.4).
// The record layout is crates/gpu/src/table.rs.
//
// Mirrors the f64 reference in Rust:
//   decode (r0 + local → geometry, torque digits) ↔ engine::Odometer
//   the facet loop   ↔ saturation::Prepared::s_inf_line, worst_case, alpha
//   the ls loop      ↔ saturation::Prepared::s_ls_line
//   write_metric     ↔ encode::metric_code / `slot_of`
//   metric_NAME      ↔ the metric's eval_line in crates/core/src/metric/NAME.rs
//
// A geometry flagged FLAG_HOST hands its points to the host (STATUS_CPU).

// The constants (limits MAX_*, WG, status, metric and rule codes, the record
// head T_*, FLAG_HOST, BIG, the f32 tolerances) are not declared here: the
// host puts engine::gpu::encode::wgsl_prelude before this file, generated
// from the Rust values (WGSL_CONSTANTS).
// The metric codes M_NAME (a metric's position in the registry) are the bit
// positions of PointHeader.metrics, also the output order; NEED_LS, NEED_BOX
// and NEED_TAU are the masks of the codes whose twins read the least-squares
// loop, the box terms and ‖τ‖∞. f32 has no infinity literal in WGSL; the host maps values
// ≥ BIG to +∞ (read in GpuBackend::eval_chunk_into).

// Rust twin: table::TableLayout.
struct Layout {
    stride: u32,
    nt: u32,
    n: u32,
    m_max: u32,
    ls_at: u32,
    facet_at: u32,
    facet_row: u32,
    boxed: u32,
}

struct PointHeader {
    chunk_len: u32,
    groups_x: u32,          // workgroups along x of the 2-D dispatch
    metrics: u32,           // bit mask of metric codes to write
    nmetrics: u32,
    r0: u32,                // first point's offset in its geometry (start mod T)
    t_count: u32,           // points per geometry, T
    by_geometry: u32,       // 1: dispatch row y is geometry y (see `main`)
    _pad0: u32,
    tdims: array<vec4<u32>, 2>,   // torque axes' lengths, internal order
    toff: array<vec4<u32>, 2>,    // offset of each torque axis' values in `data`
    lay: Layout,
}

@group(0) @binding(0) var<uniform> hdr: PointHeader;
@group(0) @binding(1) var<storage, read> table: array<f32>;
@group(0) @binding(2) var<storage, read> data: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(4) var<storage, read_write> status: array<u32>;
@group(0) @binding(5) var<storage, read_write> cpu_list: array<atomic<u32>>;

// Hands the point to the host (f64): listed in cpu_list, values not written.
// Rust twin: the loop over `cpu_points` in GpuBackend::eval_chunk_into
// (engine::line::eval_values).
fn to_cpu(local: u32) {
    status[local] = STATUS_CPU;
    let at = atomicAdd(&cpu_list[0], 1u);
    atomicStore(&cpu_list[at + 1u], local);
}

// What the metrics' WGSL twins (shaders/metrics/NAME.wgsl, `metric_NAME`)
// read of one point: the facet loop's S∞ and box terms, the least-squares
// loop's S₂ and extremes of D t₂ − e, ‖τ‖∞, and the record's head numbers.
// The host appends the twins and `write_metrics` (generated from the
// registry: one `write_metric(M_NAME, …)` per metric) to this file.
// Rust twin: metric::Line (the numbers a metric's eval_line reads).
struct PointValues {
    s_inf: f32,
    s_ls: f32,
    ls_lo: f32,
    ls_hi: f32,
    worst: f32,
    alpha: f32,
    alpha_box: f32,
    tau_inf: f32,
    fy_min: f32,
    k1: f32,
    k2: f32,
}

// Rust twins: encode::metric_code (the codes) and encode's `slot_of` (the slot).
fn write_metric(code: u32, local: u32, v: f32) {
    if ((hdr.metrics & (1u << code)) == 0u) {
        return;
    }
    // output slot = number of enabled codes below `code`
    let below = countOneBits(hdr.metrics & ((1u << code) - 1u));
    out[below * hdr.chunk_len + local] = v;
}

// Point `p` of the dispatch, point `rt0` of geometry `gl` (counted from the
// dispatch's first). Rust twin: engine::line::for_each_line with its per-line
// metric loop.
fn eval_point(p: u32, gl: u32, rt0: u32) {
    var rt = rt0;
    let nt = hdr.lay.nt;
    // the torque axes' values, the last axis fastest
    var v: array<f32, 8>;
    for (var kk = 0u; kk < nt; kk++) {
        let k = nt - 1u - kk;
        let d = hdr.tdims[k / 4u][k % 4u];
        v[k] = data[hdr.toff[k / 4u][k % 4u] + rt % d];
        rt = rt / d;
    }
    let rec = gl * hdr.lay.stride;
    if (table[rec + T_FLAG] != 0.0) {
        to_cpu(p);
        return;
    }
    status[p] = STATUS_OK;
    let metrics = hdr.metrics;
    let want_box = (metrics & NEED_BOX) != 0u;
    // S∞ = max_F |A + Σ v_a D_a|, and the box metrics from the same rows
    let nf = u32(table[rec + T_NF]);
    var s_inf = 0.0;
    var worst = 0.0;
    var alpha = BIG;
    var alpha_box = BIG;
    var zero_saturates = false;
    var box_saturates = false;
    let frow = hdr.lay.facet_row;
    var row = rec + hdr.lay.facet_at;
    for (var f = 0u; f < nf; f++) {
        var x = table[row];
        for (var a = 0u; a < nt; a++) {
            x += v[a] * table[row + 1u + a];
        }
        s_inf = max(s_inf, abs(x));
        if (want_box) {
            let c = table[row + 1u + nt];
            let o = table[row + 2u + nt];
            let w = table[row + 3u + nt];
            // c̃ᵀ(τ + c_box) − o and its spread |c̃|ᵀh over the box
            let mid_o = x + c;
            worst = max(worst, abs(mid_o) + w);
            // α*: facet bounds on the scale of the whole box (Prepared::alpha)
            if (abs(o) >= 1.0) {
                zero_saturates = true;
            } else {
                let mid = mid_o + o;
                let wp = mid + w;
                let wm = mid - w;
                if (wp > 0.0) { alpha = min(alpha, (1.0 + o) / wp); }
                if (wm < 0.0) { alpha = min(alpha, (1.0 - o) / -wm); }
            }
            // α*_box: the box grows around the point's torque (Prepared::alpha_box)
            let room = 1.0 - abs(mid_o);
            if (room <= 0.0) {
                box_saturates = true;
            } else if (w > 0.0) {
                alpha_box = min(alpha_box, room / w);
            }
        }
        row += frow;
    }
    if (zero_saturates) { alpha = 0.0; }
    if (box_saturates) { alpha_box = 0.0; }
    // S₂ = max_i |a_i + Σ v_a b_ia|, and the extremes of a_i + Σ v_a b_ia (D t₂ − e)
    var s_ls = 0.0;
    var ls_lo = BIG;
    var ls_hi = -BIG;
    if ((metrics & NEED_LS) != 0u) {
        var lrow = rec + hdr.lay.ls_at;
        for (var i = 0u; i < hdr.lay.m_max; i++) {
            var x = table[lrow];
            for (var a = 0u; a < nt; a++) {
                x += v[a] * table[lrow + 1u + a];
            }
            s_ls = max(s_ls, abs(x));
            ls_lo = min(ls_lo, x);
            ls_hi = max(ls_hi, x);
            lrow += 1u + nt;
        }
    }
    // ‖τ‖∞ of τ = τ_b + Σ v_a d_a (the record's head)
    var tinf = 0.0;
    if ((metrics & NEED_TAU) != 0u) {
        let n = hdr.lay.n;
        for (var k = 0u; k < n; k++) {
            var t = table[rec + T_HEAD + k];
            for (var a = 0u; a < nt; a++) {
                t += v[a] * table[rec + T_HEAD + n * (1u + a) + k];
            }
            tinf = max(tinf, abs(t));
        }
    }
    write_metrics(p, PointValues(
        s_inf, s_ls, ls_lo, ls_hi, worst, alpha, alpha_box, tinf,
        table[rec + T_FY_MIN], table[rec + T_K1], table[rec + T_K2],
    ));
}

// One invocation per point. With `by_geometry` (at least WG points per
// geometry) row `y` of the dispatch is geometry `y` and its workgroups walk
// that geometry's points, so the geometry — and every table address — is
// the same for the whole workgroup: read once per workgroup rather than per
// invocation (lavapipe turns such loads into one scalar load; GPUs
// broadcast them), and no division is needed. Else the points are numbered
// straight through. Rust twin: GpuBackend::eval_range (the dispatch).
// (Several points per invocation, WG apart, amortised lavapipe's cost per
// invocation, but there a point's results came out wrong from the third
// point of Plant 2 on: lavapipe gives an invocation 65 535 loop iterations
// shared by all its loops and silently ends them after, and three Plant 2
// points are ~6·10⁴ iterations (tests/it/gpu_loops.rs reproduces it with
// two counting loops). Hardware adapters have no such limit, and `auto`
// never runs on lavapipe, so several points per invocation would pay only
// on the CI's test driver: each invocation takes one point, and the engine
// refuses on a software adapter a study whose one point exceeds the budget
// (TableLayout::point_loop_iterations, GpuBackend::fits).)
@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    if (hdr.by_geometry == 1u) {
        let gl = wid.y;
        let rt = wid.x * WG + lid;
        let q = gl * hdr.t_count + rt;
        if (rt >= hdr.t_count || q < hdr.r0 || q - hdr.r0 >= hdr.chunk_len) {
            return;
        }
        eval_point(q - hdr.r0, gl, rt);
        return;
    }
    let p = (wid.y * hdr.groups_x + wid.x) * WG + lid;
    if (p >= hdr.chunk_len) {
        return;
    }
    let r = hdr.r0 + p;
    let gl = r / hdr.t_count;
    eval_point(p, gl, r - gl * hdr.t_count);
}
