//! The docs that are generated stay in step with the code: the parameter
//! reference (`docs/parameters.md`) is what `rovpilot params reference`
//! prints from the parameter table today.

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
