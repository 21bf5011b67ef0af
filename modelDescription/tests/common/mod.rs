//! The sample table shared by the integration tests.

use model_description::*;

pub fn info() -> ModelInfo {
    let mut info = ModelInfo::new("Lag & <friends>", "lag");
    info.description = Some("first-order lag \"y' = (u - y)/tau\"".into());
    info.generation_tool = Some("tsfmu test".into());
    info.default_experiment = DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(10.0),
        tolerance: Some(1e-7),
        step_size: Some(0.01),
    };
    info.units = vec![
        Unit::new("s").with_base(BaseUnit {
            s: 1,
            ..Default::default()
        }),
        Unit::new("m").with_display("mm", 1000.0, 0.0),
    ];
    info
}

pub fn table() -> Vec<ScalarVariable> {
    let mut v = vec![
        ScalarVariable::real("u", 0)
            .input()
            .start(0.0)
            .unit("m")
            .display_unit("mm")
            .describe("input"),
        ScalarVariable::real("y", 1)
            .output()
            .depends_on::<&str>(&[])
            .initially_depends_on(&["y0"]),
        ScalarVariable::real("y0", 2)
            .parameter()
            .start(1e-7)
            .unit("m"),
        ScalarVariable::real("tau", 3)
            .tunable_parameter()
            .start(0.1)
            .min(1e-3)
            .max(1e300)
            .unit("s"),
        ScalarVariable::real("v", 4).output().depends_on(&["u"]),
        ScalarVariable::real("gain", 5)
            .calculated_parameter()
            .initially_depends_on(&["tau"]),
        ScalarVariable::integer("mode", 0)
            .parameter()
            .start(2)
            .min(0)
            .max(3),
        ScalarVariable::boolean("saturated", 0)
            .output()
            .initial(Initial::Exact)
            .start(false),
        ScalarVariable::real("x", 6)
            .initial(Initial::Exact)
            .start(-0.0)
            .describe("state with tab\tand newline\n"),
    ];
    for (k, name) in matrix_names("K", 2, 2).into_iter().enumerate() {
        v.push(
            ScalarVariable::real(name, 10 + k as u32)
                .parameter()
                .start(k as f64 + 0.5),
        );
    }
    v
}
