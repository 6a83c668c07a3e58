//! Bad design input: every kind gives an `Error::Input` naming the file and the key, and the
//! binary exits with code 2 without panicking.

use armlock::design::{preset_names, Design};
use armlock::Error;
use std::process::Command;

const BASE: &str = r#"controller = "A * B^2"
[stages.A]
type = "gain"
k = 2.0
[stages.B]
type = "zpk"
k = 1.0
poles_hz = [1.0, 2.0]
"#;

/// `(what, file text, the origin must end with this, the message must contain this)`.
fn cases() -> Vec<(&'static str, String, &'static str, &'static str)> {
    let b = BASE;
    let r = |from: &str, to: &str| {
        assert!(b.contains(from), "{from}");
        b.replacen(from, to, 1)
    };
    vec![
        ("syntax", format!("{b}x = = 3\n"), "bad.toml:9:5", "extra `=`"),
        ("unknown top-level key", format!("foo = 1\n{b}"), "bad.toml:1:1", "unknown field `foo`"),
        ("unknown stage key", r("poles_hz", "polse_hz"), ":8:1: stages.B", "unknown field `polse_hz`"),
        ("unknown stage type", r("\"zpk\"", "\"zpkk\""), ": stages.B.type", "unknown variant `zpkk`"),
        ("key the type does not take", r("type = \"gain\"", "type = \"differentiator\""), ": stages.A.k", "takes no other keys"),
        ("missing type", r("type = \"gain\"\n", ""), ":2:1: stages.A", "missing field `type`"),
        ("bad convention", r("k = 1.0", "convention = \"dc\""), ": stages.B.convention", "dc-normalized"),
        ("negative pole", r("1.0, 2.0", "1.0, -2.0"), ":8:18: stages.B.poles_hz[1]", "right half plane"),
        ("NaN pole", r("1.0, 2.0", "1.0, nan"), ": stages.B.poles_hz[1]", "finite"),
        ("infinite gain", r("k = 2.0", "k = inf"), ": stages.A.k", "finite"),
        ("string pole", r("1.0, 2.0", "1.0, \"x\""), ": stages.B.poles_hz", "a frequency in Hz"),
        ("pair with unknown key", r("1.0, 2.0", "{ f_hz = 3.0, qq = 1 }"), ": stages.B.poles_hz", "unknown field `qq`"),
        ("pair with q <= 0", r("1.0, 2.0", "{ f_hz = 3.0, q = 0 }"), ": stages.B.poles_hz[0].q", "right half plane"),
        ("pair at 0 Hz", r("1.0, 2.0", "{ f_hz = 0, q = 1 }"), ": stages.B.poles_hz[0].f_hz", "f_hz > 0"),
        ("zero tau", format!("{b}[link]\ntau_s = 0\n"), ":10:9: link.tau_s", "> 0"),
        ("negative econ pole", format!("{b}[link.economized]\npoles_hz = [300, -1]\n"), ": link.economized.poles_hz[1]", "> 0"),
        ("unknown econ key", format!("{b}[link.economized]\npole_hz = 3\n"), ": link.economized", "unknown field `pole_hz`"),
        ("zero ugf", format!("{b}[repeater]\nugf_hz = 0.0\n"), ": repeater.ugf_hz", "> 0"),
        ("inf actuator", format!("{b}[actuator]\npole_hz = inf\n"), ": actuator.pole_hz", "finite"),
        ("noise exponent", format!("{b}[noise.laser]\nasd_at_1hz = 1\nexponent = 3\n"), ": noise.laser.exponent", "-2, -1, 0, 1 or 2"),
        ("fractional exponent", format!("{b}[noise.laser]\nasd_at_1hz = 1\nexponent = -1.5\n"), ": noise.laser.exponent", "i32"),
        ("zero asd", format!("{b}[noise.shot]\nasd_at_1hz = 0\nexponent = 1\n"), ": noise.shot.asd_at_1hz", "> 0"),
        ("negative rate", format!("{b}[sim]\nhifi_rate_hz = -1\n"), ": sim.hifi_rate_hz", "> 0"),
        ("zero econ rate", format!("{b}[sim]\necon_rate_hz = 0\n"), ": sim.econ_rate_hz", "> 0"),
        ("negative lock time", format!("{b}[sim]\nlock_time_s = -1\n"), ": sim.lock_time_s", ">= 0"),
        ("unknown sim key", format!("{b}[sim]\nrate = 1\n"), ": sim", "unknown field `rate`"),
        ("empty parallel", format!("{b}[stages.C]\ntype = \"parallel\"\nbranches = []\n"), ": stages.C.branches", "at least one branch"),
        ("bad branch", format!("{b}[stages.C]\ntype = \"parallel\"\nbranches = [{{ k = 1 }}, {{ k = 1, poles_hz = [-5] }}]\n"), ": stages.C.branches[1].poles_hz[0]", "right half plane"),
        ("unknown branch key", format!("{b}[stages.C]\ntype = \"parallel\"\nbranches = [{{ k = 1, pole = 5 }}]\n"), ": stages.C.branches", "unknown field `pole`"),
        ("unknown stage in expression", r("A * B^2", "A * C^2"), ":1:19: controller", "unknown stage `C`; known stages: A, B"),
        ("unknown stage in economized", format!("economized_controller = \"A * Q\"\n{b}"), ":1:30: economized_controller", "unknown stage `Q`"),
        ("malformed expression", r("A * B^2", "A * (B + ^2"), ":1:24: controller", "unexpected `^`"),
        ("power without integer", r("A * B^2", "A * B^x"), ":1:21: controller", "integer power"),
        ("empty expression", r("A * B^2", ""), ": controller", "empty expression"),
        ("missing controller", r("controller = \"A * B^2\"\n", ""), "bad.toml:1:1", "missing field `controller`"),
        ("bad stage name", format!("{b}[stages.\"C-1\"]\ntype = \"differentiator\"\n"), ": stages.C-1", "cannot be used in an expression"),
    ]
}

#[test]
fn every_bad_input_is_an_input_error_naming_the_key() {
    assert!(Design::from_toml_str(BASE, "bad.toml").is_ok());
    for (what, text, at, says) in cases() {
        let e = Design::from_toml_str(&text, "bad.toml").expect_err(what);
        assert_eq!(e.exit_code(), 2, "{what}");
        let Error::Input { origin, message } = &e else {
            panic!("{what}: {e:?}")
        };
        assert!(origin.starts_with("bad.toml"), "{what}: {origin}");
        assert!(
            origin.ends_with(at),
            "{what}: origin {origin:?}, want ..{at:?}"
        );
        assert!(message.contains(says), "{what}: {message}");
    }
}

#[test]
fn short_user_file_takes_model_defaults() {
    let d = Design::from_toml_str(BASE, "dir/short.toml").unwrap();
    let g = Design::default();
    assert_eq!(d.name, "short");
    assert_eq!(d.link, g.link);
    assert_eq!(d.repeater, g.repeater);
    assert_eq!(d.actuator, g.actuator);
    assert_eq!(d.noise, g.noise);
    assert_eq!(d.sim, g.sim);
    assert_eq!(d.economized_controller, None);
    assert_eq!(d.economized_controller_lti(), None);
    // docs/model.md's numbers, stated independently of the presets.
    assert_eq!(
        (d.link.tau_s, d.repeater.ugf_hz, d.actuator.pole_hz),
        (1.8e-3, 35e3, 100e3)
    );
    assert_eq!(
        (
            d.noise.get("laser").unwrap().law.asd_at_1hz,
            d.noise.get("laser").unwrap().law.exponent
        ),
        (40e3, -1)
    );
    assert_eq!(
        (
            d.noise.get("shot").unwrap().law.asd_at_1hz,
            d.noise.get("shot").unwrap().law.exponent
        ),
        (43e-6, 1)
    );
    assert_eq!(
        (d.sim.hifi_rate_hz, d.sim.econ_rate_hz, d.sim.lock_time_s),
        (100e3, 4e3, 5e-3)
    );
}

#[test]
fn improper_controller_and_roots_at_origin_are_accepted() {
    let text = "controller = \"D^3 * I\"\n[stages.D]\ntype = \"differentiator\"\n[stages.I]\ntype = \"zpk\"\nconvention = \"dc-normalized\"\npoles_hz = [0]\n";
    let d = Design::from_toml_str(text, "x.toml").unwrap();
    // s^3 / s = s^2.
    let s = num_complex::Complex64::new(0.0, 2.0 * std::f64::consts::PI * 3.0);
    let h = d.controller_lti().eval(s);
    assert!((h - s * s).norm() < 1e-12 * (s * s).norm());
}

#[test]
fn missing_file_names_the_path_and_lists_presets() {
    let e = Design::load("no/such/design.toml").unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(msg.starts_with("no/such/design.toml"), "{msg}");
    for n in preset_names() {
        assert!(msg.contains(n), "{msg}");
    }
}

#[test]
fn a_file_is_read_like_a_preset() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.toml");
    std::fs::write(&path, armlock::design::PRESETS[0].1).unwrap();
    let d = Design::load(path.to_str().unwrap()).unwrap();
    let p = Design::preset("grace-fo").unwrap();
    assert_eq!(d.stages, p.stages);
    assert_eq!(d.controller, p.controller);
    assert_eq!(d.origin, path.to_str().unwrap());
}

fn armlock(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
        .args(args)
        .output()
        .expect("run armlock")
}

#[test]
fn cli_list_and_show() {
    let out = armlock(&["design", "list"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for n in preset_names() {
        assert!(text.lines().any(|l| l.starts_with(n)), "{text}");
    }
    // `show NAME` prints the preset file itself, which reads back as the same design.
    let out = armlock(&["design", "show", "table2"]);
    assert!(out.status.success());
    let shown = String::from_utf8(out.stdout).unwrap();
    let d = Design::from_toml_str(&shown, "shown.toml").unwrap();
    assert_eq!(d.stages, Design::preset("table2").unwrap().stages);
    // `show FILE` prints the parsed design.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.toml");
    std::fs::write(&path, BASE).unwrap();
    let out = armlock(&["design", "show", path.to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("controller            = A * B^2"), "{text}");
    assert!(text.contains("B: zpk [zpk] k = 1; poles 1, 2 Hz"), "{text}");
}

#[test]
fn cli_bad_input_exits_2_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let mut files = vec![];
    for (i, (what, text, at, _)) in cases().into_iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        files.push((what, path, at));
    }
    // A few representative kinds through the binary (each run costs a process start).
    for (what, path, at) in files.iter().step_by(5) {
        let out = armlock(&["design", "show", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert!(
            err.contains(at.trim_start_matches("bad.toml")),
            "{what}: {err}"
        );
    }
    let out = armlock(&["design", "show", "nonexistent-design"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("grace-fo, table2"));
}
