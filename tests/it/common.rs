//! Helpers shared by the integration tests.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use taut::model::{Along, Bar, Chain, Network, Node, NodeAt, Tendon, TendonKind};

/// A random planar network with `n` bars (1 or 2 chains) and `m` tendons,
/// straight and (with probability `pulleys`) pulley-routed, random geometry
/// and yields; valid by [`Network::validate`].
pub fn random_network(rg: &mut ChaCha8Rng, n: usize, m: usize, pulleys: f64) -> Network {
    loop {
        let nchains = if n >= 2 && rg.gen_bool(0.5) { 2 } else { 1 };
        let per = [n - (nchains - 1) * (n / 2), n / 2];
        let mut chains = vec![];
        let mut nodes = vec![];
        for (c, &nb) in per.iter().enumerate().take(nchains) {
            let bars: Vec<Bar> = (0..nb)
                .map(|i| Bar {
                    name: format!("b{c}{i}"),
                    length: rg.gen_range(0.3..1.0),
                    com: 0.2,
                    mass: 1.0,
                    inertia: 0.1,
                })
                .collect();
            for i in 0..nb {
                nodes.push(Node {
                    name: format!("n{c}{i}"),
                    at: NodeAt::Bar {
                        chain: c,
                        bar: i,
                        along: Along::Fraction(rg.gen_range(0.3..1.0)),
                        across: rg.gen_range(-0.1..0.1),
                    },
                });
            }
            chains.push(Chain {
                name: format!("c{c}"),
                base: [c as f64 * 0.8, 0.0],
                bars,
                layer: 0,
            });
        }
        for k in 0..3 {
            nodes.push(Node {
                name: format!("a{k}"),
                at: NodeAt::Base {
                    x: rg.gen_range(-1.0..2.0),
                    y: rg.gen_range(-1.0..1.0),
                },
            });
        }
        let tendons: Vec<Tendon> = (0..m)
            .map(|j| {
                let kind = if rg.gen_bool(pulleys) {
                    let c = rg.gen_range(0..nchains);
                    TendonKind::Pulley {
                        chain: c,
                        radii: (0..chains[c].bars.len())
                            .map(|_| rg.gen_range(-0.2..0.2))
                            .collect(),
                    }
                } else {
                    let from = rg.gen_range(0..nodes.len());
                    let mut to = rg.gen_range(0..nodes.len());
                    while to == from {
                        to = rg.gen_range(0..nodes.len());
                    }
                    TendonKind::Straight { from, to }
                };
                Tendon {
                    name: format!("t{j}"),
                    kind,
                    yield_force: rg.gen_range(50.0..150.0),
                    layer: 0,
                }
            })
            .collect();
        let net = Network {
            name: format!("random-n{n}-m{m}"),
            chains,
            nodes,
            tendons,
        };
        if net.validate().is_ok() {
            return net;
        }
    }
}

/// Rewrites the journal of the result in `dir` with the checksums of the
/// field files as they are now: what a run that *computed* the edited
/// values would have recorded. Tests of `taut verify`'s LP comparison use it
/// to stand for a wrong engine (a plain edit is refused by the checksums).
pub fn rejournal(dir: &std::path::Path) {
    use taut::output::{fields, journal, Plan};
    let plan: Plan =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    let path = dir.join("journal.bin");
    let contents = journal::decode(&std::fs::read(&path).unwrap(), &plan.identity()).unwrap();
    let files = fields::FieldFiles::open_read(dir, &plan).unwrap();
    let mut out = journal::header(&plan.identity());
    let mut buf = Vec::new();
    for mut rec in contents.records {
        let start = rec.index * plan.chunk_points;
        let end = (start + plan.chunk_points).min(plan.points);
        let runs = fields::runs(&plan, start, end);
        for (fi, f) in rec.fields.iter_mut().enumerate() {
            files.read(fi, &runs, &mut buf).unwrap();
            f.crc = crc32fast::hash(&buf);
        }
        out.extend(journal::encode(&rec));
    }
    std::fs::write(&path, out).unwrap();
}

/// The `taut` binary of this build, as a command.
pub fn taut() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("taut").unwrap()
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write_file(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `python3 -m pytest DIR` from the repository root with `TAUT_BIN`
/// set to the binary under test (and `env`), or skips with a notice when
/// `missing` says why it cannot run — a failure instead when the variable
/// `require` is `1` (`.ci/run` sets it). Returns pytest's output.
pub fn pytest(
    dir: &str,
    env: &[(&str, String)],
    require: &str,
    missing: Option<String>,
) -> Option<String> {
    if let Some(why) = missing {
        if std::env::var(require).as_deref() == Ok("1") {
            panic!("{require}=1 but {why}");
        }
        eprintln!("notice: skipping pytest {dir}: {why}");
        return None;
    }
    let mut cmd = std::process::Command::new("python3");
    cmd.args(["-m", "pytest", "-q", "-p", "no:cacheprovider", dir])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("TAUT_BIN", assert_cmd::cargo::cargo_bin("taut"));
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = cmd.output().unwrap();
    let out = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "pytest {dir} failed:\n{out}");
    Some(out)
}

/// Every file under `dir` (recursively), or only those ending in `.EXT`.
pub fn files_under(dir: &std::path::Path, ext: Option<&str>, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            files_under(&p, ext, out);
        } else if ext.is_none_or(|x| p.extension().is_some_and(|e| e == x)) {
            out.push(p);
        }
    }
}
