//! The model choice: Auto answers for the gloss beside the trace, says which model and why, and a
//! model asked for by name answers as asked.

use crate::common::{harness, settle};
use egui_kittest::kittest::Queryable;
use gonio::app::plots::MODEL_HEADING;
use gonio::study::model_choice::{ModelChoice, ModelUsed};

#[test]
fn auto_shows_the_model_the_scene_needs_and_why() {
    let mut harness = harness();
    assert!(harness.query_by_label(MODEL_HEADING).is_none());
    harness.get_by_value("Trace only").click();
    harness.run_steps(2);
    harness.get_by_label("Auto").click();
    harness.run_steps(2);
    settle(&mut harness);
    assert_eq!(harness.state().scene().model, ModelChoice::Auto);
    let slot = &harness.state().surfaces()[0];
    let answer = slot
        .answer
        .as_ref()
        .expect("an answer after the trace")
        .as_ref()
        .expect("no error");
    // The bundled JET+ example: sigma / lambda is small, the coherent part of Eq. 3 dominates.
    assert_eq!(
        answer.model_used,
        ModelUsed::CoherentPlusTrace,
        "{}",
        answer.model_reason
    );
    assert!(answer.model_reason.contains("wave optics"));
    let coherent = answer.coherent.expect("both parts");
    assert!(coherent.coherent_gloss > coherent.incoherent_gloss);
    // The geometric trace alone gives less than the split.
    let traced = slot.result.as_ref().unwrap().gloss;
    assert!(answer.gloss > traced, "{} vs {traced}", answer.gloss);
    harness.get_by_label(MODEL_HEADING);
    harness.get_by_label("coherent_plus_trace");

    // By name: Fresnel answers with no ray traced.
    harness.get_by_value("Auto").click();
    harness.run_steps(2);
    harness.get_by_label("Fresnel").click();
    harness.run_steps(2);
    settle(&mut harness);
    let answer = harness.state().surfaces()[0]
        .answer
        .clone()
        .unwrap()
        .unwrap();
    assert_eq!(answer.model_used, ModelUsed::Fresnel);
    assert_eq!(answer.rays, 0);
    harness.get_by_label("not bounded");
}
