//! `compare SYSTEM`: the level-set law with braking against the Fantoni-Lozano law (Remark 6).

use crate::options::{ControllerArg, SimArgs};
use crate::report;
use crate::setup::{run_with_progress, setup};
use anyhow::{Context, Result};
use dynamics_api::{System, Visitor};
use serde_json::json;

struct CompareV(SimArgs);

impl Visitor for CompareV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let mut a = self.0;
        if let Some(dir) = &a.out {
            crate::ranges::out_dir(dir)?;
        }
        let mut rows = Vec::new();
        let mut runs = Vec::new();
        for c in [ControllerArg::LevelSet, ControllerArg::FantoniLozano] {
            a.controller = Some(c);
            let st = setup(s, &a)?;
            let run = run_with_progress(s, &st, &format!("{c:?}"))
                .with_context(|| format!("the {c:?} run"))?;
            let sum = run.summary(Some(&st.rule));
            rows.push(report::json::summary_json(
                s,
                s.info().name,
                &st,
                &run,
                &sum,
            ));
            runs.push((format!("{c:?}"), st, run, sum));
        }
        if a.json {
            println!(
                "{}",
                json!({ "system": s.info().name, "torque_limit": report::json::opt(a.torque_limit), "runs": rows })
            );
        } else {
            println!(
                "{}: Remark 6 comparison from x0 = {}, torque limit {:?}",
                s.info().name,
                runs[0].1.x0,
                a.torque_limit
            );
            let table: Vec<_> = runs.iter().map(|r| (r.0.clone(), &r.3)).collect();
            print!("{}", report::text::compare_table(&table));
        }
        if let Some(dir) = &a.out {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let t1 = runs.iter().map(|r| r.3.t_final).fold(0.0, f64::max);
            let lines: Vec<_> = runs.iter().map(|r| (r.0.clone(), &r.2)).collect();
            report::figures::compare_figure(dir, s, &lines, t1)?;
            if !a.json {
                println!("wrote {}/compare.png and compare.svg", dir.display());
            }
        }
        Ok(())
    }
}

/// `compare SYSTEM ...`.
pub fn run(a: SimArgs) -> Result<()> {
    let name = a.system.clone();
    super::visit(&name, CompareV(a))?
}
