//! `rovpilot plot`: every figure written as SVG and PNG, files a browser or
//! image viewer opens (checked by their headers and content), and bad
//! requests refused with the reason.

mod common;

use common::rovpilot;

#[test]
fn all_figures_in_both_formats() {
    let dir = common::temp_dir("plots");
    let o = rovpilot(
        &[
            "plot", "all", "--format", "both", "--runs", "2", "--out", "figs",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["steps", "bode", "inertia", "root-locus", "ga-scatter"] {
        let svg = std::fs::read_to_string(dir.join(format!("figs/{f}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}.svg"
        );
        let png = std::fs::read(dir.join(format!("figs/{f}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{f}.png");
        // IHDR: width 900 pixels.
        assert_eq!(
            u32::from_be_bytes([png[16], png[17], png[18], png[19]]),
            900
        );
    }
    let steps = std::fs::read_to_string(dir.join("figs/steps.svg")).unwrap();
    for name in [
        "Root-locus 230/90",
        "LQR",
        "GA 260/70",
        "MPA 300/82",
        "control effort",
    ] {
        assert!(steps.contains(name), "steps.svg lacks {name}");
    }
    let bode = std::fs::read_to_string(dir.join("figs/bode.svg")).unwrap();
    assert!(
        bode.contains("phase margin 49.6"),
        "bode.svg lacks the GA margin"
    );
}

#[test]
fn one_file_by_name_and_refusals() {
    let dir = common::temp_dir("plots-one");
    let o = rovpilot(
        &[
            "plot",
            "steps",
            "--plant",
            "armax",
            "--pi",
            "Mine=280/60",
            "--out",
            "mine.png",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::metadata(dir.join("mine.png")).unwrap().len() > 10_000);
    let o = rovpilot(&["plot", "bode", "--out", "x.jpg"], &dir);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains(".svg or .png"));
    let o = rovpilot(&["plot", "root-locus", "--zeta", "1.5"], &dir);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--zeta"));
}
