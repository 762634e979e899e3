// Pass 1 of the GPU engine: one invocation per geometry (a grid point of
// the non-torque axes) builds G of a planar network in f32, tests its rank,
// enumerates the facets of MATH.md §4 and writes the geometry's record of the
// table that pass 2 (points.wgsl) reads for every torque of it. The record's
// layout is crates/gpu/src/table.rs (`TableLayout`, the `T_*` offsets).
//
// Mirrors, step for step, the f64 reference in Rust:
//   decode (start digits + geometry offset) ↔ engine::Odometer
//   apply bindings    ↔ engine::point::point_model / geometry_torque (bound slots start from 0)
//   node_kinematics   ↔ model::Network::node_kinematics
//   coupling          ↔ model::Network::coupling (virtual work, pulley columns r_k − r_{k+1})
//   write_facets      ↔ saturation::gauge::for_each_normal + enumerate_facets
//   write_ls          ↔ saturation::Prepared's ls_offset, ls_matrix
//   main              ↔ engine::gpu::table::cpu_records (the host's pass 1)
//
// The network is data: `cfg` (u32) holds its structure, `data` (f32) its
// numbers ("slots") and the axis values; see crates/gpu/src/encode.rs. A
// geometry whose G is rank deficient (or numerically close to it), has a
// (nearly) zero-length tendon or an invalid parameter gets FLAG_HOST: the
// host evaluates its points in f64.

// The constants (limits MAX_*, WG, status, metric and rule codes, the record
// head T_*, FLAG_HOST, BIG, the f32 tolerances) are not declared here: the
// host puts engine::gpu::encode::wgsl_prelude before this file, generated
// from the Rust values (WGSL_CONSTANTS).

// RANK_RTOL, FACET_RTOL and LEN_RTOL are the relative tolerances of the f32
// rank test (rows of G after Gram–Schmidt), of a vanishing facet normal and of
// a near-zero tendon length; stricter than f32 rounding by ~1000×, so a
// geometry the GPU keeps is well conditioned. They
// differ on purpose from the f64 reference's (saturation::decomp::RANK_RTOL =
// 1e-9, model::ZERO_LENGTH_RTOL = 1e-12): a geometry inside the gap goes to
// the host, which decides it in f64.

// Where each part of a record lives (Rust twin: table::TableLayout).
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

struct GeoHeader {
    count: u32,             // geometries of this dispatch
    ngeo: u32,              // geometry axes: internal positions 0..ngeo
    naxes: u32,
    n: u32,
    net_axis: u32,          // internal position of the network axis, 0xffffffff if none
    groups_x: u32,          // workgroups along x of the 2-D dispatch
    metrics: u32,           // bit mask of metric codes
    nnets: u32,
    start_digits: array<vec4<u32>, 2>,  // digits of the first geometry, per internal axis
    dims: array<vec4<u32>, 2>,          // axis lengths, internal order
    value_off: array<vec4<u32>, 2>,     // offset of each axis' values in `data`
    axis_pos: array<vec4<u32>, 2>,      // internal position of each user axis
    box_center: vec4<f32>,
    box_half: vec4<f32>,
    q0: vec4<f32>,
    tau0: vec4<f32>,
    lay: Layout,
}

@group(0) @binding(0) var<uniform> hdr: GeoHeader;
@group(0) @binding(1) var<storage, read> cfg: array<u32>;
@group(0) @binding(2) var<storage, read> data: array<f32>;
@group(0) @binding(3) var<storage, read_write> table: array<f32>;

// Component i of a vec4 (no Rust twin: indexing a Vec).
fn v4(a: vec4<f32>, i: u32) -> f32 {
    var b = a;
    return b[i];
}

// Per-invocation state.
var<private> slots: array<f32, 128>;
var<private> q: array<f32, 4>;
// sin and cos of each coordinate, once per geometry (every bar angle is a coordinate)
var<private> sin_q: array<f32, 4>;
var<private> cos_q: array<f32, 4>;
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
    let nchains = cfg[s + HEAD_CHAINS];
    let e = s + HEAD_WORDS + nchains * CHAIN_WORDS + node * NODE_WORDS;
    let kind = cfg[e + NODE_KIND];
    var p: vec2<f32>;
    if (kind == NODE_ON_BASE) {
        p = vec2<f32>(slot_at(cfg[e + NODE_SLOT_X]), slot_at(cfg[e + NODE_SLOT_Y]));
    } else {
        let chain = cfg[e + NODE_CHAIN];
        let bar = cfg[e + NODE_BAR];
        let frac = cfg[e + NODE_FRACTION];
        let c = s + HEAD_WORDS + chain * CHAIN_WORDS;
        let off = cfg[c + CHAIN_FIRST];
        let base_slot = cfg[c + CHAIN_BASE_SLOT];
        p = vec2<f32>(slot_at(base_slot), slot_at(base_slot + 1u));
        for (var k = 0u; k < bar; k++) {
            let len = slot_at(base_slot + 2u + k);
            let sc = vec2<f32>(sin_q[off + k], cos_q[off + k]);
            p += len * vec2<f32>(sc.y, sc.x);
            jac[off + k] = len * vec2<f32>(-sc.x, sc.y);
        }
        var x = slot_at(cfg[e + NODE_SLOT_X]);
        if (frac == 1u) {
            x = x * slot_at(base_slot + 2u + bar);
        }
        let y = slot_at(cfg[e + NODE_SLOT_Y]);
        let sn = sin_q[off + bar];
        let cs = cos_q[off + bar];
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
    let nchains = cfg[s + HEAD_CHAINS];
    let nnodes = cfg[s + HEAD_NODES];
    let t0 = s + HEAD_WORDS + nchains * CHAIN_WORDS + nnodes * NODE_WORDS;
    for (var j = 0u; j < m; j++) {
        let e = t0 + j * TENDON_WORDS;
        fy[j] = slot_at(cfg[e + TENDON_SLOT_YIELD]);
        for (var k = 0u; k < MAX_N; k++) {
            g[j * 4u + k] = 0.0;
        }
        if (cfg[e + TENDON_KIND] == TENDON_STRAIGHT) {
            let pa = node_kinematics(s, cfg[e + TENDON_FROM], 0u);
            let pb = node_kinematics(s, cfg[e + TENDON_TO], 1u);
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
            let chain = cfg[e + TENDON_FROM];
            let c = s + HEAD_WORDS + chain * CHAIN_WORDS;
            let off = cfg[c + CHAIN_FIRST];
            let nb = cfg[c + CHAIN_BARS];
            let r0 = cfg[e + TENDON_SLOT_RADIUS];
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


// Torque of the geometry (τ_b) and the direction of each torque axis
// (Rust twin: engine::point::geometry_torque).
var<private> tau_b: vec4<f32>;
var<private> dirs: array<vec4<f32>, 8>;

// Writes the facet rows at `rec` and returns their number (0: no facet has
// h > 0, G rank deficient: the host evaluates the geometry). Each row:
// A = c̃ᵀτ_b − o, D_a = c̃ᵀd_a, and with a box C = c̃ᵀc_box, O = o, W = |c̃|ᵀh_box.
// Rust twin: saturation::gauge::for_each_normal + enumerate_facets, and
// table::fill's facet rows.
fn write_facets(rec: u32, n: u32, m: u32, gtd: vec4<f32>) -> u32 {
    let k = n - 1u;
    var idx = vec3<u32>(0u, 1u, 2u);
    var col_norm: array<f32, 16>;
    var total = 0.0;
    for (var j = 0u; j < m; j++) {
        col_norm[j] = length(ghat(j));
        total += col_norm[j];
    }
    let nt = hdr.lay.nt;
    var nf = 0u;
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
                let ct = c / h;
                let o = dot(ct, gtd);
                let row = rec + hdr.lay.facet_at + nf * hdr.lay.facet_row;
                table[row] = dot(ct, tau_b) - o;
                for (var a = 0u; a < nt; a++) {
                    table[row + 1u + a] = dot(ct, dirs[a]);
                }
                if (hdr.lay.boxed == 1u) {
                    table[row + 1u + nt] = dot(ct, hdr.box_center);
                    table[row + 2u + nt] = o;
                    table[row + 3u + nt] = dot(abs(ct), hdr.box_half);
                }
                nf += 1u;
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
    return nf;
}

// The least-squares rows (D t₂ − e = D G⁺ (τ − G t_d), affine in the torque
// axes' values) and the §4 bound constants k₁ = ‖D G⁺ G t_d‖∞, k₂ = ‖D G⁺‖∞.
// Rust twin: the ls_offset / ls_matrix of saturation::Prepared, table::fill's rows.
fn write_ls(rec: u32, n: u32, m: u32, gtd: vec4<f32>) {
    let nt = hdr.lay.nt;
    // column k of D G⁺ is D G⁺ e_k; rows of D G⁺ applied to τ_b − G t_d and d_a
    var dp: array<vec4<f32>, 16>;   // dp[j] = row j of D G⁺ (n entries)
    for (var k = 0u; k < n; k++) {
        var e = vec4<f32>(0.0);
        e[k] = 1.0;
        pinv_apply(n, m, e);
        for (var j = 0u; j < m; j++) {
            dp[j][k] = 2.0 * pinv_out[j] / fy[j];
        }
    }
    var k1 = 0.0;
    var k2 = 0.0;
    for (var j = 0u; j < m; j++) {
        let row = rec + hdr.lay.ls_at + j * (1u + nt);
        let off = -dot(dp[j], gtd);
        table[row] = off + dot(dp[j], tau_b);
        for (var a = 0u; a < nt; a++) {
            table[row + 1u + a] = dot(dp[j], dirs[a]);
        }
        k1 = max(k1, abs(off));
        k2 = max(k2, dot(abs(dp[j]), vec4<f32>(1.0)));
    }
    table[rec + T_K1] = k1;
    table[rec + T_K2] = k2;
}

// Marks the geometry for the host (f64). Rust twin: table::record's `host`.
fn to_host(rec: u32) {
    table[rec + T_FLAG] = FLAG_HOST;
    table[rec + T_NF] = 0.0;
}

// One invocation per geometry. Rust twin: engine::gpu::table::cpu_records
// (the same record, computed on the host in f64).
@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let gi = (wid.y * hdr.groups_x + wid.x) * WG + lid;
    if (gi >= hdr.count) {
        return;
    }
    let rec = gi * hdr.lay.stride;
    // digits of the geometry: start digits + gi, carried from the last geometry axis
    var digits: array<u32, 8>;
    var carry = gi;
    for (var kk = 0u; kk < hdr.ngeo; kk++) {
        let k = hdr.ngeo - 1u - kk;
        let v = hdr.start_digits[k / 4u][k % 4u] + carry;
        let d = hdr.dims[k / 4u][k % 4u];
        digits[k] = v % d;
        carry = v / d;
    }
    var net = 0u;
    if (hdr.net_axis != 0xffffffffu) {
        net = digits[hdr.net_axis];
    }
    let s = cfg[net * NET_WORDS + NET_STRUCT];
    let slot_off = cfg[net * NET_WORDS + NET_SLOTS];
    let nslots = cfg[net * NET_WORDS + NET_NSLOTS];
    let terms = cfg[net * NET_WORDS + NET_TERMS];
    let n = hdr.n;
    let m = cfg[s + HEAD_M];
    let size = bitcast<f32>(cfg[s + HEAD_SIZE]);
    for (var i = 0u; i < nslots; i++) {
        slots[i] = data[slot_off + i];
    }
    var tau: array<f32, 4>;
    for (var k = 0u; k < MAX_N; k++) {
        q[k] = v4(hdr.q0, k);
        tau[k] = v4(hdr.tau0, k);
    }
    for (var a = 0u; a < 8u; a++) {
        dirs[a] = vec4<f32>(0.0);
    }
    // Bindings: every bound target starts from 0, then each term of a
    // geometry axis adds factor·value; a torque axis' terms add their
    // factors to its direction. Terms layout per user axis: count, then
    // (kind, index, factor bits) triples.
    for (var sweep = 0u; sweep < 2u; sweep++) {
        var t = terms;
        for (var a = 0u; a < hdr.naxes; a++) {
            let cnt_a = cfg[t];
            t += 1u;
            let pos = hdr.axis_pos[a / 4u][a % 4u];
            var val = 0.0;
            if (pos < hdr.ngeo) {
                val = data[hdr.value_off[pos / 4u][pos % 4u] + digits[pos]];
            }
            for (var c = 0u; c < cnt_a; c++) {
                let kind = cfg[t + TERM_KIND];
                let index = cfg[t + TERM_INDEX];
                let f = bitcast<f32>(cfg[t + TERM_FACTOR]);
                t += TERM_WORDS;
                if (sweep == 0u) {
                    if (kind == TERM_Q) { q[index] = 0.0; }
                    else if (kind == TERM_TAU) { tau[index] = 0.0; }
                    else { slots[min(index, MAX_SLOTS - 1u)] = 0.0; }
                } else if (pos >= hdr.ngeo) {
                    if (kind == TERM_TAU) { dirs[pos - hdr.ngeo][index] += f; }
                } else {
                    if (kind == TERM_Q) { q[index] += f * val; }
                    else if (kind == TERM_TAU) { tau[index] += f * val; }
                    else { slots[min(index, MAX_SLOTS - 1u)] += f * val; }
                }
            }
        }
    }
    tau_b = vec4<f32>(tau[0], tau[1], tau[2], tau[3]);
    for (var k = 0u; k < MAX_N; k++) {
        sin_q[k] = sin(q[k]);
        cos_q[k] = cos(q[k]);
    }
    var usable = coupling(s, n, m, size);
    for (var j = 0u; j < m; j++) {
        usable = usable && fy[j] > 0.0;
    }
    // a bar length a study drove to ≤ 0 is an invalid model: the host marks it
    for (var c = 0u; c < cfg[s + HEAD_CHAINS]; c++) {
        let e = s + HEAD_WORDS + c * CHAIN_WORDS;
        for (var k = 0u; k < cfg[e + CHAIN_BARS]; k++) {
            usable = usable && slot_at(cfg[e + CHAIN_BASE_SLOT] + 2u + k) > 0.0;
        }
    }
    if (!usable || !lq(n, m, size)) {
        to_host(rec);
        return;
    }
    var gtd = vec4<f32>(0.0);
    for (var j = 0u; j < m; j++) {
        gtd += ghat(j);
    }
    let nf = write_facets(rec, n, m, gtd);
    if (nf == 0u) {
        to_host(rec);
        return;
    }
    var fy_min = 3.0e38;
    for (var j = 0u; j < m; j++) {
        fy_min = min(fy_min, fy[j]);
    }
    table[rec + T_FLAG] = 0.0;
    table[rec + T_NF] = f32(nf);
    table[rec + T_FY_MIN] = fy_min;
    for (var k = 0u; k < n; k++) {
        table[rec + T_HEAD + k] = tau_b[k];
        for (var a = 0u; a < hdr.lay.nt; a++) {
            table[rec + T_HEAD + n * (1u + a) + k] = dirs[a][k];
        }
    }
    write_ls(rec, n, m, gtd);
}
