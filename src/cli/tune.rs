//! `armlock tune`: values of `--free` keys that meet `--requirements` and maximise
//! `--objective`; writes the tuned design and a before/after report.

use armlock::design::Design;
use armlock::requirements::{Requirements, Verdict};
use armlock::study::compare::compare;
use armlock::study::metrics::MetricSettings;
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
    /// Output folder (the tuned design NAME.toml, tune.md, tune.json, tune-bode.svg/png).
    #[arg(long, default_value = "armlock-tune")]
    out: PathBuf,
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
    std::fs::write(&toml_path, &out_text).map_err(|e| Error::io(&toml_path, e))?;
    // The written file (rounded values) is what ships: judge it, not the unrounded optimum.
    let after = problem.evaluate(&rounded);
    let tuned = Design::from_toml_str(&out_text, &toml_path.display().to_string())?;

    let json = json!({
        "design": design.name, "tuned": name, "objective": a.objective,
        "requirements": origin, "seed": a.seed, "starts": a.starts, "evals_per_start": a.evals,
        "evaluations": t.evaluations,
        "free": problem.free, "values": rounded,
        "before": t.before, "after": after,
        "per_start": t.per_start.iter().map(|p| json!({"values": p.values, "violation": p.violation, "objective": p.objective})).collect::<Vec<_>>(),
    });
    let jp = a.out.join("tune.json");
    std::fs::write(&jp, serde_json::to_string_pretty(&json)?).map_err(|e| Error::io(&jp, e))?;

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
    let mp = a.out.join("tune.md");
    std::fs::write(&mp, md).map_err(|e| Error::io(&mp, e))?;
    let c = compare(&[design.clone(), tuned], &MetricSettings::without_pulling())?;
    c.bode().save(&a.out, "tune-bode")?;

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
