//! `simulate SYSTEM`, and the default run (the tiptoebot case of Sect. 5).

use crate::options::SimArgs;
use crate::report;
use crate::setup::{run_with_progress, setup};
use anyhow::Result;
use controller::conditions;
use dynamics_api::{System, Visitor};

struct SimulateV(SimArgs, bool);

impl Visitor for SimulateV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let (a, default_run) = (self.0, self.1);
        let st = setup(s, &a)?;
        let run = run_with_progress(s, &st, s.info().name)?;
        let sum = run.summary(Some(&st.rule));
        let js = report::json::summary_json(s, s.info().name, &st, &run, &sum);
        if a.json {
            println!("{js}");
        } else {
            print!("{}", report::text::summary_text(s, &st, &run, &sum));
        }
        if default_run {
            let tr = (sum.min_cond_i, sum.t_min_cond_i);
            let rep = conditions::check(s, &st.ls, &st.x0, 41, Some(tr));
            println!("{rep}");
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
        Ok(())
    }
}

/// `simulate SYSTEM ...`.
pub fn run(a: SimArgs) -> Result<()> {
    let name = a.system.clone();
    systems::visit(&name, SimulateV(a, false)).ok_or_else(|| super::unknown(&name))?
}

/// The default run: the tiptoebot of Sect. 5, figures in `out/tiptoebot/`.
pub fn default_run() -> Result<()> {
    systems::visit("tiptoebot", SimulateV(SimArgs::tiptoebot(), true))
        .ok_or_else(|| super::unknown("tiptoebot"))?
}
