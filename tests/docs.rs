//! The docs that are generated stay in step with the code: the parameter
//! reference (`docs/parameters.md`) is what `rovpilot params reference`
//! prints from the parameter table today, and the lists of modes written in
//! words (the pilot-input failsafe's) are the mode registry's.

use rovpilot::params::reference::{reference_markdown, REGENERATE};

#[test]
fn parameter_reference_page_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/parameters.md");
    let on_disk = std::fs::read_to_string(path).unwrap_or_default();
    let now = reference_markdown();
    if on_disk != now {
        let first = on_disk
            .lines()
            .zip(now.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(on_disk.lines().count().min(now.lines().count()));
        panic!(
            "docs/parameters.md is stale (first difference at line {}): regenerate it with `{REGENERATE}`",
            first + 1
        );
    }
}

/// The modes named in the parentheses after `marker` in `text`.
fn listed_after(text: &str, marker: &str) -> Vec<String> {
    let at = text
        .find(marker)
        .unwrap_or_else(|| panic!("`{marker}` not found"));
    let rest = &text[at + marker.len()..];
    let open = rest.find('(').expect("(") + 1;
    let close = rest.find(')').expect(")");
    rest[open..close]
        .split(',')
        .map(|s| s.trim().to_string())
        .collect()
}

#[test]
fn the_pilot_input_failsafe_names_the_registrys_pilot_modes() {
    let want: Vec<String> = rovpilot::vehicle::modes::pilot_mode_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let param = rovpilot::params::Param::FS_PILOT_INPUT.def().description;
    assert_eq!(
        listed_after(param, "a mode the sticks drive"),
        want,
        "FS_PILOT_INPUT: {param}"
    );
    let page = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/vehicle.md"))
        .expect("docs/vehicle.md");
    assert_eq!(
        listed_after(&page, "| pilot input | armed in a mode the sticks drive"),
        want,
        "docs/vehicle.md's failsafe table"
    );
}
