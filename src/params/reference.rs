//! The parameter reference page (`docs/parameters.md`), generated from the
//! table so it cannot drift from what the vehicle accepts.
//!
//! In: [`PARAMS`] (declarations only). Out: Markdown text, grouped by name
//! prefix (`YAW_`, `FS_`, `BTN3_` ...) in table order; `rovpilot params
//! reference` prints it and `tests/docs.rs` fails when the checked-in page
//! differs.

use std::fmt::Write;

use super::{ParamDef, ParamKind, PARAMS};

/// The command that regenerates the page, as the page and the test name it.
pub const REGENERATE: &str = "cargo run -- params reference > docs/parameters.md";

/// The whole reference page.
pub fn reference_markdown() -> String {
    let mut out = String::new();
    out.push_str("# Parameter reference\n\n");
    let _ = writeln!(
        out,
        "Every parameter of the vehicle (system `SYSID_THISMAV`, component 1), in the order \
         PARAM_VALUE indexes them: {} in all. Generated from the parameter table \
         (`src/params/table.rs`) by `{REGENERATE}`; a test fails when this page is stale. \
         How parameters are set, stored and checked: [the parameters guide](parameters-guide.md). \
         A parameter whose range is a single value is fixed: it is there so ground stations' \
         pages open clean, and a PARAM_SET of another value is refused.",
        PARAMS.len()
    );
    let mut group = "";
    for def in PARAMS {
        let prefix = group_of(def.name);
        if prefix != group {
            group = prefix;
            let _ = write!(out, "\n## `{group}*`\n\n");
            out.push_str("| name | type | default | range | units | description |\n");
            out.push_str("| --- | --- | ---: | --- | --- | --- |\n");
        }
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} | {} |",
            def.name,
            kind_name(def.kind),
            def.default,
            range(def),
            def.units,
            escape(def.description)
        );
    }
    out
}

/// `BTN3_SFUNCTION` is in `BTN3_`, `YAW_KP` in `YAW_`, `SYSID_THISMAV` in `SYSID_`.
fn group_of(name: &str) -> &str {
    match name.find('_') {
        Some(i) => &name[..=i],
        None => name,
    }
}

fn kind_name(kind: ParamKind) -> &'static str {
    match kind {
        ParamKind::Int8 => "int8",
        ParamKind::Int16 => "int16",
        ParamKind::Int32 => "int32",
        ParamKind::Float => "float",
    }
}

fn range(def: &ParamDef) -> String {
    if def.min == def.max {
        format!("fixed {}", def.min)
    } else {
        format!("{} .. {}", def.min, def.max)
    }
}

/// A description inside a table cell: `|` would end the cell.
fn escape(text: &str) -> String {
    text.replace('|', "\\|")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_has_one_row() {
        let page = reference_markdown();
        for def in PARAMS {
            let row = format!("| `{}` |", def.name);
            assert_eq!(page.matches(&row).count(), 1, "{}", def.name);
        }
    }

    #[test]
    fn groups_by_prefix() {
        assert_eq!(group_of("BTN3_SFUNCTION"), "BTN3_");
        assert_eq!(group_of("YAW_KP"), "YAW_");
        assert_eq!(group_of("NOUNDERSCORE"), "NOUNDERSCORE");
    }

    #[test]
    fn pipes_are_escaped() {
        assert_eq!(escape("a | b"), "a \\| b");
    }
}
