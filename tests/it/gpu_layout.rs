//! CPU-only checks of the WGSL kernels: naga parses and validates them, and
//! every struct that crosses to the GPU has the Rust layout (size and field
//! offsets) the shader expects.

use taut::engine::gpu::encode::{GeoHeader, PointHeader, RunAgg, RunHeader};
use taut::engine::gpu::table::TableLayout;
use taut::engine::gpu::{GEOMETRY_WGSL, POINTS_WGSL, REDUCE_WGSL, SHADERS};

/// A shader file as the device compiles it (the generated prelude first).
fn module(file_text: &str) -> naga::Module {
    let src = &taut::engine::gpu::encode::wgsl_source(file_text);
    parse(src)
}

fn parse(src: &str) -> naga::Module {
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
fn kernels_parse_and_structs_match_the_wgsl_layout() {
    let geo = module(GEOMETRY_WGSL);
    check!(
        &geo,
        "GeoHeader",
        GeoHeader,
        [
            count,
            ngeo,
            naxes,
            n,
            net_axis,
            groups_x,
            metrics,
            nnets,
            start_digits,
            dims,
            value_off,
            axis_pos,
            box_center,
            box_half,
            q0,
            tau0,
            lay
        ]
    );
    let pts = module(POINTS_WGSL);
    check!(
        &pts,
        "PointHeader",
        PointHeader,
        [
            chunk_len,
            groups_x,
            metrics,
            nmetrics,
            r0,
            t_count,
            by_geometry,
            _pad0,
            tdims,
            toff,
            lay
        ]
    );
    for m in [&geo, &pts] {
        check!(
            m,
            "Layout",
            TableLayout,
            [stride, nt, n, m_max, ls_at, facet_at, facet_row, boxed]
        );
    }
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

/// The `const` declarations of a WGSL module with their values.
fn wgsl_constants(m: &naga::Module) -> Vec<(String, taut::engine::gpu::encode::WgslValue)> {
    use taut::engine::gpu::encode::WgslValue;
    m.constants
        .iter()
        .map(|(_, c)| {
            let name = c.name.clone().expect("named const");
            let v = match m.global_expressions[c.init] {
                naga::Expression::Literal(naga::Literal::U32(v)) => WgslValue::U32(v),
                naga::Expression::Literal(naga::Literal::F32(v)) => WgslValue::F32(v),
                ref e => panic!("const {name}: not a u32/f32 literal: {e:?}"),
            };
            (name, v)
        })
        .collect()
}

/// One source of truth: the shaders' constants are the generated prelude's,
/// which parses to exactly `encode::WGSL_CONSTANTS` (name, type and value,
/// the f32 text round-tripping); no shader file declares a constant of its
/// own (nor a literal workgroup size).
#[test]
fn wgsl_constants_equal_their_rust_twins() {
    use taut::engine::gpu::encode::wgsl_prelude;
    let prelude = parse(&wgsl_prelude());
    let got = wgsl_constants(&prelude);
    let want = taut::engine::gpu::encode::wgsl_constants();
    assert_eq!(
        got, want,
        "the prelude's constants are not encode::WGSL_CONSTANTS"
    );
    for (file, src) in SHADERS {
        for l in src.lines() {
            let l = l.trim_start();
            assert!(
                !l.starts_with("const "),
                "{file}: declares `{l}`; constants come from encode::WGSL_CONSTANTS"
            );
            if let Some(rest) = l.split("@workgroup_size(").nth(1) {
                assert!(
                    !rest.starts_with(|c: char| c.is_ascii_digit()),
                    "{file}: a literal workgroup size `{l}`; write @workgroup_size(WG)"
                );
            }
        }
        // the whole module (prelude + file) still validates
        let _ = module(src);
    }
    // the metric codes the host uses are the constants above
    use taut::engine::gpu::encode::metric_code;
    use taut::study::Metric;
    let on_gpu: Vec<Metric> = Metric::all()
        .filter(|m| metric_code(*m).is_some())
        .collect();
    let codes: std::collections::BTreeSet<u32> =
        on_gpu.iter().filter_map(|m| metric_code(*m)).collect();
    assert_eq!(codes.len(), on_gpu.len(), "metric codes are distinct");
    assert!(
        codes.iter().all(|c| *c < 32),
        "codes are bits of a u32 mask"
    );
    // Every metric has its kernel twin, and the points kernel calls it.
    assert_eq!(on_gpu.len(), Metric::all().len());
    let points = taut::engine::gpu::encode::wgsl_source(POINTS_WGSL);
    for m in &on_gpu {
        let call = format!(
            "write_metric(M_{}, p, metric_{}(pt));",
            m.name().to_uppercase(),
            m.name()
        );
        assert!(
            points.contains(&call),
            "the points kernel does not write `{m}`"
        );
    }
}

/// Every WGSL function says which Rust function it mirrors (or that it has
/// none), in the comment just above it.
#[test]
fn every_wgsl_function_names_its_rust_twin() {
    let metrics: Vec<(String, &str)> = taut::metric::Metric::all()
        .filter_map(|m| {
            m.def()
                .wgsl()
                .map(|w| (format!("metrics/{}.wgsl", m.name()), w))
        })
        .collect();
    let generated = taut::engine::gpu::encode::wgsl_metrics();
    let all = SHADERS
        .iter()
        .map(|(f, s)| (f.to_string(), *s))
        .chain(metrics.iter().map(|(f, s)| (f.clone(), *s)))
        .chain([("generated metric section".to_string(), generated.as_str())]);
    for (file, src) in all {
        let lines: Vec<&str> = src.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            if !l.starts_with("fn ") {
                continue;
            }
            let mut comment = String::new();
            for p in lines[..i].iter().rev() {
                let p = p.trim();
                if p.starts_with("//") {
                    comment.push_str(p);
                } else if !p.starts_with('@') {
                    break;
                }
            }
            assert!(
                comment.contains("Rust twin"),
                "{file}: `{l}` has no `Rust twin:` comment above it"
            );
        }
    }
}
