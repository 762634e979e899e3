// Saturation of planar tendon networks at every grid point of a chunk, in f32.
//
// Mirrors, step for step, the f64 reference in Rust:
//   decode_point      ↔ engine::Odometer (chunk start digits + local offset)
//   apply bindings    ↔ engine::cpu::point_model / torque_parts (bound slots start from 0)
//   node_kinematics   ↔ model::Network::node_kinematics
//   coupling          ↔ model::Network::coupling (virtual work, pulley columns r_k − r_{k+1})
//   s_inf_facets      ↔ saturation::gauge::for_each_normal + Facets::s_inf (MATH.md §4)
//   least_squares     ↔ saturation::Prepared::s_ls (t₂ = t_d + G⁺(τ − G t_d))
//   worst_case/alpha  ↔ saturation::Prepared::worst_case / alpha (MATH.md §6)
//
// The network is data: `cfg` (u32) holds its structure, `data` (f32) its
// numbers ("slots") and the axis values; see src/engine/gpu/encode.rs for the
// layout. Points whose G is rank deficient (or numerically close to it) are not
// evaluated here: they get STATUS_CPU and the host evaluates them in f64.

// Every `const` below has a Rust twin of the same name and value in
// src/engine/gpu/encode.rs (`WGSL_CONSTANTS`); tests/it/gpu_layout.rs parses
// this file and compares them.
const MAX_N: u32 = 4u;
const MAX_M: u32 = 16u;
const MAX_SLOTS: u32 = 128u;
const MAX_AXES: u32 = 8u;
const WG: u32 = 64u;

const STATUS_OK: u32 = 0u;
const STATUS_CPU: u32 = 2u;

// metric codes = bit positions of Header.metrics, also the output order
const M_S_INF: u32 = 0u;
const M_S_LS: u32 = 1u;
const M_RATIO: u32 = 2u;
const M_MARGIN: u32 = 3u;
const M_WORST: u32 = 4u;
const M_ALPHA: u32 = 5u;
const M_BOUND: u32 = 6u;

// f32 has no infinity literal in WGSL; the host maps values ≥ BIG to +∞
// (encode::BIG, read in GpuBackend::eval_chunk_into).
const BIG: f32 = 3.0e38;
// Relative tolerances of the f32 rank test (rows of G after Gram–Schmidt), of
// a vanishing facet normal and of a near-zero tendon length; stricter than f32
// rounding by ~1000×, so a point the GPU keeps is well conditioned. They differ
// on purpose from the f64 reference's (saturation::decomp::RANK_RTOL = 1e-9,
// model::ZERO_LENGTH_RTOL = 1e-12): a point inside the gap goes to the host,
// which decides it in f64 (encode::RANK_RTOL, FACET_RTOL, LEN_RTOL).
const RANK_RTOL: f32 = 1e-4;
const FACET_RTOL: f32 = 1e-5;
const LEN_RTOL: f32 = 1e-4;

struct Header {
    chunk_len: u32,
    naxes: u32,
    n: u32,
    net_axis: u32,          // internal position of the network axis, 0xffffffff if none
    metrics: u32,           // bit mask of metric codes to write
    nmetrics: u32,
    groups_x: u32,          // workgroups along x of the 2-D dispatch
    nnets: u32,
    per_inv: u32,           // points per invocation (SEG along a torque line, else 1)
    line_torque: u32,       // 1 when the last internal axis is a torque axis
    _pad0: u32,
    _pad1: u32,
    start_digits: array<vec4<u32>, 2>,  // chunk start, per internal axis
    dims: array<vec4<u32>, 2>,          // axis lengths, internal order
    value_off: array<vec4<u32>, 2>,     // offset of each axis' values in `data`
    axis_pos: array<vec4<u32>, 2>,      // internal position of each user axis
    box_center: vec4<f32>,
    box_half: vec4<f32>,
    q0: vec4<f32>,
    tau0: vec4<f32>,
}

@group(0) @binding(0) var<uniform> hdr: Header;
@group(0) @binding(1) var<storage, read> cfg: array<u32>;
@group(0) @binding(2) var<storage, read> data: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(4) var<storage, read_write> status: array<u32>;
@group(0) @binding(5) var<storage, read_write> cpu_list: array<atomic<u32>>;

// Component i of a vec4 (no Rust twin: indexing a Vec).
fn v4(a: vec4<f32>, i: u32) -> f32 {
    var b = a;
    return b[i];
}

// Per-invocation state.
var<private> slots: array<f32, 128>;
var<private> q: array<f32, 4>;
var<private> tau: array<f32, 4>;
var<private> g: array<f32, 64>;     // G, column-major: g[j * 4 + k] = G[k, j]
var<private> fy: array<f32, 16>;
var<private> jac_a: array<vec2<f32>, 4>;
var<private> jac_b: array<vec2<f32>, 4>;

// Slot i, clamped into the array (Rust twin: the fields of model::Network that
// encode::slots_of packs).
fn slot_at(i: u32) -> f32 {
    return slots[min(i, MAX_SLOTS - 1u)];
}

// Position of node `node` of the network whose structure starts at `s`,
// with its Jacobian in `jac` (one vec2 per coordinate).
// Rust twin: model::Network::node_kinematics.
fn node_kinematics(s: u32, node: u32, which: u32) -> vec2<f32> {
    var jac: array<vec2<f32>, 4>;
    for (var k = 0u; k < MAX_N; k++) {
        jac[k] = vec2<f32>(0.0, 0.0);
    }
    let nchains = cfg[s];
    let e = s + 4u + nchains * 4u + node * 6u;
    let kind = cfg[e];
    var p: vec2<f32>;
    if (kind == 0u) {
        p = vec2<f32>(slot_at(cfg[e + 4u]), slot_at(cfg[e + 5u]));
    } else {
        let chain = cfg[e + 1u];
        let bar = cfg[e + 2u];
        let frac = cfg[e + 3u];
        let c = s + 4u + chain * 4u;
        let off = cfg[c];
        let base_slot = cfg[c + 2u];
        p = vec2<f32>(slot_at(base_slot), slot_at(base_slot + 1u));
        for (var k = 0u; k < bar; k++) {
            let len = slot_at(base_slot + 2u + k);
            let th = q[off + k];
            let sc = vec2<f32>(sin(th), cos(th));
            p += len * vec2<f32>(sc.y, sc.x);
            jac[off + k] = len * vec2<f32>(-sc.x, sc.y);
        }
        var x = slot_at(cfg[e + 4u]);
        if (frac == 1u) {
            x = x * slot_at(base_slot + 2u + bar);
        }
        let y = slot_at(cfg[e + 5u]);
        let th = q[off + bar];
        let sn = sin(th);
        let cs = cos(th);
        p += vec2<f32>(x * cs - y * sn, x * sn + y * cs);
        jac[off + bar] = vec2<f32>(-x * sn - y * cs, x * cs - y * sn);
    }
    for (var k = 0u; k < MAX_N; k++) {
        if (which == 0u) { jac_a[k] = jac[k]; } else { jac_b[k] = jac[k]; }
    }
    return p;
}

// Builds G and the yields; false when a straight tendon is (close to) zero
// length: the host then decides in f64 whether it is degenerate.
// Rust twin: model::Network::coupling_into / tendon_column.
fn coupling(s: u32, n: u32, m: u32, size: f32) -> bool {
    let nchains = cfg[s];
    let nnodes = cfg[s + 1u];
    let t0 = s + 4u + nchains * 4u + nnodes * 6u;
    for (var j = 0u; j < m; j++) {
        let e = t0 + j * 5u;
        fy[j] = slot_at(cfg[e + 3u]);
        for (var k = 0u; k < MAX_N; k++) {
            g[j * 4u + k] = 0.0;
        }
        if (cfg[e] == 0u) {
            let pa = node_kinematics(s, cfg[e + 1u], 0u);
            let pb = node_kinematics(s, cfg[e + 2u], 1u);
            let d = pa - pb;
            let len = length(d);
            if (!(len > LEN_RTOL * size)) {
                return false;
            }
            let u = d / len;
            for (var k = 0u; k < n; k++) {
                g[j * 4u + k] = dot(jac_b[k] - jac_a[k], u);
            }
        } else {
            let chain = cfg[e + 1u];
            let c = s + 4u + chain * 4u;
            let off = cfg[c];
            let nb = cfg[c + 1u];
            let r0 = cfg[e + 4u];
            for (var k = 0u; k < nb; k++) {
                var next = 0.0;
                if (k + 1u < nb) {
                    next = slot_at(r0 + k + 1u);
                }
                g[j * 4u + off + k] = slot_at(r0 + k) - next;
            }
        }
    }
    return true;
}

// Rust twin: none (nalgebra determinants inside saturation::gauge).
fn det3(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    return dot(a, cross(b, c));
}

// Column j of Ĝ = G D⁻¹ as a vec4 (unused rows 0). Rust twin: saturation::scaled.
fn ghat(j: u32) -> vec4<f32> {
    let h = 0.5 * fy[j];
    return vec4<f32>(g[j * 4u], g[j * 4u + 1u], g[j * 4u + 2u], g[j * 4u + 3u]) * h;
}

// Normal orthogonal to the n−1 columns idx (generalized cross product).
// Rust twin: saturation::gauge::for_each_normal.
fn facet_normal(n: u32, i0: u32, i1: u32, i2: u32) -> vec4<f32> {
    if (n == 1u) {
        return vec4<f32>(1.0, 0.0, 0.0, 0.0);
    }
    if (n == 2u) {
        let a = ghat(i0);
        return vec4<f32>(-a.y, a.x, 0.0, 0.0);
    }
    if (n == 3u) {
        return vec4<f32>(cross(ghat(i0).xyz, ghat(i1).xyz), 0.0);
    }
    // n = 4: y_i = (−1)^i det(rows ≠ i)
    let a = ghat(i0);
    let b = ghat(i1);
    let c = ghat(i2);
    return vec4<f32>(
        det3(a.yzw, b.yzw, c.yzw),
        -det3(vec3<f32>(a.x, a.z, a.w), vec3<f32>(b.x, b.z, b.w), vec3<f32>(c.x, c.z, c.w)),
        det3(vec3<f32>(a.x, a.y, a.w), vec3<f32>(b.x, b.y, b.w), vec3<f32>(c.x, c.y, c.w)),
        -det3(a.xyz, b.xyz, c.xyz),
    );
}

// Per-point results of a segment (points along the torque line share G).
// The host sets SEG per adapter when it compiles the kernel (GpuBackend::open:
// 16 on GPUs, 64 on CPU adapters such as lavapipe, where the per-invocation
// geometry dominates); the line below is the pattern it replaces.
const SEG: u32 = 16u;
var<private> seg_tau: array<vec4<f32>, SEG>;
var<private> seg_s: array<f32, SEG>;
var<private> seg_worst: array<f32, SEG>;
var<private> seg_alpha: array<f32, SEG>;

// S∞ = max_F |cᵀb| / h_F over the facet normals, with the box metrics from
// the same normals (MATH.md §4, §6), for the `cnt` torques of the segment:
// each normal is computed once and applied to every torque (as the CPU's
// Prepared::s_inf_line). False when no facet has h > 0 (G rank deficient:
// the host evaluates the points).
// Rust twins: saturation::Prepared::s_inf_line (Facets::s_inf), worst_case, alpha.
fn s_inf_facets(n: u32, m: u32, cnt: u32, gtd: vec4<f32>, want_box: bool) -> bool {
    var ok = false;
    for (var j = 0u; j < cnt; j++) {
        seg_s[j] = 0.0;
        seg_worst[j] = 0.0;
        seg_alpha[j] = BIG;
    }
    let k = n - 1u;
    var idx = vec3<u32>(0u, 1u, 2u);
    var col_norm: array<f32, 16>;
    var total = 0.0;
    for (var j = 0u; j < m; j++) {
        col_norm[j] = length(ghat(j));
        total += col_norm[j];
    }
    loop {
        var scale = 1.0;
        if (k >= 1u) { scale *= col_norm[idx.x]; }
        if (k >= 2u) { scale *= col_norm[idx.y]; }
        if (k >= 3u) { scale *= col_norm[idx.z]; }
        let y = facet_normal(n, idx.x, idx.y, idx.z);
        let ny = length(y);
        if (ny > FACET_RTOL * scale && scale > 0.0) {
            let c = y / ny;
            var h = 0.0;
            for (var j = 0u; j < m; j++) {
                h += abs(dot(c, ghat(j)));
            }
            if (h > FACET_RTOL * total) {
                ok = true;
                let ct = c / h;
                let o = dot(ct, gtd);
                let spread = dot(abs(ct), hdr.box_half);
                for (var j = 0u; j < cnt; j++) {
                    // b = τ − G t_d
                    seg_s[j] = max(seg_s[j], abs(dot(ct, seg_tau[j]) - o));
                    if (want_box) {
                        let mid = dot(ct, seg_tau[j] + hdr.box_center);
                        seg_worst[j] = max(seg_worst[j], abs(mid - o) + spread);
                        if (abs(o) >= 1.0) {
                            seg_alpha[j] = 0.0;
                        } else {
                            let wp = mid + spread;
                            let wm = mid - spread;
                            if (wp > 0.0) { seg_alpha[j] = min(seg_alpha[j], (1.0 + o) / wp); }
                            if (wm < 0.0) { seg_alpha[j] = min(seg_alpha[j], (1.0 - o) / -wm); }
                        }
                    }
                }
            }
        }
        // next (n−1)-subset of 0..m in lexicographic order (saturation::gauge::next_subset)
        if (k == 0u) { break; }
        if (k == 1u) {
            if (idx.x + 1u < m) { idx.x += 1u; } else { break; }
        } else if (k == 2u) {
            if (idx.y + 1u < m) { idx.y += 1u; }
            else if (idx.x + 2u < m) { idx.x += 1u; idx.y = idx.x + 1u; }
            else { break; }
        } else {
            if (idx.z + 1u < m) { idx.z += 1u; }
            else if (idx.y + 2u < m) { idx.y += 1u; idx.z = idx.y + 1u; }
            else if (idx.x + 3u < m) { idx.x += 1u; idx.y = idx.x + 1u; idx.z = idx.x + 2u; }
            else { break; }
        }
    }
    return ok;
}

// Rows of G orthonormalised by modified Gram–Schmidt, twice (G = L Q):
// q_rows[i] (length m) and L lower-triangular. False when a row falls below
// RANK_RTOL of its norm, or of the network size (G not of full row rank).
var<private> qrow: array<f32, 64>;   // qrow[i * 16 + j]
var<private> lmat: array<f32, 16>;   // lmat[i * 4 + k]

// Rust twin: saturation::decomp::Decomposition (rank and G⁺ by SVD, in f64).
fn lq(n: u32, m: u32, size: f32) -> bool {
    for (var i = 0u; i < n; i++) {
        var norm0 = 0.0;
        for (var j = 0u; j < m; j++) {
            qrow[i * 16u + j] = g[j * 4u + i];
            norm0 += g[j * 4u + i] * g[j * 4u + i];
        }
        norm0 = sqrt(norm0);
        for (var k = 0u; k < 4u; k++) {
            lmat[i * 4u + k] = 0.0;
        }
        for (var sweep = 0u; sweep < 2u; sweep++) {
            for (var k = 0u; k < i; k++) {
                var d = 0.0;
                for (var j = 0u; j < m; j++) {
                    d += qrow[i * 16u + j] * qrow[k * 16u + j];
                }
                lmat[i * 4u + k] += d;
                for (var j = 0u; j < m; j++) {
                    qrow[i * 16u + j] -= d * qrow[k * 16u + j];
                }
            }
        }
        var nr = 0.0;
        for (var j = 0u; j < m; j++) {
            nr += qrow[i * 16u + j] * qrow[i * 16u + j];
        }
        nr = sqrt(nr);
        // relative to the row and, for rows that are rounding noise (a G that
        // is 0 in exact arithmetic), to the network's size
        if (!(nr > RANK_RTOL * norm0) || !(norm0 > RANK_RTOL * size)) {
            return false;
        }
        lmat[i * 4u + i] = nr;
        for (var j = 0u; j < m; j++) {
            qrow[i * 16u + j] /= nr;
        }
    }
    return true;
}

// x = G⁺ v = Qᵀ L⁻¹ v, written into `pinv_out` (length m).
var<private> pinv_out: array<f32, 16>;

// Rust twin: the G⁺ products of saturation::Prepared (ls_matrix, ls_offset).
fn pinv_apply(n: u32, m: u32, v: vec4<f32>) {
    var y: array<f32, 4>;
    for (var i = 0u; i < n; i++) {
        var acc = v4(v, i);
        for (var k = 0u; k < i; k++) {
            acc -= lmat[i * 4u + k] * y[k];
        }
        y[i] = acc / lmat[i * 4u + i];
    }
    for (var j = 0u; j < m; j++) {
        var acc = 0.0;
        for (var i = 0u; i < n; i++) {
            acc += qrow[i * 16u + j] * y[i];
        }
        pinv_out[j] = acc;
    }
}

// Hands the point to the host (f64): listed in cpu_list, values not written.
// Rust twin: the loop over `cpu_points` in GpuBackend::eval_chunk_into
// (engine::cpu::eval_values).
fn to_cpu(local: u32) {
    status[local] = STATUS_CPU;
    let at = atomicAdd(&cpu_list[0], 1u);
    atomicStore(&cpu_list[at + 1u], local);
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

// Evaluates the points local..local+cnt−1 of one torque line (cnt ≤ SEG),
// which share their geometry; returns cnt.
// Rust twin: engine::cpu::for_each_line with its per-line metric loop.
fn eval_segment(local: u32, end: u32) -> u32 {
    // decode_point: chunk start digits + local offset, carried from the last axis
    var digits: array<u32, 8>;
    var carry = local;
    for (var kk = 0u; kk < hdr.naxes; kk++) {
        let k = hdr.naxes - 1u - kk;
        let v = hdr.start_digits[k / 4u][k % 4u] + carry;
        let d = hdr.dims[k / 4u][k % 4u];
        digits[k] = v % d;
        carry = v / d;
    }
    let last = hdr.naxes - 1u;
    var cnt = 1u;
    if (hdr.line_torque == 1u) {
        cnt = min(end - local, hdr.dims[last / 4u][last % 4u] - digits[last]);
    }
    var net = 0u;
    if (hdr.net_axis != 0xffffffffu) {
        net = digits[hdr.net_axis];
    }
    let s = cfg[net * 4u];
    let slot_off = cfg[net * 4u + 1u];
    let nslots = cfg[net * 4u + 2u];
    let terms = cfg[net * 4u + 3u];
    let n = hdr.n;
    let m = cfg[s + 2u];
    let size = bitcast<f32>(cfg[s + 3u]);
    for (var i = 0u; i < nslots; i++) {
        slots[i] = data[slot_off + i];
    }
    for (var k = 0u; k < MAX_N; k++) {
        q[k] = v4(hdr.q0, k);
        tau[k] = v4(hdr.tau0, k);
    }
    // Bindings: every bound target starts from 0, then each term adds factor·value.
    // terms layout per user axis: count, then (kind, index, factor bits) triples.
    // `dir` collects the torque direction of the line axis (the last internal one).
    var dir = vec4<f32>(0.0);
    for (var sweep = 0u; sweep < 2u; sweep++) {
        var t = terms;
        for (var a = 0u; a < hdr.naxes; a++) {
            let cnt_a = cfg[t];
            t += 1u;
            // this user axis' internal position and value
            let pos = hdr.axis_pos[a / 4u][a % 4u];
            let val = data[hdr.value_off[pos / 4u][pos % 4u] + digits[pos]];
            for (var c = 0u; c < cnt_a; c++) {
                let kind = cfg[t];
                let index = cfg[t + 1u];
                let f = bitcast<f32>(cfg[t + 2u]);
                t += 3u;
                if (sweep == 0u) {
                    if (kind == 0u) { q[index] = 0.0; }
                    else if (kind == 1u) { tau[index] = 0.0; }
                    else { slots[min(index, MAX_SLOTS - 1u)] = 0.0; }
                } else {
                    if (kind == 0u) { q[index] += f * val; }
                    else if (kind == 1u) {
                        tau[index] += f * val;
                        if (pos == last) { dir[index] += f; }
                    }
                    else { slots[min(index, MAX_SLOTS - 1u)] += f * val; }
                }
            }
        }
    }
    var usable = coupling(s, n, m, size);
    for (var j = 0u; j < m; j++) {
        usable = usable && fy[j] > 0.0;
    }
    // a bar length a study drove to ≤ 0 is an invalid model: the host marks it
    for (var c = 0u; c < cfg[s]; c++) {
        let e = s + 4u + c * 4u;
        for (var k = 0u; k < cfg[e + 1u]; k++) {
            usable = usable && slot_at(cfg[e + 2u] + 2u + k) > 0.0;
        }
    }
    if (!usable || !lq(n, m, size)) {
        for (var j = 0u; j < cnt; j++) { to_cpu(local + j); }
        return cnt;
    }
    // the segment's torques: τ_j = τ + (v_j − v_0)·dir along the line axis
    let tau0_v = vec4<f32>(tau[0], tau[1], tau[2], tau[3]);
    let voff = hdr.value_off[last / 4u][last % 4u] + digits[last];
    let v0 = data[voff];
    for (var j = 0u; j < cnt; j++) {
        seg_tau[j] = tau0_v + (data[voff + j] - v0) * dir;
    }
    var gtd = vec4<f32>(0.0);
    for (var j = 0u; j < m; j++) {
        gtd += ghat(j);
    }
    let want_box = (hdr.metrics & ((1u << M_WORST) | (1u << M_ALPHA))) != 0u;
    if (!s_inf_facets(n, m, cnt, gtd, want_box)) {
        for (var j = 0u; j < cnt; j++) { to_cpu(local + j); }
        return cnt;
    }
    var fy_min = BIG;
    for (var j = 0u; j < m; j++) {
        fy_min = min(fy_min, fy[j]);
    }
    // §4 bound constants: k₁ = ‖D G⁺ G t_d‖∞, k₂ = ‖D G⁺‖∞ (row sums of |D G⁺|)
    var k1 = 0.0;
    var k2 = 0.0;
    if ((hdr.metrics & (1u << M_BOUND)) != 0u) {
        pinv_apply(n, m, gtd);
        for (var j = 0u; j < m; j++) {
            k1 = max(k1, abs(2.0 * pinv_out[j] / fy[j]));
        }
        var rows: array<f32, 16>;
        for (var j = 0u; j < m; j++) { rows[j] = 0.0; }
        for (var i = 0u; i < n; i++) {
            var e = vec4<f32>(0.0);
            e[i] = 1.0;
            pinv_apply(n, m, e);
            for (var j = 0u; j < m; j++) {
                rows[j] += abs(2.0 * pinv_out[j] / fy[j]);
            }
        }
        for (var j = 0u; j < m; j++) { k2 = max(k2, rows[j]); }
    }
    for (var p = 0u; p < cnt; p++) {
        let at = local + p;
        // least squares: D t₂ − e = D G⁺ b (D t_d = e)
        pinv_apply(n, m, seg_tau[p] - gtd);
        var s_ls = 0.0;
        for (var j = 0u; j < m; j++) {
            s_ls = max(s_ls, abs(2.0 * pinv_out[j] / fy[j]));
        }
        let s_inf = seg_s[p];
        status[at] = STATUS_OK;
        write_metric(M_S_INF, at, s_inf);
        write_metric(M_S_LS, at, s_ls);
        if (s_inf == 0.0) {
            if (s_ls == 0.0) { write_metric(M_RATIO, at, 1.0); } else { write_metric(M_RATIO, at, BIG); }
        } else {
            write_metric(M_RATIO, at, s_ls / s_inf);
        }
        write_metric(M_MARGIN, at, (1.0 - s_inf) * fy_min * 0.5);
        write_metric(M_WORST, at, seg_worst[p]);
        write_metric(M_ALPHA, at, seg_alpha[p]);
        let tv = seg_tau[p];
        let tinf = max(max(abs(tv.x), abs(tv.y)), max(abs(tv.z), abs(tv.w)));
        write_metric(M_BOUND, at, k1 + k2 * tinf);
    }
    return cnt;
}

// One invocation covers up to `per_inv` consecutive points, in segments that
// share their geometry. Rust twin: GpuBackend::eval_range (the dispatch).
@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let inv = (wid.y * hdr.groups_x + wid.x) * WG + lid;
    let first = inv * hdr.per_inv;
    if (first >= hdr.chunk_len) {
        return;
    }
    let end = min(first + hdr.per_inv, hdr.chunk_len);
    var p = first;
    loop {
        if (p >= end) { break; }
        p += eval_segment(p, end);
    }
}
