//! `simulate SYSTEM`, and the main job: the tiptoebot case of Sect. 5 next to the project's
//! best tiptoebot controller.

use crate::options::{SimArgs, SwitchArg};
use crate::report;
use crate::setup::{run_on_with_progress, run_with_progress, setup, Setup};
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
    /// Exit non-zero (after writing every output) when the run is not caught and held.
    #[arg(long)]
    pub require_catch: bool,
    /// Write the rig's log to this file (CSV, docs/guide/deploy.md): at every sample the time,
    /// the angles the controller read, the torques it commanded, the mode; what `replay`
    /// reads. Needs --rig (or --rate).
    #[arg(long, value_name = "FILE")]
    pub rig_log: Option<PathBuf>,
    /// Run the controller's model on a plant whose parameters differ from it, e.g.
    /// "gamma4=+10% m1=0.21" (relative or absolute, as `sweep --mismatch`): the run a rig
    /// with a wrong model makes. The summary lists the plant's parameters.
    #[arg(long, value_name = "PARAMS", allow_hyphen_values = true)]
    pub mismatch: Option<String>,
}

/// The `--mismatch` plant and the parameters it changes, `(index, value)`.
type Mismatched<S> = (S, Vec<(usize, f64)>);

/// The plant of `--mismatch`: `s` with the stated parameters, or `None` without the option.
pub(crate) fn mismatched_plant<const N: usize, S: System<N>>(
    s: &S,
    text: Option<&str>,
) -> Result<Option<Mismatched<S>>> {
    let Some(text) = text else { return Ok(None) };
    let items = sweep::spec::parse_mismatch(s.info(), text)?;
    if items.is_empty() {
        anyhow::bail!("--mismatch: no parameter given (e.g. \"m1=+10%\")");
    }
    let mut p = s.parameters();
    for &(k, v) in &items {
        if !v.is_finite() {
            anyhow::bail!(
                "--mismatch: {} = {v} is not finite",
                s.info().params[k].name
            );
        }
        p[k] = v;
    }
    let plant = s.with_parameters(&p).with_context(|| {
        format!(
            "--mismatch: {} cannot be rebuilt with other parameters",
            s.info().name
        )
    })?;
    Ok(Some((plant, items)))
}

/// The run of `args` on `s` (on its `--mismatch` plant when given), with a progress line, and
/// the plant's parameters that differ from the model's, `{name: {"plant", "model"}}`.
pub(crate) fn run_of<const N: usize, S: System<N>>(
    s: &S,
    args: &Args,
    st: &Setup<N>,
) -> Result<(controller::Run<N>, Option<serde_json::Value>)> {
    match mismatched_plant(s, args.mismatch.as_deref())? {
        Some((plant, items)) => {
            let run = run_on_with_progress(&plant, s, st, s.info().name)?;
            let model = s.parameters();
            let mut diff = serde_json::Map::new();
            for (k, v) in items {
                let name = s.info().params[k].name.to_string();
                diff.insert(name, serde_json::json!({"plant": v, "model": model[k]}));
            }
            Ok((run, Some(serde_json::Value::Object(diff))))
        }
        None => Ok((run_with_progress(s, st, s.info().name)?, None)),
    }
}

/// Puts the `--mismatch` plant's parameters into the summary `js` (key `plant_parameters`).
pub(crate) fn with_plant(
    mut js: serde_json::Value,
    plant: Option<serde_json::Value>,
) -> serde_json::Value {
    if let (Some(p), Some(o)) = (plant, js.as_object_mut()) {
        o.insert("plant_parameters".into(), p);
    }
    js
}

/// Whether `x` is at rest at an equilibrium (the generalized gravity torques vanish there,
/// against their size a quarter turn of the passive angle away).
fn rest_equilibrium<const N: usize, S: System<N>>(s: &S, x: &controller::State<N>) -> bool {
    if x.q1dot.amax() != 0.0 || x.q2dot != 0.0 {
        return false;
    }
    let torque = |q2: f64| {
        let t = s.terms(&x.q1, q2, &dynamics_api::Vector::zeros(), 0.0);
        t.h1.amax().max(t.h2.abs())
    };
    let here = torque(x.q2);
    let scale = (1..4)
        .map(|k| torque(x.q2 + k as f64 * std::f64::consts::FRAC_PI_2))
        .fold(0.0f64, f64::max);
    here.is_finite() && here <= (1e-9 * scale).max(1e-12)
}

/// Why a run was not caught, and what to try (issue 31, item 11).
fn not_caught_note<const N: usize, S: System<N>>(
    s: &S,
    st: &crate::setup::Setup<N>,
    sum: &controller::Summary,
) -> String {
    let name = s.info().name;
    let how = match sum.end {
        controller::End::Lost => "the catch was lost (the state left the LQR's reach)".to_string(),
        controller::End::Diverged => "the run diverged".to_string(),
        controller::End::Fault(_) => match &sum.fault {
            Some(f) => format!("the controller faulted: {f}"),
            None => "the controller faulted".to_string(),
        },
        controller::End::Completed => {
            format!("no catch held within the {} s of the run", sum.t_final)
        }
    };
    if rest_equilibrium(s, &st.x0) && (st.x0.to_vec() != st.upright.to_vec()) {
        return format!(
            "{name}: not caught: the run starts at rest at an equilibrium that is not the upright (x0 = {:?}), where the swing-up law may never move it; start it off the equilibrium with --x0 (a passive angle a few hundredths of a radian away, or a small velocity), or run it on a rig (--rig \"rate=1000 encoder=2048\"), whose controller excites it ({how})",
            st.x0.to_vec()
        );
    }
    format!(
        "{name}: not caught: {how}; try a longer --t-end, other gains (`underactuated tune {name}`), or a larger --torque-limit"
    )
}

/// `w` as a shell word: as it is when it is plain, else single-quoted.
pub(crate) fn shell_word(w: &str) -> String {
    let plain = !w.is_empty()
        && w.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_=.,:/+".contains(c));
    if plain {
        w.to_string()
    } else {
        format!("'{}'", w.replace('\'', "'\\''"))
    }
}

/// The outputs a run will write (`--out`, `--html`, `--gif`, `--rig-log`), checked before it
/// runs: the command line's and the embedded `simulate`'s one check.
pub(crate) fn check_outputs<const N: usize>(args: &Args, st: &Setup<N>) -> Result<()> {
    if let Some(dir) = &args.sim.out {
        crate::ranges::out_dir(dir)?;
    }
    for (option, path) in [("--html", &args.html), ("--gif", &args.gif)] {
        if let Some(p) = path {
            crate::ranges::out_file(option, p)?;
        }
    }
    check_rig_log(args, st)
}

/// Checks `--rig-log`'s destination before the run: a sampled controller to log, a path that
/// can be written and is not the system's description.
pub(crate) fn check_rig_log<const N: usize>(args: &Args, st: &Setup<N>) -> Result<()> {
    let Some(p) = &args.rig_log else {
        return Ok(());
    };
    crate::ranges::out_file("--rig-log", p)?;
    if st.cfg.rate.is_none() {
        anyhow::bail!("--rig-log needs a sampled controller: pass --rig (or --rate)");
    }
    if crate::ranges::same_file(p, Path::new(&args.sim.system)) {
        anyhow::bail!(
            "--rig-log {}: is the system's description; refusing to write over an input",
            p.display()
        );
    }
    Ok(())
}

/// Writes the rig's log of `run` (crate::riglog) to `path`, its header naming the system,
/// the rig and the `command` that ran it.
pub(crate) fn write_rig_log<const N: usize>(
    system: &str,
    a: &SimArgs,
    path: &Path,
    run: &controller::Run<N>,
    command: String,
) -> Result<()> {
    let mut meta = vec![("system", system.to_string())];
    if let Some(r) = &a.rig {
        meta.push(("rig", r.clone()));
    }
    meta.push(("command", command));
    crate::riglog::write(path, &meta, &run.updates)?;
    Ok(())
}

/// Points per axis of the Theorem 2 grid in the HTML report: 41 as `check-gains` for up to
/// two active coordinates, fewer beyond (the grid has `m^(N+1)` points).
pub(crate) fn report_grid(n: usize) -> usize {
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
        check_outputs(&args, &st)?;
        let (run, plant) = run_of(s, &args, &st)?;
        let sum = run.summary(Some(&st.rule));
        let js = report::json::summary_json(s, s.info().name, &st, &run, &sum);
        let js = with_plant(js, plant.clone());
        if a.json {
            println!("{js}");
        } else if verbose {
            print!("{}", report::text::summary_text(s, &st, &run, &sum));
            if let Some(serde_json::Value::Object(p)) = &plant {
                let items: Vec<String> = p
                    .iter()
                    .map(|(k, v)| format!("{k} = {} (model {})", v["plant"], v["model"]))
                    .collect();
                println!(
                    "  plant unlike the model (--mismatch): {}",
                    items.join(", ")
                );
            }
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
        if let Some(path) = &args.rig_log {
            let line = std::env::args().map(|w| shell_word(&w)).collect::<Vec<_>>();
            write_rig_log(s.info().name, a, path, &run, line.join(" "))?;
            if !a.json {
                println!("wrote {} ({} samples)", path.display(), run.updates.len());
            }
        }
        if let Some(path) = &args.gif {
            let frames = report::gif::write_gif(path, s, &run)?;
            if !a.json {
                println!("wrote {} ({frames} frames)", path.display());
            }
        }
        if !sum.caught && job == Job::Command {
            let note = not_caught_note(s, &st, &sum);
            if args.require_catch {
                anyhow::bail!("{note} (--require-catch)");
            }
            eprintln!("{note}");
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

/// Where `underactuated --update-assets` writes the best run's GIF: the README's picture. A
/// plain main job never writes it (it is a tracked file).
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
/// `out/tiptoebot-best/` plus its GIF), then the two side by side. With `update_assets`, the
/// GIF is also written to [`BEST_TIPTOEBOT_GIF`] (from the workspace's root only).
pub fn default_run(update_assets: bool) -> Result<()> {
    let paper = Args {
        sim: SimArgs::tiptoebot(),
        html: None,
        gif: None,
        require_catch: false,
        rig_log: None,
        mismatch: None,
    };
    let paper = super::built("tiptoebot")?.visit(SimulateV(paper, Job::Main { verbose: true }))?;
    let sim = best_tiptoebot();
    let gif = sim.out.as_ref().map(|d| d.join("tiptoebot-best.gif"));
    let best = Args {
        sim,
        html: None,
        gif: gif.clone(),
        require_catch: false,
        rig_log: None,
        mismatch: None,
    };
    let best = super::built("tiptoebot")?.visit(SimulateV(best, Job::Main { verbose: false }))?;
    if update_assets {
        if let Some(gif) = &gif {
            update_asset(gif, Path::new(BEST_TIPTOEBOT_GIF))?;
            println!("wrote {BEST_TIPTOEBOT_GIF}");
        }
    }
    print!("{}", side_by_side(&paper, &best));
    Ok(())
}

/// Largest GIF copied into `assets/` (bytes).
const MAX_ASSET_BYTES: u64 = 64 << 20;

/// Writes the GIF `gif` to `target` (an asset) through `safe_io`: a new file renamed into
/// place, so a hard link there is replaced rather than written through, and a link, FIFO or
/// device there is refused at once. Only from the workspace's root (`target`'s folder holds
/// `DejaVuSans.ttf`, and is not a link).
fn update_asset(gif: &Path, target: &Path) -> Result<()> {
    let dir = target.parent().unwrap_or(Path::new("."));
    let font = dir.join("DejaVuSans.ttf");
    let is_link = |p: &Path| std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink());
    if !font.is_file() || is_link(dir) {
        anyhow::bail!(
            "--update-assets: {} is not the workspace's assets folder (no {}, or a link); run from the workspace's root",
            dir.display(),
            font.display()
        );
    }
    let bytes = safe_io::read(gif, MAX_ASSET_BYTES)?;
    safe_io::write(target, &bytes)
        .with_context(|| format!("--update-assets: {}", target.display()))?;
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

#[cfg(test)]
mod tests {
    use super::update_asset;
    use std::path::{Path, PathBuf};

    fn root(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("asset-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("assets")).unwrap();
        std::fs::write(d.join("assets/DejaVuSans.ttf"), "font").unwrap();
        std::fs::write(d.join("new.gif"), "GIF89a new").unwrap();
        d
    }

    /// Issue 31, item 7: the GIF was copied with `std::fs::copy`, writing through a hard link
    /// (and hanging on a FIFO); it is written to a new file renamed into place.
    #[test]
    fn the_asset_replaces_a_hard_link_and_refuses_a_fifo() {
        let d = root("links");
        let target = d.join("assets/tiptoebot-best.gif");
        let snapshot = d.join("snapshot.gif");
        std::fs::write(&snapshot, "GIF89a old").unwrap();
        std::fs::hard_link(&snapshot, &target).unwrap();
        update_asset(&d.join("new.gif"), &target).unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "GIF89a new");
        assert_eq!(std::fs::read_to_string(&snapshot).unwrap(), "GIF89a old");
        #[cfg(unix)]
        {
            std::fs::remove_file(&target).unwrap();
            let c = std::ffi::CString::new(target.to_str().unwrap()).unwrap();
            assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
            let e = format!(
                "{:#}",
                update_asset(&d.join("new.gif"), &target).unwrap_err()
            );
            assert!(e.contains("FIFO"), "{e}");
        }
        let _ = std::fs::remove_dir_all(d);
    }

    #[test]
    fn the_asset_is_written_from_the_workspace_root_only() {
        let d = root("root");
        std::fs::remove_file(d.join("assets/DejaVuSans.ttf")).unwrap();
        let target = d.join("assets/tiptoebot-best.gif");
        let e = format!(
            "{:#}",
            update_asset(&d.join("new.gif"), &target).unwrap_err()
        );
        assert!(e.contains("run from the workspace's root"), "{e}");
        assert!(!Path::new(&target).exists());
        let _ = std::fs::remove_dir_all(d);
    }
}
