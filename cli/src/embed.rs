//! The command line as a library, for the Python package and the C ABI: every function takes
//! a system (a name or a description file's path, resolved with [`resolve`] over the
//! registry the caller links) and the command line's own words for the options
//! (`["--torque-limit", "0.3", "--rig", "rate=1000 encoder=2048"]`), parsed by the same
//! definitions as `underactuated simulate` (so every option is there, with its checks and
//! defaults), and returns what the command would print or write, without printing:
//!
//! - [`controller()`]: the real-time controller object, erased ([`DynController`]);
//! - [`plant`]: the simulator's plant, stepped by the caller ([`DynPlant`]);
//! - [`simulate`]: a run, whose [`DynRun::summary`] is the object `simulate --json` prints;
//! - [`sweep()`], [`tune`], [`check_gains`]: those commands' results (`--json` objects, the
//!   sweep's files), with a progress callback and a cancel flag for the sweep.
//!
//! Errors are the command line's messages (an [`anyhow::Error`]; `{:#}` prints its chain,
//! with the file, line and column of a bad description).
//!
//! ```no_run
//! # fn demo(registry: &'static dynamics_api::Registry) -> anyhow::Result<()> {
//! let system = underactuated_cli::embed::resolve(registry, "rotary-pendulum")?;
//! let mut c = underactuated_cli::embed::controller(&system, &["--rig", "rate=500 encoder=4096"])?;
//! let mut u = vec![0.0; c.n_active()];
//! c.reset(0.0, &[0.0, -1.5], None)?;
//! c.update(0.002, &[0.0, -1.5], &mut u)?;
//! # Ok(()) }
//! ```

use crate::cmd;
use crate::options::SimArgs;
use crate::report;
use crate::setup::{setup, Setup};
use anyhow::{anyhow, Result};
use controller::realtime::Model;
use controller::{Controller, Run, State};
use dynamics_api::{AnySystem, Registry, System, Visitor};
use serde_json::Value;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

pub use controller::realtime::{DynController, DynPlant, EmbedError, Plant, Update};

/// What a command that is embedded hands back instead of printing, and the hooks it reads.
#[derive(Default)]
struct Capture {
    json: Option<Value>,
    cancel: Option<Arc<AtomicBool>>,
    progress: Option<Progress>,
}

/// A sweep's progress callback: `(runs done, runs in all)`.
pub type Progress = Arc<dyn Fn(usize, usize) + Send + Sync>;

thread_local! {
    static CAPTURE: RefCell<Option<Capture>> = const { RefCell::new(None) };
}

/// Captures the output of the commands run on this thread until dropped.
struct Capturing;

impl Capturing {
    fn start(cancel: Option<Arc<AtomicBool>>, progress: Option<Progress>) -> Self {
        CAPTURE.with(|c| {
            *c.borrow_mut() = Some(Capture {
                json: None,
                cancel,
                progress,
            })
        });
        Capturing
    }

    fn json(&self) -> Option<Value> {
        CAPTURE.with(|c| c.borrow_mut().as_mut().and_then(|c| c.json.take()))
    }
}

impl Drop for Capturing {
    fn drop(&mut self) {
        CAPTURE.with(|c| *c.borrow_mut() = None);
    }
}

/// A command's `--json` object: printed, or handed to the embedding caller.
pub(crate) fn emit_json(v: Value) {
    let v = CAPTURE.with(|c| match c.borrow_mut().as_mut() {
        Some(cap) => {
            cap.json = Some(v);
            None
        }
        None => Some(v),
    });
    if let Some(v) = v {
        println!("{v}");
    }
}

/// A command's text output: printed, unless an embedding caller runs it.
pub(crate) fn say(text: &str) {
    if !CAPTURE.with(|c| c.borrow().is_some()) {
        print!("{text}");
    }
}

/// The embedding caller's cancel flag and progress callback, when one runs the command.
pub(crate) fn hooks() -> (Option<Arc<AtomicBool>>, Option<Progress>) {
    CAPTURE.with(|c| match c.borrow().as_ref() {
        Some(cap) => (cap.cancel.clone(), cap.progress.clone()),
        None => (None, None),
    })
}

/// The system `name`: one of `registry`'s, or a description file (`.toml`, `[urdf]` ones
/// too) loaded into the interpreted model. The first registry given to this crate (here or
/// by [`crate::main`]) is the one every later call uses.
pub fn resolve(registry: &'static Registry, name: &str) -> Result<AnySystem> {
    let _ = crate::SYSTEMS.set(registry);
    cmd::resolve(name)
}

/// The words of an options string, split as a POSIX shell splits them (quotes group, a
/// backslash escapes): `--rig "rate=1000 encoder=2048"` is two words. An unclosed quote is
/// an error.
pub fn split_options(text: &str) -> Result<Vec<String>> {
    shlex::split(text).ok_or_else(|| {
        anyhow!("`{text}`: an unclosed quote or a trailing backslash (the words are split as a shell splits them)")
    })
}

/// The names of the registry's systems.
pub fn names(registry: &'static Registry) -> &'static [&'static str] {
    registry.names
}

/// Parses `words` as the options of the command `command` (whose positional system is
/// `system`'s name), with its own definitions: a bad word gets clap's message.
fn parse<T: clap::Args>(command: &'static str, system: &str, words: &[&str]) -> Result<T> {
    let cmd = clap::Command::new(command).no_binary_name(true);
    let cmd = T::augment_args(cmd);
    let argv = std::iter::once(system).chain(words.iter().copied());
    let m = cmd
        .try_get_matches_from(argv)
        .map_err(|e| anyhow!("{}", e.render().to_string().trim_end()))?;
    Ok(T::from_arg_matches(&m)?)
}

/// The label a system's words are parsed under (its name; setup reads the system itself).
fn label(s: &AnySystem) -> &'static str {
    s.info().name
}

/// The run's set-up of `simulate`'s options on `s`.
fn sim_args(s: &AnySystem, words: &[&str]) -> Result<SimArgs> {
    Ok(parse::<cmd::simulate::Args>("underactuated simulate", label(s), words)?.sim)
}

/// The real-time controller of `simulate`'s options `words` on `system`: the configuration
/// the sampled simulation drives (`--rig`'s estimator, checks and excitation, or exact
/// readings without a rig), its own copy of the model.
pub fn controller(system: &AnySystem, words: &[&str]) -> Result<Box<dyn DynController>> {
    struct V(SimArgs);
    impl Visitor for V {
        type Output = Result<Box<dyn DynController>>;
        fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
            self,
            s: &S,
        ) -> Self::Output {
            let st = setup(s, &self.0)?;
            let c = Controller::new(Model::Owned(s.clone()), &st.cfg, st.cfg.rig)?;
            Ok(Box::new(c))
        }
    }
    system.visit(V(sim_args(system, words)?))
}

/// The plant of `simulate`'s options `words` on `system`, at the run's initial state: the
/// system's dynamics under the run's brake model and dissipation switch.
pub fn plant(system: &AnySystem, words: &[&str]) -> Result<Box<dyn DynPlant>> {
    struct V(SimArgs);
    impl Visitor for V {
        type Output = Result<Box<dyn DynPlant>>;
        fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
            self,
            s: &S,
        ) -> Self::Output {
            let st = setup(s, &self.0)?;
            Ok(Box::new(Plant::new(s.clone(), &st.cfg, st.x0)?))
        }
    }
    system.visit(V(sim_args(system, words)?))
}

/// A run's samples as flat arrays (row `k` of `x` is `x[k * (2N + 2)..]`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    /// Times (s).
    pub t: Vec<f64>,
    /// States, `2N + 2` per sample.
    pub x: Vec<f64>,
    /// Motor torques, `N` per sample.
    pub u: Vec<f64>,
    /// Brake torques, `N` per sample.
    pub brake: Vec<f64>,
    /// The plant's energy (J).
    pub energy: Vec<f64>,
    /// `V` (15).
    pub v: Vec<f64>,
    /// Modes: `0` swing, `1` braking, `2` caught.
    pub mode: Vec<u8>,
}

/// A run's events as flat arrays.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Events {
    /// Times (s).
    pub t: Vec<f64>,
    /// Kinds, by name (`braking`, `switch`, ...).
    pub kind: Vec<&'static str>,
    /// States before, `2N + 2` per event.
    pub before: Vec<f64>,
    /// States after.
    pub after: Vec<f64>,
}

/// A simulation's results, its number of joints erased.
pub trait DynRun: Send + Sync {
    /// Active joints `N`.
    fn n_active(&self) -> usize;
    /// The summary, the object `simulate --json` prints for the same options.
    fn summary(&self) -> &Value;
    /// The samples.
    fn samples(&self) -> Samples;
    /// The events.
    fn events(&self) -> Events;
    /// Caught and held.
    fn caught(&self) -> bool;
    /// When the linear law took over.
    fn t_switch(&self) -> Option<f64>;
    /// Writes the HTML report `simulate --html` writes; returns its size in bytes.
    fn write_html(&self, path: &Path) -> Result<usize>;
    /// Writes the animated GIF `simulate --gif` writes; returns its frame count.
    fn write_gif(&self, path: &Path) -> Result<usize>;
    /// Writes what `simulate --out DIR` writes (CSV files, summary, figures).
    fn write_out(&self, dir: &Path) -> Result<()>;
}

struct RunOf<const N: usize, S> {
    s: S,
    st: Setup<N>,
    run: Run<N>,
    caught: bool,
    js: Value,
}

fn flat<const N: usize>(x: &State<N>, out: &mut Vec<f64>) {
    out.extend(x.q1.iter());
    out.push(x.q2);
    out.extend(x.q1dot.iter());
    out.push(x.q2dot);
}

impl<const N: usize, S: System<N> + Send + Sync> DynRun for RunOf<N, S> {
    fn n_active(&self) -> usize {
        N
    }

    fn summary(&self) -> &Value {
        &self.js
    }

    fn samples(&self) -> Samples {
        let n = self.run.samples.len();
        let mut o = Samples {
            t: Vec::with_capacity(n),
            x: Vec::with_capacity(n * (2 * N + 2)),
            u: Vec::with_capacity(n * N),
            brake: Vec::with_capacity(n * N),
            energy: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
            mode: Vec::with_capacity(n),
        };
        for p in &self.run.samples {
            o.t.push(p.t);
            flat(&p.x, &mut o.x);
            o.u.extend(p.u.iter());
            o.brake.extend(p.brake.iter());
            o.energy.push(p.energy);
            o.v.push(p.v);
            o.mode.push(match p.mode {
                controller::Mode::Swing => 0,
                controller::Mode::Braking => 1,
                controller::Mode::Caught => 2,
            });
        }
        o
    }

    fn events(&self) -> Events {
        let mut o = Events::default();
        for e in &self.run.events {
            o.t.push(e.t);
            o.kind.push(e.kind.name());
            flat(&e.before, &mut o.before);
            flat(&e.after, &mut o.after);
        }
        o
    }

    fn caught(&self) -> bool {
        self.caught
    }

    fn t_switch(&self) -> Option<f64> {
        self.run.t_switch
    }

    fn write_html(&self, path: &Path) -> Result<usize> {
        crate::ranges::out_file("--html", path)?;
        let sum = self.run.summary(Some(&self.st.rule));
        let tr = (sum.min_cond_i, sum.t_min_cond_i);
        let grid = cmd::simulate::report_grid(N);
        let theorem =
            controller::conditions::check(&self.s, &self.st.ls, &self.st.x0, grid, Some(tr));
        report::html::write_html(path, &self.s, &self.st, &self.run, &self.js, Some(&theorem))
    }

    fn write_gif(&self, path: &Path) -> Result<usize> {
        crate::ranges::out_file("--gif", path)?;
        report::gif::write_gif(path, &self.s, &self.run)
    }

    fn write_out(&self, dir: &Path) -> Result<()> {
        crate::ranges::out_dir(dir)?;
        let sum = self.run.summary(Some(&self.st.rule));
        report::csv::write_csv(dir, &self.s, &self.run, &self.js)?;
        let t_first = 10.0f64.min(sum.t_final);
        report::figures::write_figures(
            dir,
            &self.s,
            &self.st,
            &self.run,
            t_first,
            "",
            "first seconds",
        )?;
        report::figures::write_figures(
            dir,
            &self.s,
            &self.st,
            &self.run,
            sum.t_final,
            "_full",
            "whole run",
        )
    }
}

/// A run of `simulate`'s options `words` on `system`: the same set-up, run and summary as
/// `underactuated simulate SYSTEM WORDS --json` (its [`DynRun::summary`] is the object that
/// prints, bit for bit); `--out`, `--html` and `--gif` are written as the command writes them.
pub fn simulate(system: &AnySystem, words: &[&str]) -> Result<Box<dyn DynRun>> {
    struct V(cmd::simulate::Args, String);
    impl Visitor for V {
        type Output = Result<Box<dyn DynRun>>;
        fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
            self,
            s: &S,
        ) -> Self::Output {
            let args = self.0;
            let a = &args.sim;
            let st = setup(s, a)?;
            cmd::simulate::check_outputs(&args, &st)?;
            let (run, plant) = cmd::simulate::run_of(s, &args, &st)?;
            if let Some(p) = &args.rig_log {
                let words = format!("underactuated simulate {} {}", s.info().name, self.1);
                cmd::simulate::write_rig_log(s.info().name, a, p, &run, words)?;
            }
            let sum = run.summary(Some(&st.rule));
            let js = report::json::summary_json(s, s.info().name, &st, &run, &sum);
            let js = cmd::simulate::with_plant(js, plant);
            let out = RunOf {
                s: s.clone(),
                st,
                run,
                caught: sum.caught,
                js,
            };
            if let Some(dir) = &a.out {
                out.write_out(dir)?;
            }
            if let Some(p) = &args.html {
                out.write_html(p)?;
            }
            if let Some(p) = &args.gif {
                out.write_gif(p)?;
            }
            if !sum.caught && args.require_catch {
                anyhow::bail!(
                    "{}: not caught ({}) (--require-catch)",
                    s.info().name,
                    sum.end.name()
                );
            }
            Ok(Box::new(out))
        }
    }
    let args = parse::<cmd::simulate::Args>("underactuated simulate", label(system), words)?;
    system.visit(V(args, quoted(words)))
}

/// `words` as one shell line (each quoted where a shell would need it), for a log's header.
fn quoted(words: &[&str]) -> String {
    words
        .iter()
        .map(|w| cmd::simulate::shell_word(w))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `check-gains SYSTEM WORDS --json`: the object it prints.
pub fn check_gains(system: &AnySystem, words: &[&str]) -> Result<Value> {
    let mut a = parse::<cmd::check_gains::Args>("underactuated check-gains", label(system), words)?;
    a.sim.json = true;
    let cap = Capturing::start(None, None);
    cmd::check_gains::run_on(system, a)?;
    cap.json()
        .ok_or_else(|| anyhow!("internal: check-gains printed no JSON"))
}

/// `tune SYSTEM WORDS --json`: the object it prints, and the command's verdict (an error when
/// no gain set is certified, or a start is not caught, with the object still returned).
pub fn tune(system: &AnySystem, words: &[&str]) -> Result<(Value, Result<()>)> {
    let mut a = parse::<cmd::tune::Args>("underactuated tune", label(system), words)?;
    a.json = true;
    let cap = Capturing::start(None, None);
    let verdict = cmd::tune::run_on(system, a);
    match cap.json() {
        Some(js) => Ok((js, verdict)),
        None => Err(verdict
            .err()
            .unwrap_or_else(|| anyhow!("internal: tune printed no JSON"))),
    }
}

/// What a sweep leaves: its directory, `summary.json` and `runs.csv`.
#[derive(Debug, Clone)]
pub struct SweepFiles {
    /// The `--out` directory.
    pub dir: PathBuf,
    /// `summary.json` (success rates with Wilson 95% intervals, medians).
    pub summary: Value,
    /// `runs.csv`, one row per run.
    pub runs_csv: String,
}

/// Largest `runs.csv` or `summary.json` read back (bytes), as the sweep's own reader.
const MAX_SWEEP_FILE: u64 = 1 << 30;

/// `sweep SYSTEM WORDS` (which must give `--out DIR` and `--over`): runs it, calling
/// `progress` after every chunk; setting `cancel` stops it after the chunk under way (an
/// error saying so; the directory then resumes with `--resume`). Returns its files.
pub fn sweep(
    system: &AnySystem,
    words: &[&str],
    progress: Option<Progress>,
    cancel: Option<Arc<AtomicBool>>,
) -> Result<SweepFiles> {
    let a = parse::<cmd::sweep::Args>("underactuated sweep", label(system), words)?;
    let dir = a
        .sim
        .out
        .clone()
        .ok_or_else(|| anyhow!("sweep needs --out DIR"))?;
    {
        let _cap = Capturing::start(cancel, progress);
        cmd::sweep::run_on(system, a)?;
    }
    let read = |name: &str| -> Result<String> {
        let bytes = safe_io::read(&dir.join(name), MAX_SWEEP_FILE)?;
        String::from_utf8(bytes).map_err(|_| anyhow!("{}: not UTF-8", dir.join(name).display()))
    };
    let summary: Value = serde_json::from_str(&read("summary.json")?)
        .map_err(|e| anyhow!("{}: {e}", dir.join("summary.json").display()))?;
    let runs_csv = read("runs.csv")?;
    Ok(SweepFiles {
        dir,
        summary,
        runs_csv,
    })
}

/// One option of a command, as its `--help` documents it: for keyword arguments' names,
/// docstrings and type stubs generated from the command line's own definitions.
#[derive(Debug, Clone, PartialEq)]
pub struct OptionDoc {
    /// The long name without dashes (`torque-limit`).
    pub long: String,
    /// The help text.
    pub help: String,
    /// The default, when the option has one.
    pub default: Option<String>,
    /// The values it takes, when it takes a fixed set (`ideal`, `high-gain`, ...).
    pub choices: Vec<String>,
    /// True for a flag (no value).
    pub flag: bool,
}

/// The options of `command` (`simulate`, `check-gains`, `sweep`, `tune`), in the order of
/// their `--help`; `None` for another name.
pub fn options(command: &str) -> Option<Vec<OptionDoc>> {
    use clap::Args as _;
    let c = clap::Command::new("underactuated");
    let c = match command {
        "simulate" => cmd::simulate::Args::augment_args(c),
        "check-gains" => cmd::check_gains::Args::augment_args(c),
        "sweep" => cmd::sweep::Args::augment_args(c),
        "tune" => cmd::tune::Args::augment_args(c),
        _ => return None,
    };
    Some(
        c.get_arguments()
            .filter_map(|a| {
                let long = a.get_long()?.to_string();
                let flag = !a.get_action().takes_values();
                let help = a
                    .get_long_help()
                    .or(a.get_help())
                    .map(|h| h.to_string())
                    .unwrap_or_default();
                let default = a
                    .get_default_values()
                    .first()
                    .filter(|_| !flag)
                    .map(|d| d.to_string_lossy().into_owned());
                let choices = a
                    .get_possible_values()
                    .iter()
                    .filter(|_| !flag)
                    .filter(|p| !p.is_hide_set())
                    .map(|p| p.get_name().to_string())
                    .collect();
                Some(OptionDoc {
                    long,
                    help,
                    default,
                    choices,
                    flag,
                })
            })
            .collect(),
    )
}
