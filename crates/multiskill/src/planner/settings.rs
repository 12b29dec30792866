//! The planner settings, declared once: each one's name, kind, unit and meaning, and how to
//! read and write it. Rust, the Python bindings (`ms.plan(..., **settings)`, `plan.settings`),
//! the CLI's `--set`, the development examples and `docs/planner-settings.md` all read
//! [`SETTINGS`]; a setting added here is everywhere at once.

use super::PlannerSettings;

/// What values a setting takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SettingKind {
    /// A whole number ≥ 0.
    Count,
    /// A whole number ≥ 1 (k1, k2, sample_attempts: at 0 the search draws nothing and would
    /// end with a status blaming the task, issue #19).
    PositiveCount,
    /// A finite real ≥ 0 (the cost weights: a negative one makes the search prefer states
    /// farther from the goal, or costlier, issue #19).
    Real,
    /// A finite real > 0.
    Positive,
    /// A motion-check resolution: a finite real ≥ `MIN_RESOLUTION_M` (metres) or
    /// `MIN_RESOLUTION_DEG` (degrees); below, one check takes ~10^5 samples per centimetre
    /// (1e-12 never finished, issue #19).
    Resolution,
    /// A real ≥ 0 (may be infinite: no bound).
    NonNegative,
    /// A real in [0, 1].
    Probability,
    /// true or false.
    Flag,
    /// A phase in [0, 1), or none.
    OptionalPhase,
}

impl SettingKind {
    pub fn as_str(self) -> &'static str {
        match self {
            SettingKind::Count => "count",
            SettingKind::PositiveCount => "positive_count",
            SettingKind::Real => "real",
            SettingKind::Positive => "positive",
            SettingKind::Resolution => "resolution",
            SettingKind::NonNegative => "non_negative",
            SettingKind::Probability => "probability",
            SettingKind::Flag => "flag",
            SettingKind::OptionalPhase => "optional_phase",
        }
    }
}

/// A setting's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SettingValue {
    Count(u64),
    Real(f64),
    Flag(bool),
    None,
}

impl std::fmt::Display for SettingValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SettingValue::Count(n) => write!(f, "{n}"),
            SettingValue::Real(x) => write!(f, "{x}"),
            SettingValue::Flag(b) => write!(f, "{b}"),
            SettingValue::None => f.write_str("none"),
        }
    }
}

/// The finest motion-check resolution any setting or call may ask for, in metres of travel.
pub const MIN_RESOLUTION_M: f64 = 1e-5;
/// The finest, in degrees of joint change.
pub const MIN_RESOLUTION_DEG: f64 = 1e-3;

/// One declared setting.
pub struct SettingDecl {
    pub name: &'static str,
    pub kind: SettingKind,
    pub unit: &'static str,
    pub doc: &'static str,
    get: fn(&PlannerSettings) -> SettingValue,
    set: fn(&mut PlannerSettings, SettingValue),
}

impl SettingDecl {
    pub fn get(&self, s: &PlannerSettings) -> SettingValue {
        (self.get)(s)
    }

    /// The value checked against the kind (a count given as a whole real is a count).
    pub fn check(&self, v: SettingValue) -> Result<SettingValue, String> {
        let name = self.name;
        let unit = if self.unit.is_empty() { String::new() } else { format!(" ({})", self.unit) };
        let real = match v {
            SettingValue::Real(x) => Some(x),
            SettingValue::Count(n) => Some(n as f64),
            _ => None,
        };
        match (self.kind, v) {
            (SettingKind::Count, SettingValue::Count(_)) => Ok(v),
            (SettingKind::Count, SettingValue::Real(x)) if x >= 0.0 && x.fract() == 0.0 && x < 2f64.powi(63) => Ok(SettingValue::Count(x as u64)),
            (SettingKind::Count, _) => Err(format!("{name}: expected a whole number >= 0, got {v}")),
            (SettingKind::PositiveCount, SettingValue::Count(n)) if n >= 1 => Ok(v),
            (SettingKind::PositiveCount, SettingValue::Real(x)) if x >= 1.0 && x.fract() == 0.0 && x < 2f64.powi(63) => Ok(SettingValue::Count(x as u64)),
            (SettingKind::PositiveCount, _) => Err(format!("{name}: expected a whole number >= 1, got {v}")),
            (SettingKind::Flag, SettingValue::Flag(_)) => Ok(v),
            (SettingKind::Flag, _) => Err(format!("{name}: expected true or false, got {v}")),
            (SettingKind::OptionalPhase, SettingValue::None) => Ok(v),
            (SettingKind::OptionalPhase, _) => match real {
                Some(x) if (0.0..1.0).contains(&x) => Ok(SettingValue::Real(x)),
                _ => Err(format!("{name}: expected a phase in [0, 1) or none, got {v}")),
            },
            (SettingKind::Real, _) => match real {
                Some(x) if x.is_finite() && x >= 0.0 => Ok(SettingValue::Real(x)),
                _ => Err(format!("{name}: expected a finite number >= 0{unit}, got {v}")),
            },
            (SettingKind::Positive, _) => match real {
                Some(x) if x > 0.0 && x.is_finite() => Ok(SettingValue::Real(x)),
                _ => Err(format!("{name}: expected a finite number > 0{unit}, got {v}")),
            },
            (SettingKind::Resolution, _) => {
                let min = if self.unit == "deg" { MIN_RESOLUTION_DEG } else { MIN_RESOLUTION_M };
                match real {
                    Some(x) if x >= min && x.is_finite() => Ok(SettingValue::Real(x)),
                    _ => Err(format!("{name}: expected a finite number >= {min:e}{unit}, got {v}")),
                }
            }
            (SettingKind::NonNegative, _) => match real {
                Some(x) if x >= 0.0 => Ok(SettingValue::Real(x)),
                _ => Err(format!("{name}: expected a number >= 0{unit}, got {v}")),
            },
            (SettingKind::Probability, _) => match real {
                Some(x) if (0.0..=1.0).contains(&x) => Ok(SettingValue::Real(x)),
                _ => Err(format!("{name}: expected a probability in [0, 1], got {v}")),
            },
        }
    }

    /// Parses a value written as text (`--set k1=200`, `--set concurrent=none`).
    pub fn parse(&self, text: &str) -> Result<SettingValue, String> {
        let t = text.trim();
        let v = match t.to_ascii_lowercase().as_str() {
            "true" | "yes" | "on" => SettingValue::Flag(true),
            "false" | "no" | "off" => SettingValue::Flag(false),
            "none" | "null" => SettingValue::None,
            _ => match (t.parse::<u64>(), t.parse::<f64>()) {
                (Ok(n), _) => SettingValue::Count(n),
                (_, Ok(x)) => SettingValue::Real(x),
                _ => return Err(format!("{}: {t:?} is not a number, a bool or none", self.name)),
            },
        };
        self.check(v)
    }
}

fn count(v: SettingValue) -> usize {
    match v {
        SettingValue::Count(n) => usize::try_from(n).unwrap_or(usize::MAX),
        _ => unreachable!("checked"),
    }
}
fn real(v: SettingValue) -> f64 {
    match v {
        SettingValue::Real(x) => x,
        SettingValue::Count(n) => n as f64,
        _ => unreachable!("checked"),
    }
}
/// An angle given in degrees, kept in radians: unchanged when it already reads as the value
/// given (radians → degrees → radians may move the last bit, and a plan's settings written
/// back must plan the same again).
fn set_degrees(rad: &mut f64, deg: f64) {
    if rad.to_degrees() != deg {
        *rad = deg.to_radians();
    }
}
fn flag(v: SettingValue) -> bool {
    matches!(v, SettingValue::Flag(true))
}

macro_rules! decl {
    ($name:literal, $kind:ident, $unit:literal, $doc:literal, |$s:ident| $get:expr, |$t:ident, $v:ident| $set:expr) => {
        SettingDecl { name: $name, kind: SettingKind::$kind, unit: $unit, doc: $doc, get: |$s| $get, set: |$t, $v| $set }
    };
}

/// Every planner setting, in documentation order.
pub static SETTINGS: &[SettingDecl] = &[
    decl!("seed", Count, "", "seed of every random choice: the same seed gives the same plan",
        |s| SettingValue::Count(s.seed), |s, v| s.seed = match v { SettingValue::Count(n) => n, _ => unreachable!("checked") }),
    decl!("time_limit", NonNegative, "s", "wall-clock limit of the whole plan",
        |s| SettingValue::Real(s.time_limit), |s, v| s.time_limit = real(v)),
    decl!("max_expansions", Count, "", "largest number of expansions (states popped from Q)",
        |s| SettingValue::Count(s.max_expansions as u64), |s, v| s.max_expansions = count(v)),
    decl!("k1", PositiveCount, "", "RRT extensions per manipulation expansion (the paper's k1)",
        |s| SettingValue::Count(s.k1 as u64), |s, v| s.k1 = count(v)),
    decl!("k2", PositiveCount, "", "sampled motions per mobility skill and expansion (the paper's k2)",
        |s| SettingValue::Count(s.k2 as u64), |s, v| s.k2 = count(v)),
    decl!("sample_attempts", PositiveCount, "x k2", "most draws per mobility skill and expansion, x k2, while fewer than k2 / 2 motions were produced",
        |s| SettingValue::Count(s.sample_attempts as u64), |s, v| s.sample_attempts = count(v)),
    decl!("refills", Count, "", "rounds of one more expansion of every live state when Q runs dry (0: end there)",
        |s| SettingValue::Count(s.refills as u64), |s, v| s.refills = count(v)),
    decl!("reach_rounds", PositiveCount, "", "manipulation expansions a state's reach trees get per refill round, then it waits for Q to run dry of other states (such a refill is not counted in refills)",
        |s| SettingValue::Count(s.reach_rounds as u64), |s, v| s.reach_rounds = count(v)),
    decl!("w_g", Real, "m per m", "weight of the distance to go in the priority",
        |s| SettingValue::Real(s.w_g), |s, v| s.w_g = real(v)),
    decl!("w_e", Real, "× arm length per RRT node", "weight of the manipulation effort in the priority, relative to the longer arm's length (shoulder centre to palm, straight)",
        |s| SettingValue::Real(s.w_e), |s, v| s.w_e = real(v)),
    decl!("w_skill", Real, "× arm length", "cost of each mobility skill instance on top of its length, relative to the longer arm's length",
        |s| SettingValue::Real(s.w_skill), |s, v| s.w_skill = real(v)),
    decl!("rrt_step", Positive, "× arm length", "largest palm travel of one RRT extension, relative to the longer arm's length",
        |s| SettingValue::Real(s.rrt_step), |s, v| s.rrt_step = real(v)),
    decl!("connect_bias", Probability, "", "probability that an RRT extension aims at the other tree's newest node",
        |s| SettingValue::Real(s.connect_bias), |s, v| s.connect_bias = real(v)),
    decl!("resolution_m", Resolution, "m", "motion checks of the mobility search: largest travel between samples",
        |s| SettingValue::Real(s.resolution.max_travel), |s, v| s.resolution.max_travel = real(v)),
    decl!("resolution_deg", Resolution, "deg", "motion checks of the mobility search: largest joint change between samples",
        |s| SettingValue::Real(s.resolution.max_joint.to_degrees()), |s, v| set_degrees(&mut s.resolution.max_joint, real(v))),
    decl!("reach_resolution_m", Resolution, "m", "motion checks of the reaching search: largest travel between samples",
        |s| SettingValue::Real(s.reach_resolution.max_travel), |s, v| s.reach_resolution.max_travel = real(v)),
    decl!("reach_resolution_deg", Resolution, "deg", "motion checks of the reaching search: largest joint change between samples",
        |s| SettingValue::Real(s.reach_resolution.max_joint.to_degrees()), |s, v| set_degrees(&mut s.reach_resolution.max_joint, real(v))),
    decl!("final_resolution_m", Resolution, "m", "the certification of a returned plan: largest travel between samples",
        |s| SettingValue::Real(s.final_resolution.max_travel), |s, v| s.final_resolution.max_travel = real(v)),
    decl!("final_resolution_deg", Resolution, "deg", "the certification of a returned plan: largest joint change between samples",
        |s| SettingValue::Real(s.final_resolution.max_joint.to_degrees()), |s, v| set_degrees(&mut s.final_resolution.max_joint, real(v))),
    decl!("shortcut", Flag, "", "shortcut the reach part of the plan (validated)",
        |s| SettingValue::Flag(s.shortcut), |s, v| s.shortcut = flag(v)),
    decl!("dynamic_gait", Flag, "", "walk in the dynamic gait (false: statically, a weight shift and a step per footstep)",
        |s| SettingValue::Flag(s.dynamic_gait), |s, v| s.dynamic_gait = flag(v)),
    decl!("long_steps", Flag, "", "the dynamic gait walks straight runs of footsteps in its longer steps (false: the footstep plan's steps; docs/walking.md)",
        |s| SettingValue::Flag(s.long_steps), |s, v| s.long_steps = flag(v)),
    decl!("max_mobility", Count, "", "most mobility skills in one plan (0: no bound)",
        |s| SettingValue::Count(s.max_mobility as u64), |s, v| s.max_mobility = count(v)),
    decl!("mobility", Flag, "", "use the mobility skills at all (false: the reaching search alone, from the start)",
        |s| SettingValue::Flag(s.mobility), |s, v| s.mobility = flag(v)),
    decl!("merge_mobility", Flag, "", "merge consecutive motions of one mobility skill in the plan when one motion does the same",
        |s| SettingValue::Flag(s.merge_mobility), |s, v| s.merge_mobility = flag(v)),
    decl!("concurrent", OptionalPhase, "", "start the reach while the last mobility motion runs, from this phase of it (none: in sequence)",
        |s| s.concurrent.map_or(SettingValue::None, SettingValue::Real), |s, v| s.concurrent = match v { SettingValue::None => None, v => Some(real(v)) }),
];

/// The declaration of a setting.
pub fn setting(name: &str) -> Option<&'static SettingDecl> {
    SETTINGS.iter().find(|d| d.name == name)
}

impl PlannerSettings {
    /// Sets a setting by name, checked against its declaration.
    pub fn set(&mut self, name: &str, value: SettingValue) -> Result<(), String> {
        let d = setting(name).ok_or_else(|| unknown(name))?;
        let v = d.check(value)?;
        (d.set)(self, v);
        Ok(())
    }

    /// Sets a setting from text (`name=value` on a command line).
    pub fn set_text(&mut self, name: &str, text: &str) -> Result<(), String> {
        let d = setting(name).ok_or_else(|| unknown(name))?;
        let v = d.parse(text)?;
        (d.set)(self, v);
        Ok(())
    }

    /// A setting's value by name.
    pub fn get(&self, name: &str) -> Option<SettingValue> {
        setting(name).map(|d| d.get(self))
    }
}

/// The message for a name that is not a setting (lists the settings).
pub fn unknown(name: &str) -> String {
    let names: Vec<&str> = SETTINGS.iter().map(|d| d.name).collect();
    format!("{name}: unknown planner setting ({})", names.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_reads_back_what_was_written() {
        let d = PlannerSettings::default();
        for decl in SETTINGS {
            let mut s = d.clone();
            let v = decl.get(&d);
            s.set(decl.name, v).unwrap();
            assert_eq!(s, d, "{}: writing its own value changed the settings", decl.name);
            // A different value of the same kind changes exactly this setting.
            let other = match (decl.kind, v) {
                (SettingKind::Flag, SettingValue::Flag(b)) => SettingValue::Flag(!b),
                (SettingKind::Count | SettingKind::PositiveCount, SettingValue::Count(n)) => SettingValue::Count(n + 1),
                (SettingKind::OptionalPhase, _) => SettingValue::Real(0.25),
                (_, SettingValue::Real(x)) => SettingValue::Real(x * 0.5),
                _ => unreachable!(),
            };
            s.set(decl.name, other).unwrap();
            assert_ne!(s, d, "{}", decl.name);
            let changed = SETTINGS.iter().filter(|e| e.get(&s) != e.get(&d)).map(|e| e.name).collect::<Vec<_>>();
            assert_eq!(changed, [decl.name]);
        }
    }

    #[test]
    fn bad_values_name_the_setting() {
        let mut s = PlannerSettings::default();
        for (name, text) in [("k1", "-1"), ("k1", "1.5"), ("rrt_step", "0"), ("connect_bias", "2"), ("shortcut", "3"), ("concurrent", "1"), ("time_limit", "nan"), ("k2", "x"), ("k2", "0"), ("k1", "0"), ("sample_attempts", "0"), ("resolution_m", "1e-12"), ("final_resolution_deg", "0")] {
            let e = s.set_text(name, text).unwrap_err();
            assert!(e.starts_with(name), "{e}");
        }
        assert!(s.set_text("nope", "1").unwrap_err().contains("unknown planner setting"));
        assert_eq!(s, PlannerSettings::default());
        s.set_text("concurrent", "none").unwrap();
        s.set_text("mobility", "false").unwrap();
        assert!(!s.mobility);
    }
}
