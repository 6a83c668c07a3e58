//! `armlock tune`: values of `--free` keys that meet `--requirements` and maximise
//! `--objective`; writes the tuned design and a before/after report.

use armlock::design::Design;
use armlock::requirements::{Requirements, Verdict};
use armlock::study::compare::compare;
use armlock::study::floor::conflict;
use armlock::study::metrics::MetricSettings;
use armlock::study::pareto::{front, Sweep};
use armlock::study::tune::{
    round_sig, tune, tuned_text, Free, Objective, Point, Problem, OBJECTIVES,
};
use armlock::Error;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `armlock tune`.
#[derive(clap::Args, Debug)]
#[command(next_help_heading = super::OPTIONS, after_help = super::AFTER_HELP)]
pub struct Args {
    /// Design: a preset name or a design file.
    #[arg(long, default_value = "grace-fo")]
    design: String,
    /// A freed key, `KEY` (a factor 10 either side) or `KEY=lo:hi` (repeatable).
    #[arg(long, value_name = "KEY[=lo:hi]", required = true)]
    free: Vec<String>,
    /// Requirements file (a `[requirements]` table).
    #[arg(long)]
    requirements: PathBuf,
    /// What to maximise.
    #[arg(long, default_value = "min-suppression:1:10", help = format!("What to maximise: {OBJECTIVES}"))]
    objective: String,
    /// Name of the tuned design (default: the design's name + "-tuned").
    #[arg(long)]
    name: Option<String>,
    /// Number of starts (the first is the design itself).
    #[arg(long, default_value_t = 8)]
    starts: usize,
    /// Evaluations per start.
    #[arg(long, default_value_t = 400)]
    evals: usize,
    /// Seed of the random starts.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Skip the Doppler pulling (faster; a pulling requirement then fails as unmeasured).
    #[arg(long)]
    no_doppler: bool,
    /// Output folder (the tuned design NAME.toml, tune.md, tune.json, tune-bode.svg/png;
    /// with --pareto: pareto.csv, pareto.json, pareto.svg/png).
    #[arg(long, default_value = "armlock-tune")]
    out: PathBuf,
    /// A Pareto front instead of one tuning: `REQ=v1,v2,...` tunes once per value of that
    /// requirement's limit (max_enhancement_db, max_pulling_hz, min_phase_margin_deg,
    /// lower_ugf_hz.min/max, lower_pm_deg.min/max) and draws the worst predicted locked noise
    /// over the curve's band against it, with the floor no master controller goes below.
    #[arg(long, value_name = "REQ=v1,v2,...")]
    pareto: Option<String>,
    #[arg(long, help = super::JSON_HELP)]
    json: bool,
}

fn put(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    armlock::io::write_bytes_atomic(path, text)?;
    Ok(())
}

/// `--pareto`: one tuning per value; pareto.csv/json and the figure.
fn run_pareto(a: &Args, problem: &Problem, spec: &str, pb: &ProgressBar) -> anyhow::Result<()> {
    let sweep = Sweep::parse(spec)?;
    pb.set_length((a.starts * a.evals * sweep.values.len()) as u64);
    let f = front(problem, &sweep, &|| pb.inc(1))?;
    pb.finish_and_clear();
    std::fs::create_dir_all(&a.out).map_err(|e| Error::io(&a.out, e))?;
    let keys: Vec<String> = problem.free.iter().map(|f| f.key.clone()).collect();
    let cmd: Vec<String> = std::env::args().collect();
    let csv = format!("# {}\n{}", cmd.join(" "), f.csv(&keys));
    put(&a.out.join("pareto.csv"), &csv)?;
    let j = json!({
        "command_line": cmd, "design": problem.design.name, "objective": a.objective,
        "free": problem.free, "front": f,
    });
    let text = serde_json::to_string_pretty(&j)?;
    put(&a.out.join("pareto.json"), &(text.clone() + "\n"))?;
    let fig = f.figure(&a.objective);
    let problems = fig.check()?;
    if !problems.is_empty() {
        eprintln!("warning: pareto figure: {problems:?}");
    }
    fig.save(&a.out, "pareto")?;
    if a.json {
        println!("{text}");
        return Ok(());
    }
    for p in &f.points {
        println!(
            "{} = {}: worst locked noise {:.2} Hz/rtHz at {:.3} Hz, objective {:.4}, {}",
            sweep.limit,
            p.limit,
            p.worst_noise.0,
            p.worst_noise.1,
            p.point.objective,
            status(&p.point).replace("every requirement", "every requirement but the curves"),
        );
    }
    for c in &f.conflicts {
        println!(
            "{}: floor {:.2} Hz/rtHz at {:.3} Hz for any master controller (limit {:.2}){}",
            c.name,
            c.floor,
            c.worst_hz,
            c.limit,
            c.above.map_or(String::new(), |(lo, hi)| format!(
                ": cannot be met from {lo:.4} to {hi:.4} Hz"
            ))
        );
    }
    println!("wrote {}", a.out.display());
    Ok(())
}

fn verdict_rows(b: &[Verdict], a: &[Verdict]) -> String {
    let mut s = String::from(
        "| requirement | limit | before | pass | after | pass |\n|---|---|---|---|---|---|\n",
    );
    for v in a {
        let old = b.iter().find(|x| x.name == v.name);
        let ok = |p: bool| if p { "yes" } else { "**no**" };
        s.push_str(&format!(
            "| {} | {:.6} | {} | {} | {:.6} | {} |\n",
            v.name,
            v.limit,
            old.map_or("-".into(), |o| format!("{:.6}", o.measured)),
            old.map_or("-", |o| ok(o.pass)),
            v.measured,
            ok(v.pass)
        ));
    }
    s
}

fn status(p: &Point) -> String {
    let failed: Vec<&str> = p
        .verdicts
        .iter()
        .filter(|v| !v.pass)
        .map(|v| v.name.as_str())
        .collect();
    if failed.is_empty() {
        "meets every requirement".into()
    } else {
        format!("fails {}", failed.join(", "))
    }
}

/// Runs `armlock tune ...`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let design = Design::load(&a.design)?;
    let origin = a.requirements.display().to_string();
    let text =
        std::fs::read_to_string(&a.requirements).map_err(|e| Error::io(&a.requirements, e))?;
    let requirements = Requirements::from_toml_str(&text, &origin)?;
    let objective = Objective::parse(&a.objective)?;
    let free = a
        .free
        .iter()
        .map(|s| Free::parse(s, &design))
        .collect::<Result<Vec<_>, _>>()?;
    if a.starts == 0 || a.evals < free.len() + 2 {
        return Err(Error::input(
            "--starts/--evals",
            "expected >= 1 start and > n+1 evaluations",
        )
        .into());
    }
    let mut settings = if a.no_doppler {
        MetricSettings::without_pulling()
    } else {
        MetricSettings::with_shipped_day()?
    };
    if let Objective::MinSuppression(lo, hi) = objective {
        settings.band = (lo, hi);
    }
    let problem = Problem {
        design: design.clone(),
        free,
        requirements,
        objective,
        settings,
        starts: a.starts,
        max_evals: a.evals,
        seed: a.seed,
    };
    if let Some(spec) = &a.pareto {
        let pb = if std::io::stderr().is_terminal() {
            ProgressBar::new(0)
        } else {
            ProgressBar::hidden()
        };
        return run_pareto(&a, &problem, spec, &pb);
    }
    let pb = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new((a.starts * a.evals) as u64);
        if let Ok(st) =
            ProgressStyle::with_template("{bar:40} {pos}/{len} evaluations [{elapsed_precise}]")
        {
            b.set_style(st);
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let t = tune(&problem, &|| pb.inc(1))?;
    pb.finish_and_clear();

    let name = a
        .name
        .clone()
        .unwrap_or_else(|| format!("{}-tuned", design.name));
    let keys: Vec<String> = problem.free.iter().map(|f| f.key.clone()).collect();
    let description = format!(
        "{} tuned by `armlock tune` (freed: {}; objective {}; requirements {})",
        design.name,
        keys.join(", "),
        a.objective,
        origin
    );
    let rounded: Vec<f64> = t.best.values.iter().map(|&v| round_sig(v)).collect();
    let out_text = tuned_text(
        &design.source_text,
        &problem.free,
        &rounded,
        &name,
        &description,
    )?;
    std::fs::create_dir_all(&a.out).map_err(|e| Error::io(&a.out, e))?;
    let toml_path = a.out.join(format!("{name}.toml"));
    put(&toml_path, &out_text)?;
    // The written file (rounded values) is what ships: judge it, not the unrounded optimum.
    let after = problem.evaluate(&rounded);
    let tuned = Design::from_toml_str(&out_text, &toml_path.display().to_string())?;
    // The floor of each curve requirement: set by the repeater, the arm and the noise, so
    // the same for every value of the free keys (docs/tuning.md, "The conflict").
    let tuned_sys = armlock::system::System::from_design(&tuned)?;
    let floor = problem
        .requirements
        .curves
        .iter()
        .enumerate()
        .map(|(i, c)| {
            c.resolve(&format!("requirements.curves[{i}]"))
                .map(|c| conflict(&tuned_sys, &c))
        })
        .collect::<Result<Vec<_>, _>>()?;

    let json = json!({
        "design": design.name, "tuned": name, "objective": a.objective,
        "requirements": origin, "seed": a.seed, "starts": a.starts, "evals_per_start": a.evals,
        "evaluations": t.evaluations,
        "free": problem.free, "values": rounded,
        "before": t.before, "after": after,
        "per_start": t.per_start.iter().map(|p| json!({"values": p.values, "violation": p.violation, "objective": p.objective})).collect::<Vec<_>>(),
        "floor": floor,
    });
    let json_text = serde_json::to_string_pretty(&json)?;
    put(&a.out.join("tune.json"), &(json_text.clone() + "\n"))?;

    let mut md = format!(
        "# {name}: `armlock tune` of {}\n\nObjective `{}`: {:.6} before, {:.6} after. Requirements `{origin}`.\n\
         Before: {}. After: {}.\n\n| key | bounds | before | after |\n|---|---|---|---|\n",
        design.name,
        a.objective,
        t.before.objective,
        after.objective,
        status(&t.before),
        status(&after)
    );
    for (f, v) in problem.free.iter().zip(&rounded) {
        md.push_str(&format!(
            "| {} | {}:{} | {} | {} |\n",
            f.key, f.lo, f.hi, f.start, v
        ));
    }
    md.push('\n');
    md.push_str(&verdict_rows(&t.before.verdicts, &after.verdicts));
    md.push_str(&format!(
        "\n{} starts x {} evaluations (seed {}), {} evaluations in all.\n",
        a.starts, a.evals, a.seed, t.evaluations
    ));
    for c in &floor {
        md.push_str(&format!(
            "\nFloor of `{}` for any master controller: {:.4} Hz/sqrt(Hz) at {:.4} Hz \
             (limit {:.4}){}.\n",
            c.name,
            c.floor,
            c.worst_hz,
            c.limit,
            c.above.map_or(String::new(), |(lo, hi)| format!(
                ": no controller meets it from {lo:.4} to {hi:.4} Hz"
            ))
        ));
    }
    put(&a.out.join("tune.md"), &md)?;
    let c = compare(&[design.clone(), tuned], &MetricSettings::without_pulling())?;
    c.bode().save(&a.out, "tune-bode")?;
    if a.json {
        println!("{json_text}");
        return Ok(());
    }

    println!("{}: {} -> {}", name, status(&t.before), status(&after));
    for (f, v) in problem.free.iter().zip(&rounded) {
        println!("  {} = {} (was {})", f.key, v, f.start);
    }
    println!(
        "objective {}: {:.6} -> {:.6}",
        a.objective, t.before.objective, after.objective
    );
    println!(
        "wrote {} and the report in {}",
        toml_path.display(),
        a.out.display()
    );
    Ok(())
}
