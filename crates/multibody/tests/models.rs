//! What the reader makes of the hand-written test models.

mod common;

use common::{bodies_path, cables_path, load, models_dir, MODELS};
use nalgebra::{Matrix3, Vector3};
use taut_multibody::{AttachmentReference, JointKind, Model, ModelError};

#[test]
fn every_joint_kind_is_covered_by_a_test_model() {
    let mut seen = std::collections::HashSet::new();
    for name in MODELS {
        for l in load(name).links() {
            seen.insert(l.joint.kind);
        }
    }
    for k in JointKind::ALL {
        assert!(seen.contains(&k), "no test model uses {k}");
    }
}

#[test]
fn both_attachment_references_are_covered() {
    let mut refs = std::collections::HashSet::new();
    for name in MODELS {
        for c in load(name).cables() {
            if c.attachments.iter().any(|a| a.link != 0) {
                refs.insert(format!("{:?}", c.attachment_reference));
            }
        }
    }
    assert_eq!(refs.len(), 2, "{refs:?}");
}

#[test]
fn point_mass_model_and_its_cable_sets() {
    let m = load("point_xz");
    assert_eq!(m.name, "point_xz");
    assert_eq!((m.num_q(), m.num_cables()), (2, 4));
    assert_eq!(m.default_cable_set, "four");
    assert_eq!(m.cable_set.id, "four");
    assert_eq!(
        m.cable_set_ids,
        vec!["four".to_string(), "three".to_string()]
    );
    assert_eq!(m.links()[0].joint.kind, JointKind::PrismaticXZ);
    assert_eq!((m.q_min(), m.q_max()), (vec![0.2, 0.2], vec![1.8, 1.6]));
    assert_eq!(m.q_initial(), vec![1.0, 0.9]);
    assert_eq!((m.f_min(), m.f_max()), (vec![1.0; 4], vec![80.0; 4]));

    let three = Model::from_caspr(
        bodies_path("point_xz"),
        cables_path("point_xz"),
        Some("three"),
    )
    .unwrap();
    assert_eq!(three.cable_set.id, "three");
    assert_eq!(
        (three.num_cables(), three.f_min()[0], three.f_max()[0]),
        (3, 0.5, 100.0)
    );

    // At q = (x, z) = (0.5, 0.4) the mass is at (0.5, 0, 0.4).
    let q = [0.5, 0.4];
    let anchors = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.8], [0.0, 1.8]];
    let l = m.cable_lengths(&q);
    let g = m.cable_matrix(&q);
    for (c, a) in anchors.iter().enumerate() {
        let d: Vector3<f64> = Vector3::new(a[0] - 0.5, 0.0, a[1] - 0.4);
        assert!((l[c] - d.norm()).abs() < 1e-14);
        // A cable pulls the mass towards its anchor: G's column is that unit vector.
        let u = d / d.norm();
        assert!((g[(0, c)] - u.x).abs() < 1e-14 && (g[(1, c)] - u.z).abs() < 1e-14);
    }
    // Gravity pulls the 5 kg mass down: g(q) = (0, −5 · 9.81).
    let grav = m.gravity_force(&q);
    assert!((grav[0]).abs() < 1e-14 && (grav[1] + 5.0 * 9.81).abs() < 1e-12);
    assert_eq!(m.mass_matrix(&q), nalgebra::DMatrix::identity(2, 2) * 5.0);
}

#[test]
fn arm_inertia_about_joint_is_moved_to_com_and_poses_follow_ry() {
    let m = load("arm_2r");
    let l1 = &m.links()[0];
    // ref="joint": I_G = I_O − m(|c|² I − c cᵀ) with m = 2, c = (0.25, 0, 0).
    let expect = Matrix3::from_diagonal(&Vector3::new(0.01, 0.17 - 0.125, 0.17 - 0.125));
    assert!((l1.inertia - expect).norm() < 1e-15);
    assert_eq!(l1.end, Some(Vector3::new(0.5, 0.0, 0.0)));
    assert_eq!(m.links()[1].parent, 1);
    let (t1, t2) = (0.3f64, -0.4f64);
    let poses = m.link_poses(&[t1, t2]);
    // R_Y maps x to (cos, 0, −sin): the elbow is at 0.5 (cos t1, 0, −sin t1).
    let elbow = Vector3::new(0.5 * t1.cos(), 0.0, -0.5 * t1.sin());
    assert!((poses[1].origin - elbow).norm() < 1e-15);
    let tip = poses[1].transform_point(&Vector3::new(0.4, 0.0, 0.0));
    let expect = elbow + 0.4 * Vector3::new((t1 + t2).cos(), 0.0, -(t1 + t2).sin());
    assert!((tip - expect).norm() < 1e-15);
    // A cable with 4 attachments: base, two on link 1, one on link 2.
    assert_eq!(m.cables()[2].attachments.len(), 4);
}

#[test]
fn com_referenced_attachments_are_moved_to_the_joint_frame() {
    let m = load("spatial_8");
    let com = m.links()[0].com;
    let c = &m.cables()[0];
    assert_eq!(c.attachment_reference, AttachmentReference::Com);
    assert_eq!(c.attachments[0].location, c.attachments[0].written); // base: as written
    assert_eq!(c.attachments[1].location, com + c.attachments[1].written);
    let crossed = Model::from_caspr(
        bodies_path("spatial_8"),
        cables_path("spatial_8"),
        Some("crossed"),
    )
    .unwrap();
    let c = &crossed.cables()[0];
    assert_eq!(c.attachment_reference, AttachmentReference::Joint);
    assert_eq!(c.attachments[1].location, c.attachments[1].written);
    // The platform's joint sits 1 m above the base origin.
    let p = m.link_poses(&[0.0; 6]);
    assert_eq!(p[0].origin, Vector3::new(0.0, 0.0, 1.0));
}

#[test]
fn holding_against_gravity_sign() {
    // Tensions with G t = −g hold the platform: check the residual of a
    // least-squares solve is tiny for the fully constrained 8-cable robot.
    let m = load("spatial_8");
    let q = m.q_initial();
    let g = m.cable_matrix(&q);
    let grav = m.gravity_force(&q);
    let svd = g.clone().svd(true, true);
    let t = svd.solve(&(-&grav), 1e-12).unwrap();
    assert!((&g * &t + &grav).norm() < 1e-9 * grav.norm());
    // Lifting: the z coordinate's gravity force is −m g.
    assert!((grav[2] + 3.0 * 9.81).abs() < 1e-12);
}

#[test]
fn folder_and_beside_helpers() {
    let dir = std::env::temp_dir().join(format!("taut-mb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(bodies_path("arm_2r"), dir.join("My_Arm_bodies.xml")).unwrap();
    std::fs::copy(cables_path("arm_2r"), dir.join("My_Arm_cables.xml")).unwrap();
    let a = Model::from_caspr_dir(&dir, None).unwrap();
    let b = Model::from_caspr_bodies(dir.join("My_Arm_bodies.xml"), None).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.name, "My_Arm");
    assert_eq!(a.links(), load("arm_2r").links());
    std::fs::remove_dir_all(&dir).unwrap();

    // The test folder holds several models: the folder helper refuses it.
    match Model::from_caspr_dir(models_dir(), None) {
        Err(ModelError::NotFound { message, .. }) => assert!(message.contains("_bodies.xml")),
        other => panic!("{other:?}"),
    }
    let missing = models_dir().join("nothing_bodies.xml");
    assert!(matches!(
        Model::from_caspr_bodies(&missing, None),
        Err(ModelError::NotFound { .. })
    ));
    assert!(matches!(
        Model::from_caspr(&missing, cables_path("arm_2r"), None),
        Err(ModelError::Io { .. })
    ));
}

#[test]
fn string_and_file_loading_agree() {
    for name in MODELS {
        let b = std::fs::read_to_string(bodies_path(name)).unwrap();
        let c = std::fs::read_to_string(cables_path(name)).unwrap();
        let m = Model::from_caspr_str(&b, bodies_path(name), &c, cables_path(name), None).unwrap();
        assert_eq!(m, load(name));
    }
}
