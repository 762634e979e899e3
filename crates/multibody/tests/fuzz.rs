//! Mutated and garbage XML never makes the reader (or the kinematics of a
//! model it accepts) panic: it returns Ok or Err.

mod common;

use common::{bodies_path, cables_path, MODELS};
use proptest::prelude::*;
use taut_multibody::Model;

const NOISE: &[u8] = b"<>/\"'= -.0123456789eE+aZ_&;#!?\n\t";

#[derive(Debug, Clone)]
enum Edit {
    Set(usize, u8),
    Delete(usize, usize),
    Duplicate(usize, usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), prop::sample::select(NOISE)).prop_map(|(p, b)| Edit::Set(p, b)),
        (any::<usize>(), 0usize..64).prop_map(|(p, n)| Edit::Delete(p, n)),
        (any::<usize>(), 0usize..200).prop_map(|(p, n)| Edit::Duplicate(p, n)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut b = text.as_bytes().to_vec();
    for e in edits {
        if b.is_empty() {
            break;
        }
        match *e {
            Edit::Set(p, v) => {
                let p = p % b.len();
                b[p] = v;
            }
            Edit::Delete(p, n) => {
                let p = p % b.len();
                let end = (p + n).min(b.len());
                b.drain(p..end);
            }
            Edit::Duplicate(p, n) => {
                let p = p % b.len();
                let end = (p + n).min(b.len());
                let piece = b[p..end].to_vec();
                b.splice(end..end, piece);
            }
            Edit::Truncate(p) => b.truncate(p % b.len()),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// Load, and when that succeeds, evaluate everything at q_initial.
fn exercise(bodies: &str, cables: &str) {
    if let Ok(m) = Model::from_caspr_str(bodies, "f_bodies.xml", cables, "f_cables.xml", None) {
        let q = m.q_initial();
        let _ = m.cable_kinematics(&q);
        let _ = m.gravity_force(&q);
        let _ = m.mass_matrix(&q);
        let _ = m.coriolis(&q, &vec![0.5; m.num_q()]);
        let _ = m.potential_energy(&q);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn mutated_models_do_not_panic(
        which in 0..MODELS.len(),
        in_bodies in any::<bool>(),
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        let name = MODELS[which];
        let b = std::fs::read_to_string(bodies_path(name)).unwrap();
        let c = std::fs::read_to_string(cables_path(name)).unwrap();
        if in_bodies {
            exercise(&apply(&b, &edits), &c);
        } else {
            exercise(&b, &apply(&c, &edits));
        }
    }

    #[test]
    fn garbage_does_not_panic(b in "\\PC{0,300}", c in "\\PC{0,300}") {
        exercise(&b, &c);
        exercise(&format!("<bodies_system><links>{b}</links></bodies_system>"),
                 &format!("<cables default_cable_set=\"s\"><cable_set id=\"s\">{c}</cable_set></cables>"));
    }
}
