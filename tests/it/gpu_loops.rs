//! The minimal reproduction of the wrong values that several points per
//! invocation gave on Plant 2's long tables (issue 30): a **driver** limit,
//! not a fault of taut's shaders.
//!
//! The shader below has two plain counting loops and nothing else. On a
//! hardware adapter both count to `N`. On lavapipe (Mesa's llvmpipe, the
//! CI's software Vulkan) the second stops early: gallivm gives every shader
//! function one loop budget, `LP_MAX_TGSI_LOOP_ITERATIONS` = 65 535
//! iterations *shared by all its loops* (`lp_bld_limits.h`: "Maximum
//! iterations before loop termination. Shared between every loop in a
//! TGSI shader"), and a loop that exhausts it exits silently. Three points
//! of Plant 2 per invocation ran ~3·10⁴ facet and tendon rows in all —
//! through the loops of `points.wgsl` that is past the budget, so from the
//! third point on the rows were cut short. One point per invocation keeps
//! every invocation of taut's kernels under it; the engine refuses a table
//! whose one point would not be (`points_per_invocation_budget` in the GPU
//! engine's host tables: such geometries go to the host path on a
//! software adapter).

use super::gpu::gpu;
use wgpu::util::DeviceExt;

const SHADER: &str = "
@group(0) @binding(0) var<storage, read> n: array<u32, 2>;
@group(0) @binding(1) var<storage, read_write> out: array<u32, 2>;

@compute @workgroup_size(1)
fn main() {
    var a = 0u;
    for (var i = 0u; i < n[0]; i = i + 1u) { a = a + 1u; }
    out[0] = a;
    var b = 0u;
    for (var i = 0u; i < n[1]; i = i + 1u) { b = b + 1u; }
    out[1] = b;
}
";

/// Runs [`SHADER`] with loop lengths `n` on the adapter `dev` opened, and
/// returns the two counts.
fn counts(device: &wgpu::Device, queue: &wgpu::Queue, n: [u32; 2]) -> [u32; 2] {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("loops"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let pipe = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("loops"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&n),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 8,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let read = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 8,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipe.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: output.as_entire_binding(),
            },
        ],
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipe);
        pass.set_bind_group(0, &bg, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    enc.copy_buffer_to_buffer(&output, 0, &read, 0, 8);
    queue.submit([enc.finish()]);
    let slice = read.slice(..);
    slice.map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .unwrap();
    let v: Vec<u32> = bytemuck::cast_slice(&slice.get_mapped_range().unwrap()).to_vec();
    [v[0], v[1]]
}

#[test]
fn software_vulkan_shares_one_loop_budget_among_a_shaders_loops() {
    let Some(g) = gpu() else { return };
    let (device, queue) = g.device_and_queue();
    let software = g.is_software();
    // each loop alone is under the budget, the two together are not
    let n = [40_000, 40_000];
    let got = counts(device, queue, n);
    eprintln!("{}: loops of {n:?} counted {got:?}", g.adapter());
    if got == n {
        // no such limit (every hardware adapter)
        return;
    }
    assert!(
        software,
        "a hardware adapter cut a plain loop short: {got:?} of {n:?} ({})",
        g.adapter()
    );
    // the first loop runs whole, the second gets what is left of 65 535
    assert_eq!(got[0], n[0]);
    assert!(
        (65_530..=65_536).contains(&(got[0] + got[1])),
        "{got:?}: not one shared budget of 65 535"
    );
    // and the engine's budget holds the limit it works under
    assert_eq!(taut::engine::gpu::SOFTWARE_LOOP_BUDGET, 65_535);
    // a single loop of the same total is cut at the same place
    let one = counts(device, queue, [80_000, 0]);
    assert!((65_530..=65_536).contains(&one[0]), "{one:?}");
}

/// Plant 2 (C(24, 20) = 10 626 facet rows) with six torque axes: one
/// point's loops would run 7 × 10 626 > 65 535 iterations, so on a software
/// adapter `--backend gpu` says why and runs the study on the CPU (whose
/// values it then has exactly); with the usual one torque axis it runs on
/// the adapter.
#[test]
fn a_point_beyond_the_software_loop_budget_runs_on_the_cpu() {
    let Some(g) = gpu() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let mut text = String::from(
        "title = \"plant2, six loads\"\nnetwork = \"plant2\"\nmetrics = [\"s_inf\"]\n",
    );
    for (i, c) in [6, 7, 8, 11, 12, 13].into_iter().enumerate() {
        text.push_str(&format!(
            "[[axes]]\nname = \"f{i}\"\nbind = \"tau.{c}\"\nvalues = [-5.0, 5.0]\nunit = \"N\"\n"
        ));
    }
    let study = taut::study::Study::parse(&text, None).unwrap();
    let lay = taut::engine::gpu::table::TableLayout::of(&study).unwrap();
    assert_eq!(lay.facet_rows(), 10_626);
    assert!(lay.point_loop_iterations() > taut::engine::gpu::SOFTWARE_LOOP_BUDGET);
    let one =
        taut::study::Study::parse(text.split("[[axes]]\nname = \"f1\"").next().unwrap(), None)
            .unwrap();
    let lay1 = taut::engine::gpu::table::TableLayout::of(&one).unwrap();
    assert!(lay1.point_loop_iterations() < taut::engine::gpu::SOFTWARE_LOOP_BUDGET);
    assert!(g.fits(&one).is_ok());
    match g.fits(&study) {
        Ok(()) => assert!(!g.is_software(), "{} took it", g.adapter()),
        Err(why) => {
            assert!(g.is_software(), "{}: {why}", g.adapter());
            assert!(why.contains("65535") && why.contains("iterations"), "{why}");
        }
    }
    let path = tmp.path().join("six.toml");
    std::fs::write(&path, &text).unwrap();
    let o = assert_cmd::Command::cargo_bin("taut")
        .unwrap()
        .args(["run", path.to_str().unwrap(), "--backend", "gpu", "--out"])
        .arg(tmp.path().join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("out/manifest.json")).unwrap())
            .unwrap();
    if g.is_software() {
        assert_eq!(m["backend"], "cpu", "{err}");
        assert!(
            err.contains("running on the CPU") && err.contains("iterations"),
            "{err}"
        );
    } else {
        assert_eq!(m["backend"], "gpu", "{err}");
    }
}
