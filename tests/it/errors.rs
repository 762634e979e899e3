//! `taut::study::StudyError` as a library user sees it: specific variants
//! to match on, each displaying the same `study PATH: MESSAGE` text.

use taut::study::{Study, StudyError};

fn study(extra: &str) -> String {
    format!(
        r#"
network = "single-link-pulley"
metrics = ["s_inf"]
{extra}
"#
    )
}

const AXIS: &str = r#"
[[axes]]
name = "x"
bind = "BIND"
values = [0.0, 1.0]
"#;

#[test]
fn an_unknown_binding_is_unknown_binding() {
    let text = study(&AXIS.replace("BIND", "no.such.parameter"));
    let e = Study::parse(&text, None).unwrap_err();
    assert!(
        matches!(
            &e,
            StudyError::UnknownBinding { path, index: 0, axis, binding, source }
                if path == "<inline>"
                    && axis == "x"
                    && binding == "no.such.parameter"
                    && source.network == "single-link-pulley"
        ),
        "{e:?}"
    );
    let shown = e.to_string();
    assert!(
        shown
            .starts_with("study <inline>: axes[0] (`x`).bind: unknown binding `no.such.parameter`"),
        "{shown}"
    );
    // A coordinate past the last is a binding the network lacks too.
    let e = Study::parse(&study(&AXIS.replace("BIND", "q.7")), None).unwrap_err();
    assert!(matches!(e, StudyError::UnknownBinding { .. }), "{e:?}");
}

#[test]
fn other_variants() {
    let e = Study::parse(&study("").replace("s_inf", "s_infinity"), None).unwrap_err();
    assert!(
        matches!(&e, StudyError::UnknownMetric { metric, .. } if metric == "s_infinity"),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("study <inline>: `metrics`: unknown metric `s_infinity`"),
        "{e}"
    );

    let e = Study::parse("metrics = [\"s_inf\"]", None).unwrap_err();
    assert!(matches!(e, StudyError::MissingNetwork { .. }), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("study <inline>: missing `network"),
        "{e}"
    );

    let bad_unit = AXIS.replace("BIND", "tau.0") + "unit = \"furlong\"\n";
    let e = Study::parse(&study(&bad_unit), None).unwrap_err();
    assert!(
        matches!(&e, StudyError::BadAxis { index: 0, axis, .. } if axis == "x"),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "study <inline>: axes[0] (`x`): unknown unit `furlong` (deg, rad, m, N, Nm, kg, or none)"
    );

    let e = Study::parse(&study("yield = -1.0"), None).unwrap_err();
    assert!(matches!(e, StudyError::NumberOutOfRange { .. }), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("study <inline>: `yield` must be > 0"),
        "{e}"
    );
}
