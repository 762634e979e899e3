//! Figures a reader can read (issue 22): every text of every `[[plot]]` of
//! the shipped studies on its canvas at every size `taut plot` accepts (on
//! the layout the code computes and draws from), no two labels of a 3-D
//! drawing on top of each other, and a ranking whose maps share one colour
//! scale and tell the layouts apart (on the rendered pixels).

use crate::common::taut;
use std::path::{Path, PathBuf};
use taut::model::AnyNetwork;
use taut::plot::layout::Rect;
use taut::plot::{plan, Schema};
use taut::study::Study;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every grid study of `studies/` (feedback and minimum-time studies have
/// no `[[plot]]`).
fn shipped_studies() -> Vec<(String, Study)> {
    let mut out = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("studies"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.sort();
    for p in paths {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        match Study::load(&p) {
            Ok(s) => out.push((name, s)),
            Err(_) => {
                let text = std::fs::read_to_string(&p).unwrap();
                assert!(!text.contains("[[plot]]"), "{name}: cannot load it");
            }
        }
    }
    out
}

#[test]
fn every_text_of_every_shipped_plot_stays_on_the_canvas() {
    // the sizes each plot is checked at: its own, the smallest `taut plot`
    // accepts, and some narrow, wide, tall and large ones
    let sizes: [Option<(u32, u32)>; 8] = [
        None,
        Some((200, 150)),
        Some((240, 400)),
        Some((420, 180)),
        Some((640, 480)),
        Some((1800, 640)),
        Some((4000, 300)),
        Some((3000, 3000)),
    ];
    let mut checked = 0;
    let mut bad = Vec::new();
    for (name, study) in shipped_studies() {
        let schema = Schema::of_study(&study);
        for (i, req) in study.plots.iter().enumerate() {
            for size in sizes {
                let mut req = req.clone();
                if let Some((w, h)) = size {
                    (req.width, req.height) = (Some(w), Some(h));
                }
                let p = plan(&schema, &req).unwrap();
                let lay = taut::plot::figure::plan_layout(&p);
                let boxes = lay.text_boxes();
                assert!(!boxes.is_empty());
                for b in boxes {
                    if !b.inside(p.width, p.height) {
                        bad.push(format!(
                            "{name} plot[{i}] at {}×{}: `{}` at ({}, {})–({}, {})",
                            p.width, p.height, b.text, b.x0, b.y0, b.x1, b.y1
                        ));
                    }
                }
                // the title is there, whole, at the wanted size, when there is room
                if p.width >= 1200 && p.height >= 400 {
                    assert_eq!(lay.title.lines.join(" "), p.title, "{name} plot[{i}]");
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 5 * 8, "only {checked} layouts checked");
    assert!(
        bad.is_empty(),
        "text beyond the canvas:\n{}",
        bad.join("\n")
    );
}

#[test]
fn long_titles_are_wrapped_not_cut() {
    let study = Study::load(&root().join("studies/paper-fig3.toml")).unwrap();
    let schema = Schema::of_study(&study);
    let mut req = study.plots[0].clone();
    req.title = Some(
        "log₂ advantage of single-link-tensegrity over single-link-pulley (alpha ratio); crossover curve at 0"
            .into(),
    );
    (req.width, req.height) = (Some(640), Some(700));
    let p = plan(&schema, &req).unwrap();
    let lay = taut::plot::figure::plan_layout(&p);
    assert_eq!(lay.title.lines.len(), 2, "{:?}", lay.title);
    assert_eq!(lay.title.lines.join(" "), req.title.clone().unwrap());
    assert!(lay.title_boxes.iter().all(|b| b.inside(640, 700)));
}

#[test]
fn no_two_labels_of_a_3d_drawing_overlap() {
    let study = Study::load(&root().join("studies/plant2-tendon-sets.toml")).unwrap();
    let q = taut::model::spatial::plant2_twisted(0.0);
    let twisted = taut::model::spatial::plant2_twisted(10f64.to_radians());
    let mut dropped = 0;
    for net in &study.networks {
        let AnyNetwork::Spatial(net) = net else {
            panic!("plant2 layouts are 3-D")
        };
        for q in [&q, &twisted] {
            let az = taut::plot::draw3d::best_azimuth(net, q);
            // the ranking's drawing (480 × 356 px) and `taut draw`'s default
            for scene in [Rect::new(0, 64, 480, 420), Rect::new(0, 64, 790, 700)] {
                let l = taut::plot::draw3d::scene_labels(net, q, az, scene);
                for (i, a) in l.boxes.iter().enumerate() {
                    assert!(
                        a.x0 >= scene.x0
                            && a.x1 <= scene.x1
                            && a.y0 >= scene.y0
                            && a.y1 <= scene.y1,
                        "{}: `{}` leaves the scene",
                        net.name,
                        a.text
                    );
                    for b in &l.boxes[i + 1..] {
                        assert!(
                            !a.overlaps(b),
                            "{}: `{}` and `{}` overlap",
                            net.name,
                            a.text,
                            b.text
                        );
                    }
                }
                assert_eq!(
                    l.boxes.len() + l.dropped.len(),
                    net.bars.len() + net.nodes.len()
                );
                dropped += l.dropped.len();
            }
        }
    }
    // every bar and node is labelled at these sizes
    assert_eq!(dropped, 0);
}

fn npy(path: &Path) -> (Vec<usize>, Vec<f64>) {
    taut::output::npy::read(&std::fs::read(path).unwrap()).unwrap()
}

/// The bounding box of the map raster in `x0..x1 × y0..y1`: the pixels of
/// colour-map colours (not grey, black or white).
fn raster_box(img: &image::RgbImage, x0: u32, x1: u32, y0: u32, y1: u32) -> (u32, u32, u32, u32) {
    let (mut a, mut b, mut c, mut d) = (u32::MAX, 0, u32::MAX, 0);
    for y in y0..y1 {
        for x in x0..x1 {
            if coloured(img.get_pixel(x, y).0) {
                (a, b, c, d) = (a.min(x), b.max(x + 1), c.min(y), d.max(y + 1));
            }
        }
    }
    (a, b, c, d)
}

fn coloured(p: [u8; 3]) -> bool {
    let (mx, mn) = (*p.iter().max().unwrap(), *p.iter().min().unwrap());
    mx - mn > 40
}

#[test]
fn ranking_maps_share_one_scale_and_tell_the_layouts_apart() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sets");
    taut()
        .args([
            "run",
            root()
                .join("studies/plant2-tendon-sets.toml")
                .to_str()
                .unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ])
        .assert()
        .success();
    let (shape, v) = npy(&out.join("ranking-top/s_inf.npy"));
    let (k, nx, ny) = (shape[0], shape[1], shape[2]);
    assert_eq!(k, 4);
    let img = image::open(out.join("ranking-top.png")).unwrap().to_rgb8();
    let row_h = img.height() / k as u32;
    // the map's part of each row: right of the 480 px drawing, left of the colour bar
    let (mx0, mx1) = (480, img.width() - 104);
    let boxes: Vec<_> = (0..k as u32)
        .map(|r| raster_box(&img, mx0, mx1, r * row_h, (r + 1) * row_h))
        .collect();
    for b in &boxes {
        assert_eq!(
            (b.1 - b.0, b.3 - b.2),
            (boxes[0].1 - boxes[0].0, boxes[0].3 - boxes[0].2)
        );
    }
    // One colour scale: the colour bars of the rows are the same pixels.
    let bar_x = img.width() - 104 + 8 + 16;
    let bar = |r: usize| -> Vec<[u8; 3]> {
        let b = boxes[r];
        (b.2 + 3..b.3 - 3)
            .map(|y| img.get_pixel(bar_x, y).0)
            .collect()
    };
    for r in 1..k {
        assert_eq!(bar(r), bar(0), "row {r}'s colour bar differs from row 0's");
    }
    let n = bar(0).iter().filter(|p| coloured(**p)).count();
    assert!(n * 10 > bar(0).len() * 8, "no colour bar at x = {bar_x}");
    // Where #1 and #4 differ by more than 2 %, their pixels differ: 2 % of
    // the colour scale's span (at most the data's max − min), which is
    // stricter than 2 points of S∞ (the maps differ by 1.2 points at most).
    let (lo, hi) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let threshold = 0.02f64.min(0.02 * (hi - lo));
    let at = |r: usize, ix: usize, iy: usize| v[(r * nx + ix) * ny + iy];
    let pixel = |r: usize, ix: usize, iy: usize, dx: i32, dy: i32| {
        let b = boxes[r];
        let x = b.0 as f64 + (ix as f64 / (nx - 1) as f64) * (b.1 - b.0 - 1) as f64;
        let y = (b.3 - 1) as f64 - (iy as f64 / (ny - 1) as f64) * (b.3 - b.2 - 1) as f64;
        img.get_pixel((x as i32 + dx) as u32, (y as i32 + dy) as u32)
            .0
    };
    let mut compared = 0;
    for ix in 1..nx - 1 {
        for iy in 1..ny - 1 {
            let (a, b) = (at(0, ix, iy), at(3, ix, iy));
            if !(a.is_finite() && b.is_finite()) || (a - b).abs() <= threshold {
                continue;
            }
            // a pixel near the node that no curve or label covers in either map
            let free = (-4..=4)
                .flat_map(|dx| (-4..=4).map(move |dy| (dx, dy)))
                .find(|&(dx, dy)| {
                    let (p, q) = (pixel(0, ix, iy, dx, dy), pixel(3, ix, iy, dx, dy));
                    coloured(p) && coloured(q)
                });
            let Some((dx, dy)) = free else { continue };
            let (p, q) = (pixel(0, ix, iy, dx, dy), pixel(3, ix, iy, dx, dy));
            let dist: i32 = p
                .iter()
                .zip(&q)
                .map(|(a, b)| (*a as i32 - *b as i32).abs())
                .sum();
            assert!(
                dist >= 3,
                "#1 and #4 at ({ix}, {iy}): S∞ {a} vs {b}, colours {p:?} vs {q:?}"
            );
            compared += 1;
        }
    }
    assert!(
        compared >= 10,
        "only {compared} nodes differ by more than 2 %"
    );
}

fn run_ranked(study: &Study, out: &Path) -> taut::rank::Ranking {
    let opts = taut::run::RunOptions {
        out: out.to_path_buf(),
        shard: None,
        resume: false,
        quiet: true,
        max_points: u64::MAX,
        threads: Some(2),
    };
    let backend = taut::engine::cpu::CpuBackend { threads: 2 };
    assert!(
        taut::run::run_study(study, &backend, &opts)
            .unwrap()
            .complete
    );
    taut::rank::finish(study, study.rank.as_ref().unwrap(), out, true).unwrap()
}

#[test]
fn crossover_maps_keep_their_text_on_the_canvas_and_read_as_maths() {
    for name in ["codesign-single-link-ratio", "codesign-two-link-ratio"] {
        let study = Study::load(&root().join(format!("studies/{name}.toml"))).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let ranking = run_ranked(&study, dir.path());
        let spec = study.rank.as_ref().unwrap();
        let c = taut::rank::figures::crossover(&study, spec, &ranking, dir.path())
            .unwrap()
            .unwrap();
        let (w, h) = c.size;
        assert!(c.text.len() >= 5, "{name}: {:?}", c.text);
        for b in &c.text {
            assert!(
                b.inside(w, h),
                "{name}: `{}` leaves the {w}×{h} canvas",
                b.text
            );
        }
        let texts: Vec<&str> = c.text.iter().map(|b| b.text.as_str()).collect();
        // the study's display label, and the colour bar says what the values are
        assert!(texts.contains(&"a / r"), "{name}: {texts:?}");
        assert!(
            texts.iter().any(|t| t.starts_with("log₂ of the α* ratio")),
            "{texts:?}"
        );
        // the title is whole (wrapped, not cut)
        assert!(!texts.iter().any(|t| t.contains('…')), "{texts:?}");
    }
}
