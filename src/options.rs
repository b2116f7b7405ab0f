//! The options shared by `simulate`, `check-gains` and `compare` (and the default run).

use std::path::PathBuf;

/// Brake models on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BrakeArg {
    /// Impulsive braking (17).
    Ideal,
    /// High-gain feedback, released at |q1dot| <= mu.
    HighGain,
    /// Friction brake with a holding limit, released at |q1dot| <= mu.
    Friction,
}

/// Swing-up laws on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerArg {
    /// The paper's law (23a) with braking (23b).
    LevelSet,
    /// The baseline of Remark 6.
    FantoniLozano,
}

/// Linear laws at the top.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CatchArg {
    /// The paper's linear law where it has one (the rotary pendulum's tau_s), else LQR.
    Paper,
    /// LQR with Q = I, R = 2I (Sect. 5.4).
    Lqr,
    /// No catching.
    None,
}

/// Options shared by `simulate`, `compare` and `check-gains`.
#[derive(clap::Args, Clone, Debug)]
pub struct SimArgs {
    /// System name (see `underactuated systems`).
    pub system: String,
    /// Initial state q1.., q2, q1dot.., q2dot (comma-separated); default: the paper's.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub x0: Option<Vec<f64>>,
    /// Gains, e.g. "kp=70,70 kd=2.8,2.8 kc=1.2,1.2 ke=2.2" (any subset; the rest default).
    #[arg(long)]
    pub gains: Option<String>,
    /// End time (s); the run also stops `--hold` seconds after the switch.
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Seconds to simulate after the switch to the linear law.
    #[arg(long, default_value_t = 5.0)]
    pub hold: f64,
    /// Brake model.
    #[arg(long, value_enum, default_value = "ideal")]
    pub brake: BrakeArg,
    /// Holding limit of the friction brake (N m).
    #[arg(long, default_value_t = 3.4)]
    pub brake_limit: f64,
    /// Brake release threshold mu (rad/s).
    #[arg(long, default_value_t = 0.1)]
    pub mu: f64,
    /// Swing-up law.
    #[arg(long, value_enum, default_value = "level-set")]
    pub controller: ControllerArg,
    /// Damping Kdelta of the Fantoni-Lozano law (diagonal); default Kc.
    #[arg(long, value_delimiter = ',')]
    pub kdelta: Option<Vec<f64>>,
    /// Controller rate (Hz) with zero-order hold; default continuous-time.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Limit on each motor torque (N m).
    #[arg(long)]
    pub torque_limit: Option<f64>,
    /// Linear law at the top.
    #[arg(long, value_enum, default_value = "paper")]
    pub catch: CatchArg,
    /// Directory for the time series, event list, summary and figures.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

impl SimArgs {
    /// The arguments of the default run.
    pub fn tiptoebot() -> Self {
        Self {
            system: "tiptoebot".into(),
            x0: None,
            gains: None,
            t_end: None,
            hold: 5.0,
            brake: BrakeArg::Ideal,
            brake_limit: 3.4,
            mu: 0.1,
            controller: ControllerArg::LevelSet,
            kdelta: None,
            rate: None,
            torque_limit: None,
            catch: CatchArg::Paper,
            out: Some(PathBuf::from("out/tiptoebot")),
            json: false,
        }
    }
}
