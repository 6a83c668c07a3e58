//! Issue 15 item 3 and issue 14 item 18: every figure the commands write passes the figure
//! check (no legend over data, at least three labelled ticks per axis), and the runs
//! `armlock reproduce` writes hold only their model's channels. The commands run with
//! `ARMLOCK_STRICT_FIGURES=1`, under which a figure failing the check is an error.

use armlock::plot::{Figure, Legend, Panel, Series, STRICT_ENV};
use std::path::{Path, PathBuf};

fn strict(args: &[&str], out: &Path) {
    crate::common::cli::succeed(
        crate::common::cli::armlock()
            .args(args)
            .arg("--out")
            .arg(out)
            .env(STRICT_ENV, "1"),
        args,
    );
}

/// The `.svg` files directly in `dir`, by stem.
fn svgs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "svg").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    v.sort();
    v
}

#[test]
fn the_strict_mode_refuses_a_figure_failing_the_check() {
    // A legend placed in the top right corner, on a line near the top of the plot.
    let x = [0.0, 10.0];
    let fig = Figure::new("bad").panel(
        Panel::linear("x", "y")
            .series(Series::line("near the top", x, [1.97, 1.97]))
            .series(Series::line("bottom", x, [0.0, 0.0]))
            .x_range(0.0, 10.0)
            .y_range(0.0, 2.0)
            .legend(Legend::TopRight),
    );
    assert!(!fig.check().unwrap().is_empty());
    let dir = tempfile::tempdir().unwrap();
    let e = fig.save_checked(dir.path(), "bad").unwrap_err().to_string();
    assert!(e.contains("bad.svg") && e.contains("legend covers"), "{e}");
    assert!(!dir.path().join("bad.svg").exists());
}

#[test]
fn doppler_and_analyze_figures_pass_the_check() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("doppler");
    strict(&["doppler"], &d);
    assert_eq!(svgs(&d), ["doppler_asd", "doppler_series"]);
    // `armlock analyze` of grace-fo, strict, shared with other tests (common/shared.rs).
    let s = svgs(&crate::common::shared::analyzed("grace-fo").dir);
    assert!(s.len() >= 3, "analyze wrote {s:?}");
}

/// Every `manifest.json` below `dir`.
fn manifests(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            manifests(&p, out);
        } else if p.file_name().is_some_and(|n| n == "manifest.json") {
            out.push(p);
        }
    }
}

#[test]
fn reproduce_figures_pass_the_check_and_econ_runs_hold_only_their_channels() {
    // `reproduce --quick`, strict, shared with other tests (common/shared.rs): it succeeded,
    // and under the strict check a page figure with any problem is an error before it is
    // written (`report::write`), so every figure written passed.
    let out = &crate::common::shared::reproduced().dir;
    let s = svgs(out);
    for want in [
        "bode",
        "nyquist",
        "doppler",
        "pulling",
        "asd",
        "table2",
        "lock-transient",
    ] {
        assert!(s.iter().any(|x| x == want), "{want} missing from {s:?}");
    }
    for stem in &s {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(
            !svg.contains("sqrt(Hz)"),
            "{stem}: labels write √Hz, not sqrt(Hz)"
        );
    }
    let mut m = Vec::new();
    manifests(&out.join("runs"), &mut m);
    let (mut econ, mut hifi) = (0, 0);
    for path in &m {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let listed: Vec<String> = v["channels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["name"].as_str().unwrap().to_string())
            .filter(|c| c != "t")
            .collect();
        let npz = path.with_file_name("run.npz");
        let npz = armlock::sim::output::Npz::open(&npz).unwrap();
        let mut stored: Vec<String> = npz.names().to_vec();
        stored.retain(|n| n != "t");
        let mut want = listed.clone();
        want.sort();
        stored.sort();
        // The archive holds exactly what the manifest lists.
        assert_eq!(stored, want, "{}", path.display());
        // ... which is the model's own channel list (the registry, not the writer).
        let entry = armlock::sim::model_named(v["model"].as_str().unwrap()).unwrap();
        let mut model: Vec<String> = entry
            .channels
            .iter()
            .enumerate()
            .filter(|(i, _)| !entry.absent.contains(i))
            .map(|(_, c)| c.to_string())
            .collect();
        model.sort();
        assert_eq!(want, model, "{}", path.display());
        match entry.name {
            "econ" => {
                econ += 1;
                assert!(!listed.iter().any(|c| c.contains("repeater")), "{listed:?}");
            }
            _ => {
                hifi += 1;
                assert!(listed.iter().any(|c| c == "repeater"), "{listed:?}");
            }
        }
    }
    assert!(econ >= 2 && hifi >= 2, "{econ} econ and {hifi} hifi runs");
}

#[test]
fn lisa_study_figures_pass_the_check() {
    // Run once with the figure check strict, shared with lisa::the_lisa_study_report_...
    let s = svgs(&crate::common::shared::lisa_study().dir);
    assert!(s.len() >= 4, "{s:?}");
}
