//! The paper's example (59)-(64) built by hand, independent of the TOML parser.

use nalgebra::DMatrix;
use ts_design::linalg::mat;
use ts_model::expr::Expr;
use ts_model::model::{
    Bounds, DesignChoices, Dominant, Objective, PlantSpec, PublishedGains, Region, Rule,
};
use ts_model::TsModel;

pub fn expr(s: &str, vars: &[&str]) -> Expr {
    Expr::parse(s, vars).unwrap_or_else(|e| panic!("{s}: {e}"))
}

/// The paper's stated bounds (Section IV).
pub fn paper_bounds() -> Bounds {
    Bounds {
        k1: 0.5,
        k2: 1.0,
        k3: 1.0,
        k4: 1.0,
        k5: 1.0,
        k6: 1.5,
        k7: 1.5,
        k8: 1.0,
        ev11: 1.5,
        ev21: 3.0,
    }
}

pub const X2_RANGE: [f64; 2] = [-3.0, 3.0];
pub const POINTS: usize = 21;

/// (59)-(62) with region x in [-2,2] x [-3,3], u in [-10,10], 21 points per axis.
pub fn paper_model() -> TsModel {
    let xu = ["x1", "x2", "u", "c"];
    TsModel {
        name: "paper".into(),
        description: "example (59)".into(),
        state_names: vec!["x1".into(), "x2".into()],
        input_names: vec!["u".into()],
        output_names: vec!["y".into()],
        premise_names: vec!["z".into()],
        premise: vec![expr("y", &["y"])],
        rules: vec![
            Rule {
                a: mat(&[&[-1.0, 2.0], &[1.0, 4.0]]),
                b: mat(&[&[0.0], &[1.0]]),
                membership: expr("(sin(z) + 1) / 2", &["z"]),
            },
            Rule {
                a: mat(&[&[-1.0, 1.0], &[2.0, 8.0]]),
                b: mat(&[&[0.0], &[3.0]]),
                membership: expr("(1 - sin(z)) / 2", &["z"]),
            },
        ],
        c: mat(&[&[0.0, 1.0]]),
        r: mat(&[&[0.0], &[1.0]]),
        plant: Some(PlantSpec {
            f: vec![
                expr("-x1 + (3 + sin(x2)) / 2 * x2", &xu),
                expr(
                    "(3 - sin(x2)) / 2 * x1 + 6 * x2 - 2 * sin(x2) * x2 + 2 * u - sin(x2) * u",
                    &xu,
                ),
            ],
            xi: vec![expr("c * x2", &xu)],
            parameters: vec![("c".into(), 0.5)],
            x0: vec![1.0, 0.5],
        }),
        bounds: paper_bounds(),
        design: DesignChoices {
            dominant: Dominant::MeanOfRules,
            a_s: DMatrix::from_element(1, 1, -5.0),
            lambda: 10.0,
            alpha: 16.0,
            objective: Objective::MinGain,
        },
        published: Some(PublishedGains {
            g1: Some(mat(&[&[1.5], &[11.5]])),
            g2: Some(mat(&[&[0.0], &[1.0]])),
            k: vec![mat(&[&[3.21, 9.20]]), mat(&[&[1.87, 6.23]])],
        }),
        region: Some(Region {
            x: vec![[-2.0, 2.0], X2_RANGE],
            u: vec![[-10.0, 10.0]],
            points: POINTS,
        }),
        units: Default::default(),
        source: "hand-built paper example".into(),
    }
}
