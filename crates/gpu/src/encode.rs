//! Packs a [`Study`] into the buffers the two passes read: the axis values
//! (`data`, both passes), the network as data (`cfg` structure words, `data`
//! numbers: `shaders/geometry.wgsl`, pass 1 on the device) and the
//! per-dispatch headers [`GeoHeader`] and [`PointHeader`]. A study whose
//! networks pass 1 cannot model on the device still runs pass 2 there, from
//! a table the host computes ([`super::table`]).
//!
//! `cfg` layout, record by record (each record's words and fields are the
//! `NET_*`, `HEAD_*`, `CHAIN_*`, `NODE_*`, `TENDON_*` and `TERM_*`
//! constants below, which the prelude gives `geometry.wgsl` by the same names):
//! - per network `i`: `[struct_offset, slot_offset_in_data, slot_count, terms_offset]` at `NET_WORDS·i`;
//! - network structure: `[n_chains, n_nodes, m, size (f32 bits)]`, then per chain
//!   `[first_coordinate, n_bars, base_slot, 0]` (slots: base x, base y, bar lengths),
//!   per node `[kind (NODE_ON_BASE, NODE_ON_BAR), chain, bar, along_is_fraction, slot_x, slot_y]`,
//!   per tendon `[kind (TENDON_STRAIGHT, TENDON_PULLEY), from | chain, to, slot_yield, slot_first_radius]`;
//! - terms: per user axis `count`, then `count × [kind (TERM_Q, TERM_TAU, TERM_SLOT), index, factor (f32 bits)]`.
//!
//! `data`: axis values (internal units) axis after axis in internal order, then
//! each network's slots.

use super::table::{points_per_geometry, TableLayout};
pub use super::table::{FLAG_HOST, T_FLAG, T_FY_MIN, T_HEAD, T_K1, T_K2, T_NF};
use bytemuck::{Pod, Zeroable};
use taut_core::model::params::Param;
use taut_core::model::{Along, Network, NodeAt, TendonKind};
use taut_core::study::{AxisClass, FeasibleRule, Metric, Study, Target};

// ---------------------------------------------------------------------------
// Constants shared with the WGSL kernels. Every `const` of
// `shaders/geometry.wgsl`, `points.wgsl` and `reduce.wgsl` has its twin here, of
// the same name and value, listed in [`WGSL_CONSTANTS`];
// `tests/it/gpu_layout.rs` parses both shaders (naga) and checks that every
// WGSL constant is listed with the value it has here, and that every listed
// one is declared by a shader. Change a value on both sides or the test fails.
// ---------------------------------------------------------------------------

/// Most coordinates the kernel holds (`MAX_N`; `g` is 4 × 16).
pub const MAX_N: usize = 4;
/// Most tendons (`MAX_M`).
pub const MAX_M: usize = 16;
/// Most numbers of one network (`MAX_SLOTS`, the private `slots` array).
pub const MAX_SLOTS: usize = 128;
/// Most axes (`MAX_AXES`: the headers hold 2 × vec4 digits).
pub const MAX_AXES: usize = 8;
/// Workgroup size of both kernels (`WG`, `@workgroup_size(64)`).
pub const WG: u32 = 64;
/// Status of a point the kernel evaluated (`STATUS_OK`).
pub const STATUS_OK: u32 = 0;
/// Status of a point the kernel handed to the f64 host (`STATUS_CPU`,
/// written by `to_cpu`, twin of the host loop over `cpu_points` in
/// [`super::GpuBackend`]'s `eval_chunk_into`).
pub const STATUS_CPU: u32 = 2;
/// Feasibility rule codes of `reduce.wgsl` (`RunHeader::rule`); twins of
/// [`FeasibleRule`]'s variants, mapped by [`rule_code`].
pub const RULE_BELOW_ONE: u32 = 0;
pub const RULE_POSITIVE: u32 = 1;
pub const RULE_AT_LEAST_ONE: u32 = 2;
pub const RULE_NEVER: u32 = 3;
/// What the kernels write for +∞ (WGSL has no infinity literal); the host
/// maps values ≥ `BIG` back to `f64::INFINITY`.
pub const BIG: f32 = 3.0e38;
/// Relative tolerance of the kernel's f32 rank test (`lq`: a row of `G` after
/// Gram–Schmidt below `RANK_RTOL` of its norm, or a row below `RANK_RTOL` of
/// the network size, hands the point to the host). Differs on purpose from
/// the f64 reference's [`taut_core::saturation::decomp::RANK_RTOL`] (1e-9):
/// f32 rounds at ~6e-8, so the kernel keeps only points at least ~1000× away
/// from rank deficiency and lets the host decide the others in f64.
pub const RANK_RTOL: f32 = 1e-4;
/// Relative size below which a facet normal or its support `h` counts as
/// vanishing (`s_inf_facets`); twin of the exact-arithmetic test of
/// [`taut_core::saturation::gauge`], loosened for f32 for the same reason.
pub const FACET_RTOL: f32 = 1e-5;
/// A straight tendon shorter than `LEN_RTOL` × the network size hands the
/// point to the host (`coupling`), which decides in f64 by
/// [`taut_core::model::ZERO_LENGTH_RTOL`] (1e-12) whether it is degenerate: the
/// f32 unit vector of a tendon that short has no correct digit.
pub const LEN_RTOL: f32 = 1e-4;

/// The records of the network stream `cfg` (module docs): words per record
/// and the word of each field. Rust twins of the prelude's constants of the
/// same names, which `geometry.wgsl` reads the stream by.
pub const NET_WORDS: u32 = 4;
pub const NET_STRUCT: u32 = 0;
pub const NET_SLOTS: u32 = 1;
pub const NET_NSLOTS: u32 = 2;
pub const NET_TERMS: u32 = 3;
pub const HEAD_WORDS: u32 = 4;
pub const HEAD_CHAINS: u32 = 0;
pub const HEAD_NODES: u32 = 1;
pub const HEAD_M: u32 = 2;
pub const HEAD_SIZE: u32 = 3;
pub const CHAIN_WORDS: u32 = 4;
pub const CHAIN_FIRST: u32 = 0;
pub const CHAIN_BARS: u32 = 1;
pub const CHAIN_BASE_SLOT: u32 = 2;
pub const NODE_WORDS: u32 = 6;
pub const NODE_KIND: u32 = 0;
pub const NODE_CHAIN: u32 = 1;
pub const NODE_BAR: u32 = 2;
pub const NODE_FRACTION: u32 = 3;
pub const NODE_SLOT_X: u32 = 4;
pub const NODE_SLOT_Y: u32 = 5;
/// Kinds of a node record.
pub const NODE_ON_BASE: u32 = 0;
pub const NODE_ON_BAR: u32 = 1;
pub const TENDON_WORDS: u32 = 5;
pub const TENDON_KIND: u32 = 0;
/// A straight tendon's first node; a pulley tendon's chain.
pub const TENDON_FROM: u32 = 1;
pub const TENDON_TO: u32 = 2;
pub const TENDON_SLOT_YIELD: u32 = 3;
pub const TENDON_SLOT_RADIUS: u32 = 4;
/// Kinds of a tendon record.
pub const TENDON_STRAIGHT: u32 = 0;
pub const TENDON_PULLEY: u32 = 1;
pub const TERM_WORDS: u32 = 3;
pub const TERM_KIND: u32 = 0;
pub const TERM_INDEX: u32 = 1;
pub const TERM_FACTOR: u32 = 2;
/// Kinds of a term: what it adds to.
pub const TERM_Q: u32 = 0;
pub const TERM_TAU: u32 = 1;
pub const TERM_SLOT: u32 = 2;

/// A WGSL constant's value, as the test compares them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WgslValue {
    U32(u32),
    F32(f32),
}

/// Every constant the shaders declare, with its Rust value (see above; the
/// table's `T_*` offsets and `FLAG_HOST` live in [`super::table`]).
pub const WGSL_CONSTANTS: &[(&str, WgslValue)] = {
    use WgslValue::{F32, U32};
    &[
        ("MAX_N", U32(MAX_N as u32)),
        ("MAX_SLOTS", U32(MAX_SLOTS as u32)),
        ("MAX_AXES", U32(MAX_AXES as u32)),
        ("WG", U32(WG)),
        ("STATUS_OK", U32(STATUS_OK)),
        ("STATUS_CPU", U32(STATUS_CPU)),
        ("T_FLAG", U32(T_FLAG)),
        ("T_NF", U32(T_NF)),
        ("T_FY_MIN", U32(T_FY_MIN)),
        ("T_K1", U32(T_K1)),
        ("T_K2", U32(T_K2)),
        ("T_HEAD", U32(T_HEAD)),
        ("FLAG_HOST", F32(FLAG_HOST)),
        ("RULE_BELOW_ONE", U32(RULE_BELOW_ONE)),
        ("RULE_POSITIVE", U32(RULE_POSITIVE)),
        ("RULE_AT_LEAST_ONE", U32(RULE_AT_LEAST_ONE)),
        ("RULE_NEVER", U32(RULE_NEVER)),
        ("BIG", F32(BIG)),
        ("RANK_RTOL", F32(RANK_RTOL)),
        ("FACET_RTOL", F32(FACET_RTOL)),
        ("LEN_RTOL", F32(LEN_RTOL)),
        ("NET_WORDS", U32(NET_WORDS)),
        ("NET_STRUCT", U32(NET_STRUCT)),
        ("NET_SLOTS", U32(NET_SLOTS)),
        ("NET_NSLOTS", U32(NET_NSLOTS)),
        ("NET_TERMS", U32(NET_TERMS)),
        ("HEAD_WORDS", U32(HEAD_WORDS)),
        ("HEAD_CHAINS", U32(HEAD_CHAINS)),
        ("HEAD_NODES", U32(HEAD_NODES)),
        ("HEAD_M", U32(HEAD_M)),
        ("HEAD_SIZE", U32(HEAD_SIZE)),
        ("CHAIN_WORDS", U32(CHAIN_WORDS)),
        ("CHAIN_FIRST", U32(CHAIN_FIRST)),
        ("CHAIN_BARS", U32(CHAIN_BARS)),
        ("CHAIN_BASE_SLOT", U32(CHAIN_BASE_SLOT)),
        ("NODE_WORDS", U32(NODE_WORDS)),
        ("NODE_KIND", U32(NODE_KIND)),
        ("NODE_CHAIN", U32(NODE_CHAIN)),
        ("NODE_BAR", U32(NODE_BAR)),
        ("NODE_FRACTION", U32(NODE_FRACTION)),
        ("NODE_SLOT_X", U32(NODE_SLOT_X)),
        ("NODE_SLOT_Y", U32(NODE_SLOT_Y)),
        ("NODE_ON_BASE", U32(NODE_ON_BASE)),
        ("NODE_ON_BAR", U32(NODE_ON_BAR)),
        ("TENDON_WORDS", U32(TENDON_WORDS)),
        ("TENDON_KIND", U32(TENDON_KIND)),
        ("TENDON_FROM", U32(TENDON_FROM)),
        ("TENDON_TO", U32(TENDON_TO)),
        ("TENDON_SLOT_YIELD", U32(TENDON_SLOT_YIELD)),
        ("TENDON_SLOT_RADIUS", U32(TENDON_SLOT_RADIUS)),
        ("TENDON_STRAIGHT", U32(TENDON_STRAIGHT)),
        ("TENDON_PULLEY", U32(TENDON_PULLEY)),
        ("TERM_WORDS", U32(TERM_WORDS)),
        ("TERM_KIND", U32(TERM_KIND)),
        ("TERM_INDEX", U32(TERM_INDEX)),
        ("TERM_FACTOR", U32(TERM_FACTOR)),
        ("TERM_Q", U32(TERM_Q)),
        ("TERM_TAU", U32(TERM_TAU)),
        ("TERM_SLOT", U32(TERM_SLOT)),
    ]
};

/// The WGSL every shader starts with: one `const` per entry of
/// [`WGSL_CONSTANTS`], generated from the Rust values, so no shader
/// declares its own copy (`@workgroup_size(WG)` included).
pub fn wgsl_prelude() -> String {
    let mut s = String::from(
        "// Generated from engine::gpu::encode::wgsl_constants (the Rust values); not in the file.\n",
    );
    for (name, v) in wgsl_constants() {
        match v {
            WgslValue::U32(u) => s.push_str(&format!("const {name}: u32 = {u}u;\n")),
            // Rust's shortest round-trip text, which WGSL reads as the same f32
            WgslValue::F32(f) => s.push_str(&format!("const {name}: f32 = {f:?};\n")),
        }
    }
    s
}

/// Every WGSL constant: [`WGSL_CONSTANTS`], then those of the metric
/// registry — `M_NAME` per metric with a WGSL twin (its code: its registry
/// position, the bit of `PointHeader::metrics`) and the masks `NEED_LS`,
/// `NEED_BOX`, `NEED_TAU` of the codes whose twins read the least-squares
/// loop, the box terms and `‖τ‖∞`.
pub fn wgsl_constants() -> Vec<(String, WgslValue)> {
    let mut c: Vec<(String, WgslValue)> = WGSL_CONSTANTS
        .iter()
        .map(|(n, v)| (n.to_string(), *v))
        .collect();
    let (mut ls, mut boxed, mut tau) = (0u32, 0u32, 0u32);
    for m in taut_core::metric::Metric::all() {
        let Some(code) = metric_code(m) else { continue };
        c.push((
            format!("M_{}", m.name().to_uppercase()),
            WgslValue::U32(code),
        ));
        let needs = m.needs();
        ls |= u32::from(needs.s_ls || needs.ls_rows) << code;
        boxed |= u32::from(needs.torque_box) << code;
        tau |= u32::from(needs.tau_norm) << code;
    }
    c.push(("NEED_LS".into(), WgslValue::U32(ls)));
    c.push(("NEED_BOX".into(), WgslValue::U32(boxed)));
    c.push(("NEED_TAU".into(), WgslValue::U32(tau)));
    c
}

/// What a kernel calls to get the metric section appended (the points kernel).
const METRICS_HOOK: &str = "write_metrics(";

/// The metric section of the points kernel: each registered metric's WGSL
/// twin (`shaders/metrics/NAME.wgsl`) and `write_metrics`, generated from
/// the registry, which writes each of them through `write_metric`.
pub fn wgsl_metrics() -> String {
    let mut s = String::from(
        "\n// Generated from the metric registry (taut_core::metric); not in the file.\n",
    );
    let mut calls = String::new();
    for m in taut_core::metric::Metric::all() {
        if let Some(w) = m.def().wgsl() {
            s.push_str(w);
            s.push('\n');
            calls.push_str(&format!(
                "    write_metric(M_{}, p, metric_{}(pt));\n",
                m.name().to_uppercase(),
                m.name()
            ));
        }
    }
    s.push_str(
        "// Rust twin: the per-metric loop of engine::line::for_each_line (each metric's eval_line).\n",
    );
    s.push_str(&format!(
        "fn write_metrics(p: u32, pt: PointValues) {{\n{calls}}}\n"
    ));
    s
}

/// A shader file's text behind [`wgsl_prelude`] (and, for the kernel that
/// calls `write_metrics`, followed by [`wgsl_metrics`]): what the device compiles.
pub fn wgsl_source(file_text: &str) -> String {
    let mut s = wgsl_prelude() + file_text;
    if file_text.contains(METRICS_HOOK) {
        s.push_str(&wgsl_metrics());
    }
    s
}

/// The rule code of `reduce.wgsl`'s `feasible` (twin of [`FeasibleRule::test`]).
pub fn rule_code(r: FeasibleRule) -> u32 {
    match r {
        FeasibleRule::BelowOne => RULE_BELOW_ONE,
        FeasibleRule::Positive => RULE_POSITIVE,
        FeasibleRule::AtLeastOne => RULE_AT_LEAST_ONE,
        FeasibleRule::Never => RULE_NEVER,
    }
}

/// The uniform of `geometry.wgsl` (`struct GeoHeader`), pass 1 on the device.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GeoHeader {
    pub count: u32,
    pub ngeo: u32,
    pub naxes: u32,
    pub n: u32,
    pub net_axis: u32,
    pub groups_x: u32,
    pub metrics: u32,
    pub nnets: u32,
    pub start_digits: [[u32; 4]; 2],
    pub dims: [[u32; 4]; 2],
    pub value_off: [[u32; 4]; 2],
    pub axis_pos: [[u32; 4]; 2],
    pub box_center: [f32; 4],
    pub box_half: [f32; 4],
    pub q0: [f32; 4],
    pub tau0: [f32; 4],
    pub lay: TableLayout,
}

/// The uniform of `points.wgsl` (`struct PointHeader`), pass 2.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PointHeader {
    pub chunk_len: u32,
    pub groups_x: u32,
    pub metrics: u32,
    pub nmetrics: u32,
    pub r0: u32,
    pub t_count: u32,
    pub by_geometry: u32,
    pub _pad0: u32,
    pub tdims: [[u32; 4]; 2],
    pub toff: [[u32; 4]; 2],
    pub lay: TableLayout,
}

/// The uniform of `reduce.wgsl` (`struct RunHeader`), 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct RunHeader {
    pub chunk_len: u32,
    pub run_len: u32,
    pub first_len: u32,
    pub nruns: u32,
    pub slot: u32,
    pub rule: u32,
    pub groups_x: u32,
    pub _pad: u32,
}

/// One run aggregate written by `reduce.wgsl` (`struct RunAgg`), 32 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct RunAgg {
    pub points: u32,
    pub numeric: u32,
    pub feasible: u32,
    pub _pad: u32,
    pub sum: f32,
    pub min_v: f32,
    pub max_v: f32,
    pub _pad2: f32,
}

/// The metric code of `points.wgsl` (bit position in `PointHeader::metrics`);
/// `None` for a metric the kernel does not compute ([`encode`] refuses such
/// studies, which then run on the CPU; every metric has one today).
pub fn metric_code(m: Metric) -> Option<u32> {
    m.def().wgsl().map(|_| m.index() as u32)
}

/// A study packed for the GPU.
#[derive(Clone, Debug)]
pub struct Encoded {
    /// Network structure for pass 1 on the device (empty when the host computes the table).
    pub cfg: Vec<u32>,
    /// Axis values (internal order), then, for pass 1 on the device, each network's slots.
    pub data: Vec<f32>,
    /// Header fields that do not change per dispatch.
    pub geo: GeoHeader,
    pub pts: PointHeader,
    pub layout: TableLayout,
    /// Points per geometry (`T`).
    pub t_count: u64,
    /// `Ok` when pass 1 runs on the device; else why the host computes the table.
    pub device_pass1: Result<(), String>,
    /// Output slot of each metric of `study.evaluated()`.
    pub slot_of: Vec<u32>,
}

/// Where each slot of one network lives, and the slots each [`Param`] drives.
struct Slots {
    values: Vec<f32>,
    chain_base: Vec<usize>,
    node: Vec<usize>,
    tendon_yield: Vec<usize>,
    tendon_radius: Vec<usize>,
}

/// WGSL twin: `slot_at` and the `slots` array of `shaders/geometry.wgsl`.
fn slots_of(net: &Network) -> Slots {
    let mut s = Slots {
        values: Vec::new(),
        chain_base: Vec::new(),
        node: Vec::new(),
        tendon_yield: Vec::new(),
        tendon_radius: Vec::new(),
    };
    for c in &net.chains {
        s.chain_base.push(s.values.len());
        s.values.push(c.base[0] as f32);
        s.values.push(c.base[1] as f32);
        s.values.extend(c.bars.iter().map(|b| b.length as f32));
    }
    for nd in &net.nodes {
        s.node.push(s.values.len());
        match nd.at {
            NodeAt::Base { x, y } => s.values.extend([x as f32, y as f32]),
            NodeAt::Bar { along, across, .. } => {
                let a = match along {
                    Along::Metres(v) | Along::Fraction(v) => v,
                };
                s.values.extend([a as f32, across as f32]);
            }
        }
    }
    for t in &net.tendons {
        s.tendon_yield.push(s.values.len());
        s.values.push(t.yield_force as f32);
        s.tendon_radius.push(s.values.len());
        if let TendonKind::Pulley { radii, .. } = &t.kind {
            s.values.extend(radii.iter().map(|r| *r as f32));
        }
    }
    s
}

/// The slots a parameter sets, with the sign each receives, mirroring
/// [`Param::apply`]; `None` for parameters the kernel does not model
/// (com, mass: they do not change `G`, but validation could reject them).
fn param_slots(net: &Network, s: &Slots, p: Param) -> Option<Vec<(usize, f32)>> {
    Some(match p {
        Param::BarLength(c, b) => vec![(s.chain_base[c] + 2 + b, 1.0)],
        Param::BarCom(..) | Param::BarMass(..) => return None,
        Param::NodeX(i) => vec![(s.node[i], 1.0)],
        Param::NodeY(i) => vec![(s.node[i] + 1, 1.0)],
        Param::ChainX(c) => vec![(s.chain_base[c], 1.0)],
        Param::ChainY(c) => vec![(s.chain_base[c] + 1, 1.0)],
        Param::TendonYield(j) => vec![(s.tendon_yield[j], 1.0)],
        Param::AllYields => s.tendon_yield.iter().map(|&k| (k, 1.0)).collect(),
        Param::TendonRadius(j) => match &net.tendons[j].kind {
            TendonKind::Pulley { radii, .. } => radii
                .iter()
                .enumerate()
                .filter(|(_, r)| **r != 0.0)
                .map(|(k, r)| (s.tendon_radius[j] + k, r.signum() as f32))
                .collect(),
            TendonKind::Straight { .. } => return None,
        },
        Param::TendonRadiusAt(j, k) => vec![(s.tendon_radius[j] + k, 1.0)],
        // 3-D parameters: `encode` refuses 3-D networks before asking.
        Param::Bar3Length(_)
        | Param::Bar3Com(_)
        | Param::Bar3Mass(_)
        | Param::Pivot(..)
        | Param::Node3(..)
        | Param::TendonMin(_) => return None,
    })
}

/// Appends network `ni`'s structure (chains, nodes, tendons, the terms its
/// axes drive) to `cfg` and its numbers to `data`; fills its 4-word entry
/// at the head of `cfg`.
fn encode_network(
    study: &Study,
    ni: usize,
    net: &taut_core::model::Network,
    cfg: &mut Vec<u32>,
    data: &mut Vec<f32>,
) -> Result<(), String> {
    if net.m() > MAX_M {
        return Err(format!(
            "network `{}` has m = {} tendons (pass 1 on the device handles m ≤ {MAX_M})",
            net.name,
            net.m()
        ));
    }
    let s = slots_of(net);
    if s.values.len() > MAX_SLOTS {
        return Err(format!(
            "network `{}` has {} numbers (pass 1 on the device holds ≤ {MAX_SLOTS})",
            net.name,
            s.values.len()
        ));
    }
    let struct_off = cfg.len() as u32;
    let offs = net.chain_offsets();
    let mut head = [0; HEAD_WORDS as usize];
    head[HEAD_CHAINS as usize] = net.chains.len() as u32;
    head[HEAD_NODES as usize] = net.nodes.len() as u32;
    head[HEAD_M as usize] = net.m() as u32;
    head[HEAD_SIZE as usize] = (net.size() as f32).to_bits();
    cfg.extend(head);
    for (c, ch) in net.chains.iter().enumerate() {
        let mut r = [0; CHAIN_WORDS as usize];
        r[CHAIN_FIRST as usize] = offs[c] as u32;
        r[CHAIN_BARS as usize] = ch.bars.len() as u32;
        r[CHAIN_BASE_SLOT as usize] = s.chain_base[c] as u32;
        cfg.extend(r);
    }
    for (i, nd) in net.nodes.iter().enumerate() {
        let mut r = [0; NODE_WORDS as usize];
        if let NodeAt::Bar {
            chain, bar, along, ..
        } = nd.at
        {
            r[NODE_KIND as usize] = NODE_ON_BAR;
            r[NODE_CHAIN as usize] = chain as u32;
            r[NODE_BAR as usize] = bar as u32;
            r[NODE_FRACTION as usize] = u32::from(matches!(along, Along::Fraction(_)));
        } else {
            r[NODE_KIND as usize] = NODE_ON_BASE;
        }
        r[NODE_SLOT_X as usize] = s.node[i] as u32;
        r[NODE_SLOT_Y as usize] = s.node[i] as u32 + 1;
        cfg.extend(r);
    }
    for (j, t) in net.tendons.iter().enumerate() {
        let mut r = [0; TENDON_WORDS as usize];
        match &t.kind {
            TendonKind::Straight { from, to } => {
                r[TENDON_KIND as usize] = TENDON_STRAIGHT;
                r[TENDON_FROM as usize] = *from as u32;
                r[TENDON_TO as usize] = *to as u32;
            }
            TendonKind::Pulley { chain, .. } => {
                r[TENDON_KIND as usize] = TENDON_PULLEY;
                r[TENDON_FROM as usize] = *chain as u32;
            }
        }
        r[TENDON_SLOT_YIELD as usize] = s.tendon_yield[j] as u32;
        r[TENDON_SLOT_RADIUS as usize] = s.tendon_radius[j] as u32;
        cfg.extend(r);
    }
    // terms
    let terms_off = cfg.len() as u32;
    let mut set_by: Vec<Option<Param>> = vec![None; s.values.len()];
    for terms in &study.terms[ni] {
        cfg.push(0);
        let count_at = cfg.len() - 1;
        let mut count = 0;
        for t in terms {
            let entries: Vec<(u32, u32, f32)> = match t.target {
                Target::Q(k) => vec![(TERM_Q, k as u32, t.factor as f32)],
                Target::Tau(k) => vec![(TERM_TAU, k as u32, t.factor as f32)],
                Target::TurnZ(_) => unreachable!("3-D networks are refused above"),
                Target::Param(p) => {
                    let slots = param_slots(net, &s, p).ok_or_else(|| {
                        format!("parameter {p:?} is not modelled by pass 1 on the device")
                    })?;
                    for &(k, _) in &slots {
                        // Two different parameters on one number: the CPU applies
                        // them in order, the kernel would add them.
                        if set_by[k].is_some_and(|q| q != p) {
                            return Err(format!("two parameters drive the same number ({p:?})"));
                        }
                        set_by[k] = Some(p);
                    }
                    slots
                        .into_iter()
                        .map(|(k, sign)| (TERM_SLOT, k as u32, sign * t.factor as f32))
                        .collect()
                }
            };
            for (kind, index, f) in entries {
                let mut r = [0; TERM_WORDS as usize];
                r[TERM_KIND as usize] = kind;
                r[TERM_INDEX as usize] = index;
                r[TERM_FACTOR as usize] = f.to_bits();
                cfg.extend(r);
                count += 1;
            }
        }
        cfg[count_at] = count;
    }
    let dir = NET_WORDS as usize * ni;
    cfg[dir + NET_STRUCT as usize] = struct_off;
    cfg[dir + NET_SLOTS as usize] = data.len() as u32;
    cfg[dir + NET_NSLOTS as usize] = s.values.len() as u32;
    cfg[dir + NET_TERMS as usize] = terms_off;
    data.extend(s.values);
    Ok(())
}

/// Packs `study`, or says why the GPU engine cannot evaluate it.
pub fn encode(study: &Study) -> Result<Encoded, String> {
    let codes: Vec<u32> = match study
        .evaluated()
        .iter()
        .map(|m| metric_code(*m).ok_or(*m))
        .collect()
    {
        Ok(c) => c,
        Err(m) => return Err(format!("the GPU kernel has no `{}`", m.name())),
    };
    if study.axes.len() > MAX_AXES {
        return Err(format!(
            "{} axes (the GPU kernel handles ≤ {MAX_AXES})",
            study.axes.len()
        ));
    }
    let layout = TableLayout::of(study)?;
    let t_count = points_per_geometry(study);
    if t_count > (u32::MAX / 2) as u64 {
        return Err(format!(
            "{t_count} points per geometry (the GPU kernel handles < 2³¹)"
        ));
    }
    let order = study.internal_order();
    let ngeo = order.len() - layout.nt as usize;
    let mut data: Vec<f32> = Vec::new();
    let mut value_off = [0u32; MAX_AXES];
    for (k, &a) in order.iter().enumerate() {
        value_off[k] = data.len() as u32;
        let values = &study.axes[a].internal;
        if k >= ngeo {
            if let Some(v) = values.iter().find(|v| v.abs() > F32_MAX_INPUT) {
                return Err(format!(
                    "axis `{}`: value {v:e} is beyond the f32 kernel's safe range (|x| ≤ {F32_MAX_INPUT:e})",
                    study.axes[a].name
                ));
            }
        }
        data.extend(values.iter().map(|v| *v as f32));
    }
    let mut cfg: Vec<u32> = vec![0; NET_WORDS as usize * study.networks.len()];
    let axis_words = data.len();
    let device_pass1 = encode_networks(study, &mut cfg, &mut data);
    if device_pass1.is_err() {
        if let Some(why) = super::table::host_table_too_costly(study) {
            return Err(why);
        }
        cfg.clear();
        data.truncate(axis_words);
    }
    let mask: u32 = codes.iter().map(|c| 1u32 << c).fold(0, |a, b| a | b);
    let slot_of = codes
        .iter()
        .map(|c| (mask & ((1u32 << c) - 1)).count_ones())
        .collect();
    let n = study.n;
    let mut geo = GeoHeader {
        ngeo: ngeo as u32,
        naxes: study.axes.len() as u32,
        n: n as u32,
        net_axis: order
            .iter()
            .position(|&a| study.axes[a].class == AxisClass::Network)
            .map(|p| p as u32)
            .unwrap_or(u32::MAX),
        metrics: mask,
        nnets: study.networks.len() as u32,
        lay: layout,
        ..Default::default()
    };
    let mut pts = PointHeader {
        metrics: mask,
        nmetrics: codes.len() as u32,
        t_count: t_count as u32,
        lay: layout,
        ..Default::default()
    };
    for (k, &a) in order.iter().enumerate() {
        geo.dims[k / 4][k % 4] = study.axes[a].len() as u32;
        geo.value_off[k / 4][k % 4] = value_off[k];
        geo.axis_pos[a / 4][a % 4] = k as u32;
        if k >= ngeo {
            let t = k - ngeo;
            pts.tdims[t / 4][t % 4] = study.axes[a].len() as u32;
            pts.toff[t / 4][t % 4] = value_off[k];
        }
    }
    if device_pass1.is_ok() {
        for k in 0..n {
            geo.q0[k] = study.q0[k] as f32;
            geo.tau0[k] = study.tau0[k] as f32;
            if let Some(b) = &study.torque_box {
                geo.box_center[k] = b.center[k] as f32;
                geo.box_half[k] = b.half[k] as f32;
            }
        }
    }
    Ok(Encoded {
        cfg,
        data,
        geo,
        pts,
        layout,
        t_count,
        device_pass1,
        slot_of,
    })
}

/// The networks as data for pass 1 on the device (`cfg`, and their slots
/// appended to `data`), or why the device cannot model them (the host then
/// computes the table in f64).
fn encode_networks(study: &Study, cfg: &mut Vec<u32>, data: &mut Vec<f32>) -> Result<(), String> {
    if let Some(net) = study.networks.iter().find(|n| n.planar().is_none()) {
        return Err(format!(
            "network `{}` is {}; pass 1 on the device models planar chains only",
            net.name(),
            net.kind()
        ));
    }
    if study.gravity.is_some() {
        return Err("`gravity`: the host computes each geometry's g(q)".into());
    }
    let n = study.n;
    if n > MAX_N {
        return Err(format!(
            "n = {n} coordinates (pass 1 on the device handles n ≤ {MAX_N})"
        ));
    }
    for (ni, net) in study.networks.iter().enumerate() {
        let net = net.planar().expect("3-D networks are refused above");
        encode_network(study, ni, net, cfg, data)?;
    }
    check_f32_range(study, data)
}

/// Largest magnitude of a number the f32 kernel is given. Within it the
/// kernel's largest products (an `(n−1)`-cofactor of `Ĝ = G D⁻¹` for n = 4:
/// `(1e6 · 1e6)³ = 1e36`) stay below f32's overflow at 3.4·10³⁸; the f64
/// CPU engine accepts the whole guarded range (`numeric::MAX_MAGNITUDE`).
pub const F32_MAX_INPUT: f64 = 1e6;

/// Smallest yield force the f32 kernel is given (`2/f_y ≤ 2·10⁶`).
pub const F32_MIN_YIELD: f64 = 1e-6;

/// Refuses a study whose numbers the f32 kernel cannot hold safely (the
/// caller then runs the CPU engine): every geometry number, yield, axis
/// value, axis value × binding factor, `q`, `tau` and torque-box entry.
fn check_f32_range(study: &Study, data: &[f32]) -> Result<(), String> {
    let beyond = |what: &str, v: f64| {
        format!("{what} = {v:e} is beyond the f32 kernel's safe range (|x| ≤ {F32_MAX_INPUT:e})")
    };
    if let Some(v) = data.iter().find(|v| f64::from(v.abs()) > F32_MAX_INPUT) {
        return Err(beyond("a network or axis number", f64::from(*v)));
    }
    for net in &study.networks {
        if let Some(fy) = net.yields().into_iter().find(|f| *f < F32_MIN_YIELD) {
            return Err(format!(
                "network `{}`: yield {fy:e} N is below the f32 kernel's smallest ({F32_MIN_YIELD:e})",
                net.name()
            ));
        }
    }
    for terms in &study.terms {
        for (a, axis_terms) in terms.iter().enumerate() {
            let max = study.axes[a]
                .internal
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            for t in axis_terms {
                if (t.factor * max).abs() > F32_MAX_INPUT {
                    return Err(beyond(
                        &format!("axis `{}`: factor × value", study.axes[a].name),
                        t.factor * max,
                    ));
                }
            }
        }
    }
    let boxed = study
        .torque_box
        .iter()
        .flat_map(|b| b.center.iter().zip(&b.half).map(|(c, h)| c.abs() + h));
    for (what, v) in study
        .q0
        .iter()
        .map(|v| ("q", *v))
        .chain(study.tau0.iter().map(|v| ("tau", *v)))
        .chain(boxed.map(|v| ("torque_box", v)))
    {
        if v.abs() > F32_MAX_INPUT {
            return Err(beyond(what, v));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel's slot semantics (bound slots start from 0, then
    /// `+= sign·factor·value`) give the same network as `Param::apply`.
    #[test]
    fn param_slots_mirror_param_apply() {
        let mut net = taut_core::model::builtin::by_name("two-link-pulley").unwrap();
        net.tendons[0].kind = TendonKind::Pulley {
            chain: 0,
            radii: vec![0.1, -0.05],
        };
        let s = slots_of(&net);
        for name in Param::all_names(&net) {
            let p = Param::resolve(&net, &name).unwrap();
            let Some(slots) = param_slots(&net, &s, p) else {
                continue;
            };
            let v = 0.37;
            let mut expect = net.clone();
            p.apply(&mut expect, v);
            let mut vals = s.values.clone();
            for &(k, _) in &slots {
                vals[k] = 0.0;
            }
            for &(k, sign) in &slots {
                vals[k] += sign * v as f32;
            }
            assert_eq!(vals, slots_of(&expect).values, "{name}");
        }
    }
}
