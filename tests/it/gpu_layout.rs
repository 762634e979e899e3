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

/// A WGSL type written as Rust writes the type of the same bytes: `u32`,
/// `vec4<f32>` → `[f32; 4]`, `array<vec4<u32>, 2>` → `[[u32; 4]; 2]`, a
/// struct by its name.
fn rust_text(m: &naga::Module, ty: naga::Handle<naga::Type>) -> String {
    use naga::TypeInner as T;
    let scalar = |s: &naga::Scalar| match (s.kind, s.width) {
        (naga::ScalarKind::Uint, 4) => "u32",
        (naga::ScalarKind::Sint, 4) => "i32",
        (naga::ScalarKind::Float, 4) => "f32",
        other => panic!("a member of scalar type {other:?}"),
    };
    match &m.types[ty].inner {
        T::Scalar(s) => scalar(s).to_string(),
        T::Vector { size, scalar: s } => format!("[{}; {}]", scalar(s), *size as u8),
        T::Array {
            base,
            size: naga::ArraySize::Constant(n),
            ..
        } => format!("[{}; {n}]", rust_text(m, *base)),
        T::Struct { .. } => m.types[ty].name.clone().unwrap_or_default(),
        other => panic!("a member of type {other:?}"),
    }
}

/// (member name, offset, type as [`rust_text`] writes it) of the WGSL
/// struct `name`, and its size.
fn layout(m: &naga::Module, name: &str) -> (Vec<(String, u32, String)>, u32) {
    let mut lay = naga::proc::Layouter::default();
    lay.update(m.to_ctx()).unwrap();
    for (h, ty) in m.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                let _ = &lay[h];
                return (
                    members
                        .iter()
                        .map(|mm| {
                            (
                                mm.name.clone().unwrap_or_default(),
                                mm.offset,
                                rust_text(m, mm.ty),
                            )
                        })
                        .collect(),
                    *span,
                );
            }
        }
    }
    panic!("no struct {name}")
}

/// The type of a field, from an accessor, as Rust names it (a struct by
/// its last path segment, `TableLayout` as the shaders name it: `Layout`).
fn rust_type<S, F>(_: fn(&S) -> &F) -> String {
    let full = std::any::type_name::<F>();
    let short = full.rsplit("::").next().unwrap_or(full);
    let short = if full.contains("::") && !full.starts_with('[') {
        short
    } else {
        full
    };
    short.replace("TableLayout", "Layout")
}

/// Size, member names, offsets and member types of the WGSL struct
/// `$wgsl` equal those of the Rust struct `$rust` field by field.
macro_rules! check {
    ($m:expr, $wgsl:expr, $rust:ty, [$($field:ident),*]) => {{
        let (members, size) = layout($m, $wgsl);
        assert_eq!(size as usize, std::mem::size_of::<$rust>(), "size of {}", $wgsl);
        let rust: Vec<(String, u32, String)> = vec![$((
            stringify!($field).to_string(),
            std::mem::offset_of!($rust, $field) as u32,
            rust_type(|s: &$rust| &s.$field),
        )),*];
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

/// The bind-group layouts are read off the shaders (naga's reflection of
/// each `var<uniform>` / `var<storage, …>`): the three kernels' bindings in
/// order, and a shader whose bindings leave a gap or use another group is
/// refused with its reason.
#[test]
fn bind_group_layouts_come_from_the_shaders() {
    use taut::engine::gpu::{bindings, encode::wgsl_source};
    use wgpu::BufferBindingType as B;
    let (u, r, w) = (
        B::Uniform,
        B::Storage { read_only: true },
        B::Storage { read_only: false },
    );
    assert_eq!(bindings(&wgsl_source(GEOMETRY_WGSL)).unwrap(), [u, r, r, w]);
    assert_eq!(
        bindings(&wgsl_source(POINTS_WGSL)).unwrap(),
        [u, r, r, w, w, w]
    );
    assert_eq!(bindings(&wgsl_source(REDUCE_WGSL)).unwrap(), [u, r, r, w]);
    let gap = "@group(0) @binding(0) var<storage, read> a: array<u32>;\n\
               @group(0) @binding(2) var<storage, read_write> b: array<u32>;\n\
               @compute @workgroup_size(1) fn main() { b[0] = a[0]; }";
    assert!(bindings(gap).unwrap_err().contains("[0, 2]"));
    let group = "@group(1) @binding(0) var<storage, read> a: array<u32>;\n\
                 @compute @workgroup_size(1) fn main() { let x = a[0]; }";
    assert!(bindings(group).unwrap_err().contains("group 1"));
}
