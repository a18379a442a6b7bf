//! Golden tests of the reproduction's reports: `tests/golden/reproduce/`
//! holds a `report.json` and the `report.md` that the binary of 9763f53
//! wrote beside it (`gpuevo reproduce --evolutions 2 --generations 3
//! --test-runs 50 --backend cpu`). The report is read back as data and
//! rendered again: every preset's Markdown section must be the golden
//! text byte for byte (a swapped column, a changed format or a wrong
//! verdict fails it), and the paper check recomputed from the report's
//! numbers must give the golden rows and counts.

use gpuevo::config::PresetKind;
use gpuevo::experiments::paper_check::{self, Tol, Verdict};
use gpuevo::experiments::reproduce::{preset_markdown, PresetReport, Report};

const JSON: &str = include_str!("../golden/reproduce/report.json");
const MD: &str = include_str!("../golden/reproduce/report.md");

fn report() -> Report {
    serde_json::from_str(JSON).expect("the golden report reads back")
}

fn kinds() -> [(PresetKind, &'static str); 2] {
    [(PresetKind::Low, "low"), (PresetKind::High, "high")]
}

/// The golden section of preset `name`: from its heading to the next
/// preset's (or the line over every preset).
fn golden_section(name: &str) -> &'static str {
    let start = MD
        .find(&format!("\n## Preset {name} "))
        .expect("the preset's heading");
    let rest = &MD[start + 1..];
    let end = rest
        .find("\n## Preset ")
        .or_else(|| rest.find("\nPaper check over every preset"))
        .expect("the section's end");
    &MD[start..start + 1 + end]
}

#[test]
fn preset_sections_render_as_the_golden_markdown() {
    let r = report();
    for (kind, name) in kinds() {
        let got = preset_markdown(kind, &r.presets[name]);
        let want = golden_section(name);
        if got != want {
            let line = got
                .lines()
                .zip(want.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(got.lines().count().min(want.lines().count()));
            panic!(
                "preset {name}: line {} differs:\n got: {:?}\nwant: {:?}",
                line + 1,
                got.lines().nth(line),
                want.lines().nth(line)
            );
        }
    }
}

#[test]
fn the_paper_check_recomputed_from_the_report_is_the_golden_one() {
    let r = report();
    for (kind, name) in kinds() {
        let golden = &r.presets[name];
        let again: PresetReport = golden.clone().checked(kind);
        assert_eq!(again.paper_check, golden.paper_check, "{name}: rows");
        assert_eq!(again.paper_check_sets, golden.paper_check_sets, "{name}");
        assert_eq!(
            (
                again.paper_check_matched,
                again.paper_check_differs,
                again.paper_check_missing,
                again.paper_check_inconsistent
            ),
            (
                golden.paper_check_matched,
                golden.paper_check_differs,
                golden.paper_check_missing,
                golden.paper_check_inconsistent
            ),
            "{name}: counts"
        );
    }
}

/// Every golden verdict follows from its value and tolerance.
#[test]
fn every_golden_verdict_is_consistent_with_its_value_and_tolerance() {
    let r = report();
    for (_, name) in kinds() {
        assert_verdicts_consistent(name, &r.presets[name], 30);
    }
    let counts = paper_check::counts(&r.presets["low"].paper_check);
    assert!(counts.matched > 0 && counts.differs > 0, "{counts:?}");
}

/// Each paper-check row of `p` (rank-paired and as sets): a value that is
/// there matched exactly when its tolerance (parsed back from the text the
/// report prints) holds; a row without a value is missing (or the paper's
/// own row is inconsistent). At least `least` rows must be decidable from
/// their printed forms.
pub fn assert_verdicts_consistent(name: &str, p: &PresetReport, least: usize) {
    let mut decided = 0;
    for c in p.paper_check.iter().chain(&p.paper_check_sets) {
        let Some(ours) = c.ours else {
            assert!(
                matches!(c.verdict, Verdict::Missing | Verdict::Inconsistent),
                "{name}: {c:?}"
            );
            continue;
        };
        assert_ne!(c.verdict, Verdict::Missing, "{name}: {c:?}");
        let Some(holds) = tolerance_holds(&c.tolerance, &c.paper, ours) else {
            continue;
        };
        decided += 1;
        // (a cost shows the value of the reading it matched)
        assert_eq!(
            c.verdict == Verdict::Matched,
            holds,
            "{name} {}: {c:?}",
            c.quantity
        );
    }
    assert!(decided >= least, "{name}: only {decided} rows decidable");
}

/// Whether `ours` is within tolerance `tol` (as printed) of `paper` (as
/// printed); `None` where the printed forms do not carry the numbers
/// (ranges of a sample, the paper's words).
fn tolerance_holds(tol: &str, paper: &str, ours: f64) -> Option<bool> {
    let num = |s: &str| s.trim().parse::<f64>().ok();
    let pv = num(paper);
    let t = if let Some(x) = tol.strip_prefix("+-") {
        match x.strip_suffix('%') {
            Some(f) => Tol::Rel(num(f)? / 100.0),
            None => Tol::Abs(num(x)?),
        }
    } else if let Some(x) = tol.strip_prefix("< ") {
        Tol::Below(num(x)?)
    } else if let Some(x) = tol.strip_prefix("> ") {
        Tol::Above(num(x)?)
    } else if let Some(x) = tol.strip_prefix("within x") {
        Tol::Factor(num(x)?)
    } else if let Some(x) = tol.strip_prefix("in [") {
        let (lo, hi) = x.strip_suffix(']')?.split_once(", ")?;
        Tol::Within(num(lo)?, num(hi)?)
    } else {
        return None;
    };
    // the paper's value as printed: needed by all but the bounds
    let pv = match t {
        Tol::Below(_) | Tol::Above(_) | Tol::Within(..) => pv.unwrap_or(f64::NAN),
        _ => pv?,
    };
    // printed tolerances and values are rounded to 3 decimals: undecidable
    // within that rounding of the edge
    let edge = match t {
        Tol::Abs(a) => (ours - pv).abs() - a,
        Tol::Rel(f) => (ours - pv).abs() - f * pv.abs(),
        Tol::Below(b) => ours - b,
        Tol::Above(b) => b - ours,
        Tol::Factor(f) => (ours / pv).max(pv / ours) - f,
        Tol::Within(lo, hi) => (lo - ours).max(ours - hi),
        Tol::PaperIn(..) => return None,
    };
    if edge.abs() < 2e-3 {
        return None;
    }
    Some(t.holds(pv, ours))
}
