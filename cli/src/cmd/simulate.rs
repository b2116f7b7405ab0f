//! `simulate SYSTEM`, and the main job: the tiptoebot case of Sect. 5 next to the project's
//! best tiptoebot controller.

use crate::options::{SimArgs, SwitchArg};
use crate::report;
use crate::setup::{run_with_progress, setup};
use anyhow::{Context, Result};
use controller::conditions;
use dynamics_api::{System, Visitor};
use std::path::{Path, PathBuf};

/// `simulate`: the shared simulation options and the outputs only this command writes.
#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimArgs,
    /// Write a self-contained HTML report (mechanism animated, plots, tables) to this file.
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Write an animated GIF of the mechanism (the first 10 s, real time) to this file.
    #[arg(long)]
    pub gif: Option<PathBuf>,
}

/// Points per axis of the Theorem 2 grid in the HTML report: 41 as `check-gains` for up to
/// two active coordinates, fewer beyond (the grid has `m^(N+1)` points).
fn report_grid(n: usize) -> usize {
    if n <= 2 {
        41
    } else {
        15
    }
}

/// How a run is reported.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Job {
    /// `simulate SYSTEM ...`.
    Command,
    /// A run of the main job: the summary and Theorem 2 report printed (`verbose`) or not,
    /// `report.html` written into `--out`.
    Main { verbose: bool },
}

/// What the main job's side-by-side shows of one run.
struct Row {
    summary: serde_json::Value,
    theorem: Option<[bool; 3]>,
}

struct SimulateV(Args, Job);

impl Visitor for SimulateV {
    type Output = Result<Row>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<Row> {
        let (args, job) = (self.0, self.1);
        let default_run = job != Job::Command;
        let verbose = job != (Job::Main { verbose: false });
        let a = &args.sim;
        let st = setup(s, a)?;
        if let Some(dir) = &a.out {
            crate::ranges::out_dir(dir)?;
        }
        for (option, path) in [("--html", &args.html), ("--gif", &args.gif)] {
            if let Some(p) = path {
                crate::ranges::out_file(option, p)?;
            }
        }
        let run = run_with_progress(s, &st, s.info().name)?;
        let sum = run.summary(Some(&st.rule));
        let js = report::json::summary_json(s, s.info().name, &st, &run, &sum);
        if a.json {
            println!("{js}");
        } else if verbose {
            print!("{}", report::text::summary_text(s, &st, &run, &sum));
        }
        let html = args.html.clone().or_else(|| {
            default_run
                .then(|| a.out.as_ref().map(|d| d.join("report.html")))
                .flatten()
        });
        let theorem = (default_run || html.is_some()).then(|| {
            let tr = (sum.min_cond_i, sum.t_min_cond_i);
            let grid = if default_run { 41 } else { report_grid(N) };
            conditions::check(s, &st.ls, &st.x0, grid, Some(tr))
        });
        if default_run && verbose {
            if let Some(rep) = &theorem {
                println!("{rep}");
            }
        }
        if let Some(dir) = &a.out {
            report::csv::write_csv(dir, s, &run, &js)?;
            let t_first = 10.0f64.min(sum.t_final);
            report::figures::write_figures(dir, s, &st, &run, t_first, "", "first seconds")?;
            report::figures::write_figures(dir, s, &st, &run, sum.t_final, "_full", "whole run")?;
            if !a.json {
                println!("wrote {}/{{timeseries.csv, events.csv, summary.json, fig2, fig3, torque (.png, .svg), *_full}}", dir.display());
            }
        }
        if let Some(path) = &html {
            let bytes = report::html::write_html(path, s, &st, &run, &js, theorem.as_ref())?;
            if !a.json {
                println!("wrote {} ({:.2} MB)", path.display(), bytes as f64 / 1e6);
            }
        }
        if let Some(path) = &args.gif {
            let frames = report::gif::write_gif(path, s, &run)?;
            if !a.json {
                println!("wrote {} ({frames} frames)", path.display());
            }
        }
        Ok(Row {
            summary: js,
            theorem: theorem.map(|r| [r.i.pointwise_holds(), r.ii.holds(), r.iii_holds()]),
        })
    }
}

/// `simulate SYSTEM ...`.
pub fn run(a: Args) -> Result<()> {
    let name = a.sim.system.clone();
    super::visit(&name, SimulateV(a, Job::Command))?.map(drop)
}

/// The gains of the project's best tiptoebot controller: what `tune tiptoebot --torque-limit 11
/// --starts-over "th1=-0.1:0.1 th1_dot=-0.1:0.1" --starts 24 --quantile 1` found under the
/// basin switch, from the previous best set (docs/results/catch.md): every start of the
/// 200-start sweep around (37) caught.
pub const BEST_TIPTOEBOT_GAINS: &str = "kp=45.85,23.32 kd=2.71,1.001 kc=1.165,0.09766 ke=2.2";

/// The LQR weights `tune` chose with [`BEST_TIPTOEBOT_GAINS`] (Bryson's `Q`, `R` times 0.1,
/// the scaling a second tune over 48 starts picked).
pub const BEST_TIPTOEBOT_LQR: ([f64; 6], [f64; 2]) =
    ([400.0, 400.0, 400.0, 3.893, 3.893, 3.893], [103.8, 103.8]);

/// Where the main job copies the best run's GIF: the README's picture.
pub const BEST_TIPTOEBOT_GIF: &str = "assets/tiptoebot-best.gif";

/// The project's best tiptoebot controller, as the main job runs it: [`BEST_TIPTOEBOT_GAINS`]
/// under an 11 N m limit, the LQR of [`BEST_TIPTOEBOT_LQR`] switched on its basin (with the
/// rollout check), held 5 s; output in `out/tiptoebot-best/`. Its command line:
/// `underactuated simulate tiptoebot --gains "<BEST_TIPTOEBOT_GAINS>" --torque-limit 11
/// --lqr-q 400,400,400,3.893,3.893,3.893 --lqr-r 103.8,103.8 --out out/tiptoebot-best`.
pub fn best_tiptoebot() -> SimArgs {
    SimArgs {
        gains: Some(BEST_TIPTOEBOT_GAINS.into()),
        torque_limit: Some(11.0),
        lqr_q: Some(BEST_TIPTOEBOT_LQR.0.to_vec()),
        lqr_r: Some(BEST_TIPTOEBOT_LQR.1.to_vec()),
        switch: SwitchArg::Basin,
        out: Some(PathBuf::from("out/tiptoebot-best")),
        ..SimArgs::tiptoebot()
    }
}

/// The main job: the tiptoebot of Sect. 5 with the paper's gains (summary and Theorem 2
/// report printed; CSV files, figures and `report.html` in `out/tiptoebot/`), then the
/// project's best controller for it ([`best_tiptoebot`], the same files in
/// `out/tiptoebot-best/` plus its GIF, copied to [`BEST_TIPTOEBOT_GIF`] when run from the
/// workspace's root), then the two side by side.
pub fn default_run() -> Result<()> {
    let paper = Args {
        sim: SimArgs::tiptoebot(),
        html: None,
        gif: None,
    };
    let paper = super::built("tiptoebot")?.visit(SimulateV(paper, Job::Main { verbose: true }))?;
    let sim = best_tiptoebot();
    let gif = sim.out.as_ref().map(|d| d.join("tiptoebot-best.gif"));
    let best = Args {
        sim,
        html: None,
        gif: gif.clone(),
    };
    let best = super::built("tiptoebot")?.visit(SimulateV(best, Job::Main { verbose: false }))?;
    if let Some(gif) = &gif {
        copy_to_assets(gif)?;
    }
    print!("{}", side_by_side(&paper, &best));
    Ok(())
}

/// Copies the best run's GIF to [`BEST_TIPTOEBOT_GIF`] when the current directory is the
/// workspace's root (it has `assets/DejaVuSans.ttf`); never through a symbolic link.
fn copy_to_assets(gif: &Path) -> Result<()> {
    let target = Path::new(BEST_TIPTOEBOT_GIF);
    let root = Path::new("assets/DejaVuSans.ttf");
    let is_link = |p: &Path| std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink());
    if !root.is_file() || is_link(Path::new("assets")) {
        return Ok(());
    }
    if is_link(target) {
        anyhow::bail!("{BEST_TIPTOEBOT_GIF} is a symbolic link: not written; remove it");
    }
    std::fs::copy(gif, target)
        .with_context(|| format!("cannot copy {} to {BEST_TIPTOEBOT_GIF}", gif.display()))?;
    println!("wrote {BEST_TIPTOEBOT_GIF}");
    Ok(())
}

/// The main job's closing table: the paper's gains against the best controller.
fn side_by_side(paper: &Row, best: &Row) -> String {
    let num = |v: &serde_json::Value, unit: &str| match v.as_f64() {
        Some(x) => format!("{x:.2}{unit}"),
        None => "never".to_string(),
    };
    let peaks = |v: &serde_json::Value| match v.as_array() {
        Some(xs) => xs
            .iter()
            .map(|x| x.as_f64().map_or("-".into(), |x| format!("{x:.2}")))
            .collect::<Vec<_>>()
            .join(", "),
        None => "-".into(),
    };
    let conds = |t: &Option<[bool; 3]>| match t {
        Some(c) => c
            .iter()
            .zip(["(i)", "(ii)", "(iii)"])
            .map(|(ok, n)| format!("{n} {}", if *ok { "holds" } else { "fails" }))
            .collect::<Vec<_>>()
            .join(", "),
        None => "-".into(),
    };
    let (p, b) = (&paper.summary, &best.summary);
    let rows: [(&str, String, String); 6] = [
        (
            "near the level set",
            num(&p["t_near_level_set"], " s"),
            num(&b["t_near_level_set"], " s"),
        ),
        (
            "caught (switch of a held catch)",
            num(&p["t_caught"], " s"),
            num(&b["t_caught"], " s"),
        ),
        (
            "brakings",
            p["brakings"].to_string(),
            b["brakings"].to_string(),
        ),
        (
            "peak |u| swing (N m)",
            peaks(&p["peak_torque_swing"]),
            peaks(&b["peak_torque_swing"]),
        ),
        (
            "peak |u| catch (N m)",
            peaks(&p["peak_torque_catch"]),
            peaks(&b["peak_torque_catch"]),
        ),
        ("Theorem 2", conds(&paper.theorem), conds(&best.theorem)),
    ];
    let mut out = String::from(
        "\nthe tiptoebot from (37): the paper's gains (38), against the project's best controller\n",
    );
    out += &format!(
        "  {:<32} {:<38} {}\n",
        "", "paper (38), no limit", "best, 11 N m, basin switch"
    );
    for (what, a, b) in rows {
        out += &format!("  {what:<32} {a:<38} {b}\n");
    }
    out += "  (out/tiptoebot/ and out/tiptoebot-best/: CSV, figures, report.html)\n";
    out
}
