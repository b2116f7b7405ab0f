//! `simulate SYSTEM`, and the default run (the tiptoebot case of Sect. 5).

use crate::options::SimArgs;
use crate::report;
use crate::setup::{run_with_progress, setup};
use anyhow::Result;
use controller::conditions;
use dynamics_api::{System, Visitor};
use std::path::PathBuf;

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

struct SimulateV(Args, bool);

impl Visitor for SimulateV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let (args, default_run) = (self.0, self.1);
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
        } else {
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
        if default_run {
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
        Ok(())
    }
}

/// `simulate SYSTEM ...`.
pub fn run(a: Args) -> Result<()> {
    let name = a.sim.system.clone();
    super::visit(&name, SimulateV(a, false))?
}

/// The default run: the tiptoebot of Sect. 5; CSV files, figures and `report.html` in
/// `out/tiptoebot/`.
pub fn default_run() -> Result<()> {
    let args = Args {
        sim: SimArgs::tiptoebot(),
        html: None,
        gif: None,
    };
    systems::visit("tiptoebot", SimulateV(args, true)).ok_or_else(|| super::unknown("tiptoebot"))?
}
