//! What makes the controller go to its safe state, and the record of it.

use core::fmt;

/// Why the controller went to its safe state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// A sample came more than [`dynamics_api::rig::Rig::late`] periods after the previous one.
    LateSample,
    /// A sample's time is not after the previous one's.
    TimeOrder,
    /// A reading is not finite.
    NonFinite,
    /// A reading moved farther in one sample than the largest speed allows.
    ImpossibleJump,
    /// An active joint is past its travel limit.
    TravelLimit,
    /// After the catch, the state left the basin (`e' S e` above the lost level).
    Lost,
    /// The model's terms are not finite at the estimated state (singular mass matrix).
    SingularModel,
    /// The swing law's matrix is singular at the estimated state (condition (i) violated).
    SingularLaw,
}

impl FaultKind {
    /// The short name (`late-sample`, ...), as reports and sweeps print it after `fault: `.
    pub fn name(&self) -> &'static str {
        &self.outcome()["fault: ".len()..]
    }

    /// The run's outcome it gives, as reports and sweeps count it (`fault: late-sample`).
    pub fn outcome(&self) -> &'static str {
        match self {
            FaultKind::LateSample => "fault: late-sample",
            FaultKind::TimeOrder => "fault: time-order",
            FaultKind::NonFinite => "fault: non-finite",
            FaultKind::ImpossibleJump => "fault: impossible-jump",
            FaultKind::TravelLimit => "fault: travel-limit",
            FaultKind::Lost => "fault: lost",
            FaultKind::SingularModel => "fault: singular-model",
            FaultKind::SingularLaw => "fault: singular-law",
        }
    }

    /// Every kind, for tables and tests.
    pub const ALL: [FaultKind; 8] = [
        FaultKind::LateSample,
        FaultKind::TimeOrder,
        FaultKind::NonFinite,
        FaultKind::ImpossibleJump,
        FaultKind::TravelLimit,
        FaultKind::Lost,
        FaultKind::SingularModel,
        FaultKind::SingularLaw,
    ];
}

/// A latched fault: what, when, and the number that tripped it (the joint index where one
/// joint did).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// What went wrong.
    pub kind: FaultKind,
    /// The sample's time (s).
    pub t: f64,
    /// The joint (`q1..` then `q2`) that tripped it, if one did.
    pub joint: Option<usize>,
    /// The value that tripped it (a time gap, a reading, a speed, a cost ratio).
    pub value: f64,
    /// The bound it passed.
    pub bound: f64,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} at t = {:.6} s: ", self.kind.name(), self.t)?;
        let j = JointPrefix(self.joint);
        match self.kind {
            FaultKind::LateSample => write!(f, "{:.6} s since the previous sample, more than {:.6} s", self.value, self.bound),
            FaultKind::TimeOrder => write!(f, "the time {:.9} s is not after the previous sample's", self.value),
            FaultKind::NonFinite => write!(f, "{j}the reading {} is not finite", self.value),
            FaultKind::ImpossibleJump => write!(f, "{j}the reading implies {:.3} per s, more than the largest speed {:.3}", self.value, self.bound),
            FaultKind::TravelLimit => write!(f, "{j}{:.6} is past the travel limit {:.6}", self.value, self.bound),
            FaultKind::Lost => write!(f, "after the catch e' S e = {:.3} rho, above the lost level {:.3} rho", self.value, self.bound),
            FaultKind::SingularModel => write!(f, "the model's terms are not finite at the estimated state"),
            FaultKind::SingularLaw => write!(f, "the swing law's matrix is singular at the estimated state (condition (i) violated?)"),
        }
    }
}

/// `joint {j}: `, or nothing (formatted without allocating).
struct JointPrefix(Option<usize>);

impl fmt::Display for JointPrefix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(j) => write!(f, "joint {j}: "),
            None => Ok(()),
        }
    }
}
