//! The scenarios guide shows `circle_wind`'s file with comments (`docs/src/guides/scenarios.md`,
//! its one TOML block): it must parse to the built-in it says it is, so the copy cannot drift
//! from `scenarios/circle_wind.toml` (the description aside, which the guide leaves out).

use neuroquad_sim::scenario::builtin;
use neuroquad_sim::Scenario;

#[test]
fn the_guides_scenario_file_is_the_builtin_it_names() {
    let page = std::fs::read_to_string(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs/src/guides/scenarios.md"),
    )
    .unwrap();
    let blocks: Vec<&str> = page.split("```toml\n").skip(1).collect();
    assert_eq!(blocks.len(), 1, "the guide holds one TOML block");
    let text = blocks[0].split("```").next().unwrap();
    let mut shown = Scenario::from_toml(text).unwrap();
    let file = builtin("circle_wind").unwrap().unwrap();
    shown.description = file.description.clone();
    assert_eq!(
        shown, file,
        "the guide's circle_wind is not scenarios/circle_wind.toml"
    );
}
