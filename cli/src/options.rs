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
    /// Spong's collocated partial feedback linearization with an energy pump
    /// (controller::spong), no braking; gains from --spong-gains.
    Spong,
}

/// Linear laws at the top.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CatchArg {
    /// LQR with --lqr-q/--lqr-r, by default Bryson's rule from the switching region and the
    /// torque limit (controller::switch::default_catch).
    Lqr,
    /// The paper's linear law: the rotary pendulum's tau_s, else LQR with Q = I, R = 2I (Sect. 5.4).
    Paper,
    /// No catching.
    None,
}

/// Switching rules.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchArg {
    /// Inside the linear law's estimated basin, e' S e <= 0.5 rho (controller::roa), from any mode.
    Basin,
    /// The box: |E - Edes| <= eps_E (Edes - min F), passive angle and q1 within their tolerances.
    #[value(alias = "scale-free")]
    Box,
    /// The paper's V <= 0.05 and passive angle within 0.05 rad (depends on the gains' scale).
    Paper,
}

/// The scale-free switching rule's tolerances, on every command that switches (`simulate`,
/// `compare`, `check-gains`, `sweep`, `tune`); each defaults to the description's `[control]`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SwitchTolerances {
    /// Scale-free rule: largest |E - Edes| as a fraction of Edes - min F; default: the description's `[control]`, else 0.02.
    #[arg(long, allow_negative_numbers = true)]
    pub switch_energy: Option<f64>,
    /// Scale-free rule: largest wrapped passive-angle error (rad); default: the description's `[control]`, else 0.05.
    #[arg(long, allow_negative_numbers = true)]
    pub switch_angle: Option<f64>,
    /// Scale-free rule: largest |q1_i - q1_up,i|; default: the description's `[control]`, else 0.05.
    #[arg(long, allow_negative_numbers = true)]
    pub switch_q1: Option<f64>,
}

/// Options shared by `simulate`, `compare` and `check-gains`.
#[derive(clap::Args, Clone, Debug)]
pub struct SimArgs {
    /// System name (see `underactuated systems`), or a description file (`.toml`, `[urdf]`
    /// ones too), run through the interpreted symbolic model with no build.
    pub system: String,
    /// Initial state q1.., q2, q1dot.., q2dot (comma-separated); default: the paper's.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub x0: Option<Vec<f64>>,
    /// Start exactly hanging at rest: the passive angle half a turn from the upright, the
    /// active joints at the upright's, every velocity zero (instead of --x0).
    #[arg(long, conflicts_with = "x0")]
    pub from_rest: bool,
    /// The upright equilibrium to catch, q1.., q2 (comma-separated); default: the
    /// description's `[control] upright`.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub upright: Option<Vec<f64>>,
    /// The level set's energy Edes; default: the description's, else F(upright).
    #[arg(long, allow_hyphen_values = true)]
    pub energy_target: Option<f64>,
    /// Gains, e.g. "kp=70,70 kd=2.8,2.8 kc=1.2,1.2 ke=2.2" (any subset; the rest default).
    #[arg(long)]
    pub gains: Option<String>,
    /// End time (s); the run also stops `--hold` seconds after the switch.
    #[arg(long, allow_negative_numbers = true)]
    pub t_end: Option<f64>,
    /// Seconds to simulate after the switch to the linear law.
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    pub hold: f64,
    /// Brake model.
    #[arg(long, value_enum, default_value = "ideal")]
    pub brake: BrakeArg,
    /// Holding limit of the friction brake (N m).
    #[arg(long, default_value_t = 3.4, allow_negative_numbers = true)]
    pub brake_limit: f64,
    /// Brake release threshold mu (rad/s).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub mu: f64,
    /// Time constant of the high-gain or friction brake (s); default 1 ms.
    #[arg(long, allow_negative_numbers = true)]
    pub brake_time: Option<f64>,
    /// Shortest engagement of the high-gain or friction brake (s): it holds at least this
    /// long, then releases at |q1dot| <= mu. 0 is the paper's literal rule (release as soon
    /// as |q1dot| <= mu), which stalls V short of the level set; 0.04 s is the rig's average
    /// braking (Sect. 6.3).
    #[arg(long, default_value_t = 0.04, allow_negative_numbers = true)]
    pub brake_dwell: f64,
    /// Swing-up law; default the description's `[control] swing_law`, else level-set.
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Damping Kdelta of the Fantoni-Lozano law (diagonal); default Kc.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub kdelta: Option<Vec<f64>>,
    /// Gains of `--controller spong`, "kp=.. kd=.. ke=.. sat=..", each one value or one per
    /// active joint (ke signed: < 0 pumps an acrobot, Spong 1996's sign; sat bounds the
    /// pump term); each defaults to the description's `[control] spong`, else kp=50 kd=5
    /// ke = -250 / (E_des - E(hanging)) (Drake's acrobot gains rescaled by the energy to
    /// bring) and no bound.
    #[arg(long)]
    pub spong_gains: Option<String>,
    /// Controller rate (Hz) with zero-order hold; default continuous-time.
    #[arg(long, allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// A rig between the plant and the controller, e.g. "rate=1000 encoder=2048 delay=1":
    /// the controller reads quantized angles and estimates the velocities, starts from rest,
    /// keeps travel limits and faults (keys in docs/guide/rig.md); sets the rate. On top of the
    /// description's `[rig]` table and URDF limits; "off" runs without the table's rig.
    #[arg(long)]
    pub rig: Option<String>,
    /// Turn off the plant's damping and friction (the description's `[dissipation]` or the
    /// URDF's `<dynamics>`): run the conservative model.
    #[arg(long)]
    pub no_dissipation: bool,
    /// Add the active joints' damping torque `D1 q1dot` to the controller's (the law keeps
    /// the paper's conservative model).
    #[arg(long)]
    pub compensate_damping: bool,
    /// The swing law on the model's damping and friction (controller::damped): the active
    /// joints pay their own damping and, above this speed (rad/s or m/s), the passive joint's
    /// loss; without it the law is the paper's conservative one. For damped robots.
    #[arg(long, allow_negative_numbers = true, value_name = "SPEED")]
    pub damped_law: Option<f64>,
    /// Limit on each motor torque (N m); default: the description's `[control] torque_limit`.
    #[arg(long, allow_negative_numbers = true)]
    pub torque_limit: Option<f64>,
    /// Linear law at the top.
    #[arg(long, value_enum, default_value = "lqr")]
    pub catch: CatchArg,
    /// Diagonal of the LQR weight Q (2N + 2 entries, state order q1.., q2, q1dot.., q2dot);
    /// default: the description's `[control] lqr_q`, else Bryson's rule.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub lqr_q: Option<Vec<f64>>,
    /// Diagonal of the LQR weight R (N entries).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub lqr_r: Option<Vec<f64>>,
    /// Switching rule.
    #[arg(long, value_enum, default_value = "basin")]
    pub switch: SwitchArg,
    /// Basin estimate: sample points on its boundary (and half as many inside).
    #[arg(long, default_value_t = 512)]
    pub basin_samples: usize,
    /// The basin held on every plant of a parameter box, e.g. "m1=10% m2=10%" (or absolute
    /// half-widths, "m1=0.02"): its samples run on the box's corners (at most 8 parameters).
    #[arg(long, value_name = "BOX")]
    pub robust: Option<String>,
    /// The basin switch without its rollout check (switch inside `e' S e <= 0.5 rho` only;
    /// by default a state within `100 rho` is also handed over when the linear law, simulated
    /// on the model from it, ends inside the basin).
    #[arg(long)]
    pub no_rollout: bool,
    #[command(flatten)]
    pub tolerances: SwitchTolerances,
    /// Directory for the time series, event list, summary and figures.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Work cap: integrator steps (accepted and rejected) over the whole run.
    #[arg(long, default_value_t = 1_000_000, allow_negative_numbers = true)]
    pub max_steps: usize,
}

impl SimArgs {
    /// The arguments of the default run.
    pub fn tiptoebot() -> Self {
        Self {
            system: "tiptoebot".into(),
            x0: None,
            from_rest: false,
            upright: None,
            energy_target: None,
            gains: None,
            t_end: None,
            hold: 5.0,
            brake: BrakeArg::Ideal,
            brake_limit: 3.4,
            mu: 0.1,
            brake_time: None,
            brake_dwell: 0.04,
            controller: Some(ControllerArg::LevelSet),
            kdelta: None,
            spong_gains: None,
            rate: None,
            rig: None,
            no_dissipation: false,
            compensate_damping: false,
            damped_law: None,
            torque_limit: None,
            catch: CatchArg::Lqr,
            lqr_q: None,
            lqr_r: None,
            // The paper's case as the paper switches (the box of the scale-free rule at its
            // defaults switches at the paper's instant, see controller::switch).
            switch: SwitchArg::Box,
            basin_samples: 512,
            robust: None,
            no_rollout: false,
            tolerances: SwitchTolerances::default(),
            out: Some(PathBuf::from("out/tiptoebot")),
            json: false,
            max_steps: 1_000_000,
        }
    }
}
