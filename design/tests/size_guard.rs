//! The SDP size guard (issue 12): a design too large for the memory limit is refused before the
//! solver starts, in one line; the limit decides, not the model.

use ts_design::{size, DesignError, DesignOptions};

#[test]
fn n_x_40_is_refused_quickly_and_the_limit_can_be_raised() {
    let m = ts_model::synthetic::random_model(40, 2, 1);
    let t0 = std::time::Instant::now();
    let e = ts_design::design(&m, &DesignOptions::default()).unwrap_err();
    assert!(t0.elapsed().as_secs_f64() < 1.0, "took {:?}", t0.elapsed());
    let msg = e.to_string();
    assert!(matches!(e, DesignError::TooLarge(_)), "{msg}");
    assert!(
        msg.contains("n_x = 40") && msg.contains("GB") && !msg.contains('\n'),
        "{msg}"
    );
    // The estimate alone decides: with a higher limit the same model passes the guard.
    let opts = DesignOptions {
        max_memory_gb: 1e3,
        ..DesignOptions::default()
    };
    assert!(size::check(&m, &opts).is_ok());
    let bad = DesignOptions {
        max_memory_gb: f64::NAN,
        ..DesignOptions::default()
    };
    assert!(matches!(
        size::check(&m, &bad),
        Err(DesignError::Options(_))
    ));
}
