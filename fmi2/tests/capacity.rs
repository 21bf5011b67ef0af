//! The registry's capacity (fmi2/README.md): 4096 instances of one FMU binary alive at once;
//! one more fmi2Instantiate returns NULL and logs why, and a freed slot serves again. Its own
//! test binary: it holds every slot, which would refuse the instances of tests running beside it.
// The logger shim of fmi2-testkit needs the SysV x86-64 or AAPCS64 (Linux) convention.
#![cfg(not(target_vendor = "apple"))]

use fmi2_export::model_description::{model_guid, ModelInfo, ScalarVariable};
use fmi2_export::{Model, ModelError, StepOutcome, Values};
use fmi2_testkit::{Api, Inst};
use std::path::Path;
use std::sync::OnceLock;

/// One Real output, constant: the smallest model behind the layer.
struct Constant(Vec<ScalarVariable>);

fn table() -> Vec<ScalarVariable> {
    vec![ScalarVariable::real("y", 0).output()]
}

fn guid() -> &'static str {
    static G: OnceLock<String> = OnceLock::new();
    G.get_or_init(|| model_guid(&ModelInfo::new("Constant", "constant"), &table(), &[]).unwrap())
}

impl Model for Constant {
    fn instantiate(_: Option<&Path>) -> Result<Self, ModelError> {
        Ok(Constant(table()))
    }
    fn variables(&self) -> &[ScalarVariable] {
        &self.0
    }
    fn guid(&self) -> &str {
        guid()
    }
    fn calculate_values(&mut self, _t: f64, v: &mut Values) -> Result<(), ModelError> {
        v.set_real(0, 1.0);
        Ok(())
    }
    fn do_step(&mut self, _: &mut Values, _t: f64, _h: f64) -> Result<StepOutcome, ModelError> {
        Ok(StepOutcome::Ok)
    }
}

fmi2_export::export_fmi2!(Constant);
const API: Api = fmi2_testkit::fmi_api!(self);

#[test]
fn instance_4097_is_refused_with_a_reason_and_a_freed_slot_serves_again() {
    let mut live: Vec<Inst> = (0..4096)
        .map(|k| {
            Inst::try_new(&API, guid(), None).unwrap_or_else(|m| panic!("instance {k}: {m:?}"))
        })
        .collect();
    let refused = Inst::try_new(&API, guid(), None)
        .err()
        .expect("the 4097th is refused");
    assert!(
        refused.iter().any(|m| m.contains("4096")),
        "the reason names the limit: {refused:?}"
    );
    drop(live.swap_remove(1234));
    let again = Inst::try_new(&API, guid(), None).expect("a freed slot serves again");
    assert_ne!(again.c, live[0].c);
    drop(again);
    drop(live);
    let refilled: Vec<Inst> = (0..4096).map(|_| Inst::new(&API, guid(), None)).collect();
    assert!(
        Inst::try_new(&API, guid(), None).is_err(),
        "full again after the refill"
    );
    drop(refilled);
}
