//! CPU-only checks of the WGSL kernels: naga parses and validates them, and
//! every struct that crosses to the GPU has the Rust layout (size and field
//! offsets) the shader expects.

use taut::engine::gpu::encode::{Header, RunAgg, RunHeader};
use taut::engine::gpu::{REDUCE_WGSL, SATURATION_WGSL};

fn module(src: &str) -> naga::Module {
    let m =
        naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&m)
    .unwrap_or_else(|e| panic!("{e:?}"));
    m
}

/// (member name, offset) of the WGSL struct `name`, and its size.
fn layout(m: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let mut lay = naga::proc::Layouter::default();
    lay.update(m.to_ctx()).unwrap();
    for (h, ty) in m.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                let _ = &lay[h];
                return (
                    members
                        .iter()
                        .map(|mm| (mm.name.clone().unwrap_or_default(), mm.offset))
                        .collect(),
                    *span,
                );
            }
        }
    }
    panic!("no struct {name}")
}

macro_rules! check {
    ($m:expr, $wgsl:literal, $rust:ty, [$($field:ident),*]) => {{
        let (members, size) = layout($m, $wgsl);
        assert_eq!(size as usize, std::mem::size_of::<$rust>(), "size of {}", $wgsl);
        let rust: Vec<(String, u32)> = vec![$((stringify!($field).to_string(), std::mem::offset_of!($rust, $field) as u32)),*];
        assert_eq!(members, rust, "members of {}", $wgsl);
    }};
}

#[test]
fn both_segment_lengths_of_the_kernel_validate() {
    use taut::engine::gpu::encode::{saturation_source, SEG, SEG_CPU_ADAPTER};
    for seg in [SEG, SEG_CPU_ADAPTER] {
        let src = saturation_source(seg);
        assert!(src.contains(&format!("const SEG: u32 = {seg}u;")));
        module(&src);
    }
}

#[test]
fn kernels_parse_and_structs_match_the_wgsl_layout() {
    let sat = module(SATURATION_WGSL);
    check!(
        &sat,
        "Header",
        Header,
        [
            chunk_len,
            naxes,
            n,
            net_axis,
            metrics,
            nmetrics,
            groups_x,
            nnets,
            per_inv,
            line_torque,
            _pad0,
            _pad1,
            start_digits,
            dims,
            value_off,
            axis_pos,
            box_center,
            box_half,
            q0,
            tau0
        ]
    );
    let red = module(REDUCE_WGSL);
    check!(
        &red,
        "RunHeader",
        RunHeader,
        [chunk_len, run_len, first_len, nruns, slot, rule, groups_x, _pad]
    );
    check!(
        &red,
        "RunAgg",
        RunAgg,
        [points, numeric, feasible, _pad, sum, min_v, max_v, _pad2]
    );
}
