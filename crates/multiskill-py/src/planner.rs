//! The planner entry point (`multiskill.plan` wraps `_plan`): conversion only. The task is
//! resolved by the core (`TaskSpec`), the settings set through the core's declaration
//! (`planner::SETTINGS`), the plan re-checked by the core (`PlanResult::recheck`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

use multiskill::math::{quat_from_rpy, DMat3, DQuat, DVec3};
use multiskill::learning::{self, GuideSettings, RecordSettings, TaskRecord};
use multiskill::planner::{MultiSkill, PlanResult, Planner, PlannerSettings, Problem, SettingValue, StopCondition, SETTINGS};
use multiskill::scene::{Hand, Task, TaskSpec};
use multiskill::skills::{Context, Resolution, State};
use multiskill::validity::{Checker, Constraint};
use multiskill::Humanoid;

use crate::arrays::{config, shaped, vec1};
use crate::errors::{guard, invalid_argument};
use crate::humanoid::PyHumanoid;
use crate::scene::PyScene;
use crate::skills::PySkill;
use crate::validity::parse_mode;

/// The result of a planning run.
#[pyclass(name = "PlanResult", module = "multiskill._native", frozen)]
pub struct PyPlanResult {
    inner: PlanResult,
    task: Task,
    /// The task record (JSON, `learning::TaskRecord`) when planned with `learn=True` and solved.
    record: Option<String>,
}

/// The planners `ms.plan(..., planner=)` knows, the default first.
pub const PLANNERS: [&str; 1] = ["multi_skill"];

/// A Python value as a setting's value (a bool before an int: Python's bool is an int).
fn setting_value(v: &Bound<'_, PyAny>) -> Option<SettingValue> {
    if v.is_none() {
        Some(SettingValue::None)
    } else if v.is_instance_of::<PyBool>() {
        v.extract::<bool>().ok().map(SettingValue::Flag)
    } else if let Ok(n) = v.extract::<u64>() {
        Some(SettingValue::Count(n))
    } else {
        v.extract::<f64>().ok().map(SettingValue::Real)
    }
}

fn settings_from(py: Python<'_>, d: Option<&Bound<'_, PyDict>>, seed: &Bound<'_, PyAny>, time_limit: &Bound<'_, PyAny>) -> PyResult<PlannerSettings> {
    let mut s = PlannerSettings::default();
    let mut set = |key: &str, v: &Bound<'_, PyAny>| -> PyResult<()> {
        let value = setting_value(v).ok_or_else(|| invalid_argument(py, format!("{key}: expected a number, a bool or None, got {}", v.get_type().name().map(|n| n.to_string()).unwrap_or_default())))?;
        s.set(key, value).map_err(|e| invalid_argument(py, e))
    };
    set("seed", seed)?;
    set("time_limit", time_limit)?;
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| invalid_argument(py, "settings: keys must be strings"))?;
            set(&key, &v)?;
        }
    }
    Ok(s)
}

pub fn settings_dict<'py>(py: Python<'py>, s: &PlannerSettings) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for decl in SETTINGS {
        match decl.get(s) {
            SettingValue::Count(n) => d.set_item(decl.name, n)?,
            SettingValue::Real(x) => d.set_item(decl.name, x)?,
            SettingValue::Flag(b) => d.set_item(decl.name, b)?,
            SettingValue::None => d.set_item(decl.name, py.None())?,
        }
    }
    Ok(d)
}

/// The planner settings' declaration: name, kind, unit, doc and default of each, in order.
#[pyfunction]
pub fn planner_settings<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let defaults = settings_dict(py, &PlannerSettings::default())?;
    SETTINGS
        .iter()
        .map(|decl| {
            let d = PyDict::new(py);
            d.set_item("name", decl.name)?;
            d.set_item("kind", decl.kind.as_str())?;
            d.set_item("unit", decl.unit)?;
            d.set_item("doc", decl.doc)?;
            d.set_item("default", defaults.get_item(decl.name)?)?;
            Ok(d)
        })
        .collect()
}

/// A setting written as text (`--set NAME=VALUE`), checked: its value.
#[pyfunction]
pub fn parse_setting(py: Python<'_>, name: &str, text: &str) -> PyResult<Py<PyAny>> {
    let decl = multiskill::planner::setting(name).ok_or_else(|| invalid_argument(py, multiskill::planner::unknown_setting(name)))?;
    Ok(match decl.parse(text).map_err(|e| invalid_argument(py, e))? {
        SettingValue::Count(n) => n.into_pyobject(py)?.into_any().unbind(),
        SettingValue::Real(x) => x.into_pyobject(py)?.into_any().unbind(),
        SettingValue::Flag(b) => PyBool::new(py, b).to_owned().into_any().unbind(),
        SettingValue::None => py.None(),
    })
}

/// A Python callable `(q) -> bool | str | None` as a constraint: True or None accept, False
/// refuses, a string refuses with that reason. An exception refuses, stops the search and is
/// raised again when the plan returns.
struct PyConstraint {
    name: String,
    f: Py<PyAny>,
    error: Arc<Mutex<Option<PyErr>>>,
    cancel: Arc<AtomicBool>,
}

impl Constraint for PyConstraint {
    fn name(&self) -> &str {
        &self.name
    }
    fn check(&self, _h: &Humanoid, q: &[f64]) -> Result<(), String> {
        Python::attach(|py| {
            let out = match self.f.bind(py).call1((vec1(py, q.to_vec()),)) {
                Ok(o) => o,
                Err(e) => {
                    let msg = format!("raised {e}");
                    // The first one is raised again; later ones only refuse.
                    if let Ok(mut slot) = self.error.lock() {
                        slot.get_or_insert(e);
                    }
                    self.cancel.store(true, Ordering::Relaxed);
                    return Err(msg);
                }
            };
            if out.is_none() {
                return Ok(());
            }
            if let Ok(s) = out.cast::<PyString>() {
                return Err(s.to_string());
            }
            match out.is_truthy() {
                Ok(true) => Ok(()),
                _ => Err("refused".to_string()),
            }
        })
    }
}

fn constraints_from(py: Python<'_>, list: Option<&Bound<'_, PyAny>>, error: &Arc<Mutex<Option<PyErr>>>, cancel: &Arc<AtomicBool>) -> PyResult<Vec<Arc<dyn Constraint>>> {
    let Some(list) = list else { return Ok(Vec::new()) };
    let mut out: Vec<Arc<dyn Constraint>> = Vec::new();
    for (i, f) in list.try_iter().map_err(|_| invalid_argument(py, "constraints: expected a list of callables"))?.enumerate() {
        let f = f?;
        if !f.is_callable() {
            return Err(invalid_argument(py, format!("constraints[{i}]: expected a callable (q) -> bool | str")));
        }
        let name = f.getattr("__name__").and_then(|n| n.extract::<String>()).unwrap_or_else(|_| format!("constraint {i}"));
        out.push(Arc::new(PyConstraint { name, f: f.unbind(), error: error.clone(), cancel: cancel.clone() }));
    }
    Ok(out)
}

/// The task from the arguments and the scene's `[task]` (the core resolves it).
#[allow(clippy::too_many_arguments)]
pub fn task_from(
    py: Python<'_>,
    scene: &PyScene,
    hand: Option<&str>,
    target: Option<[f64; 3]>,
    orientation: Option<[[f64; 3]; 3]>,
    orientation_rpy_deg: Option<[f64; 3]>,
    tolerance: Option<f64>,
    angular_tolerance_deg: Option<f64>,
) -> PyResult<Task> {
    let hand = hand.map(|s| Hand::parse(s).ok_or_else(|| invalid_argument(py, format!("hand: \"{s}\" (left, right or either)")))).transpose()?;
    let orientation = match (orientation, orientation_rpy_deg) {
        (Some(_), Some(_)) => return Err(invalid_argument(py, "orientation: give a rotation matrix or orientation_rpy_deg, not both")),
        (Some(m), None) => {
            // Rows as given; a rotation within 1e-6 (orthonormal, determinant +1).
            let m = DMat3::from_cols_array_2d(&m).transpose();
            let err = (m.transpose() * m - DMat3::IDENTITY).to_cols_array().iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if !(err <= 1e-6 && m.determinant() > 0.0) {
                return Err(invalid_argument(py, "orientation: expected a (3, 3) rotation matrix (orthonormal, determinant +1)"));
            }
            Some(DQuat::from_mat3(&m).normalize())
        }
        (None, r) => r.map(|r| quat_from_rpy(DVec3::from_array(r) * std::f64::consts::PI / 180.0)),
    };
    let spec = TaskSpec {
        hand,
        target: target.map(DVec3::from_array),
        orientation,
        tolerance,
        angular_tolerance: angular_tolerance_deg.map(f64::to_radians),
    };
    spec.resolve(scene.inner.task.as_ref()).map_err(|(field, msg)| invalid_argument(py, format!("{field}: {msg}")))
}

/// Plans a reaching task (Algorithm 1). Runs in a Rust thread; Ctrl-C in Python stops it
/// cleanly and re-raises KeyboardInterrupt, as does an exception raised by `progress` or by
/// a constraint.
#[pyfunction]
#[pyo3(signature = (h, scene, q=None, hand=None, target=None, tolerance=None, orientation=None, orientation_rpy_deg=None, angular_tolerance_deg=None, seed=None, time_limit=None, settings=None, mode=None, progress=None, constraints=None, skills=None, planner=None, guide=None, learn=false, carry=None, segments=None))]
#[allow(clippy::too_many_arguments)]
pub fn _plan(
    py: Python<'_>,
    h: &PyHumanoid,
    scene: &PyScene,
    q: Option<&Bound<'_, PyAny>>,
    hand: Option<&str>,
    target: Option<[f64; 3]>,
    tolerance: Option<f64>,
    orientation: Option<[[f64; 3]; 3]>,
    orientation_rpy_deg: Option<[f64; 3]>,
    angular_tolerance_deg: Option<f64>,
    seed: Option<&Bound<'_, PyAny>>,
    time_limit: Option<&Bound<'_, PyAny>>,
    settings: Option<&Bound<'_, PyDict>>,
    mode: Option<&str>,
    progress: Option<&Bound<'_, PyAny>>,
    constraints: Option<&Bound<'_, PyAny>>,
    skills: Option<Vec<PyRef<'_, PySkill>>>,
    planner: Option<&str>,
    guide: Option<&str>,
    learn: bool,
    carry: Option<&str>,
    segments: Option<&str>,
) -> PyResult<PyPlanResult> {
    guard(py, || {
        if let Some(reloc) = scene.inner.relocation.as_ref().filter(|_| target.is_none()) {
            if q.is_some() || skills.is_some() || guide.is_some() || learn || orientation.is_some() || orientation_rpy_deg.is_some() || hand.is_some() {
                return Err(invalid_argument(py, "a relocation (the scene's [task] kind = \"relocate\") takes none of q, hand, orientation, skills, guide, learn: it starts holding the object at `from`"));
            }
            let zero = 0u64.into_pyobject(py)?.into_any();
            let ten = 10.0f64.into_pyobject(py)?.into_any();
            let settings = settings_from(py, settings, seed.unwrap_or(&zero), time_limit.unwrap_or(&ten))?;
            if planner.is_some_and(|p| p != PLANNERS[0]) {
                return Err(invalid_argument(py, format!("planner: a relocation is planned by {}", PLANNERS[0])));
            }
            let task = task_from(py, scene, None, None, None, None, tolerance, angular_tolerance_deg)?;
            let cancel = Arc::new(AtomicBool::new(false));
            let constraint_error = Arc::new(Mutex::new(None));
            let extra = constraints_from(py, constraints, &constraint_error, &cancel)?;
            let result = relocate(py, h, scene, reloc, &task, &settings, &extra, carry, segments, &cancel, progress)?;
            if let Some(e) = constraint_error.lock().ok().and_then(|mut e| e.take()) {
                return Err(e);
            }
            return result.map(|inner| PyPlanResult { inner, task, record: None });
        }
        if segments.is_some() {
            return Err(invalid_argument(py, "demonstration: only a relocation (the scene's [task] kind = \"relocate\") follows a demonstration"));
        }
        if carry.is_some() {
            return Err(invalid_argument(py, "carry: only a relocation (the scene's [task] kind = \"relocate\") takes a carry constraint"));
        }
        let zero = 0u64.into_pyobject(py)?.into_any();
        let ten = 10.0f64.into_pyobject(py)?.into_any();
        let settings = settings_from(py, settings, seed.unwrap_or(&zero), time_limit.unwrap_or(&ten))?;
        let task = task_from(py, scene, hand, target, orientation, orientation_rpy_deg, tolerance, angular_tolerance_deg)?;
        let cancel = Arc::new(AtomicBool::new(false));
        let constraint_error = Arc::new(Mutex::new(None));
        let default_skills = skills.is_none();
        let mut problem = problem_from(py, h, scene, q, mode, &task, skills)?;
        if default_skills && !(settings.dynamic_gait && settings.long_steps) {
            problem = problem.with_gait(settings.dynamic_gait, settings.long_steps);
        }
        problem.constraints = constraints_from(py, constraints, &constraint_error, &cancel)?;
        if let Some(text) = guide {
            let record = TaskRecord::from_json(text).map_err(|e| invalid_argument(py, format!("guide: {e}")))?;
            problem.sampler = Arc::new(learning::sampler_of(&record, GuideSettings::default()));
            problem.mobility_hint = learning::hint_of(&problem, &record);
        }
        let seed_value = settings.seed;
        let stop = StopCondition::none().with_cancel(cancel.clone());
        let planner: Box<dyn Planner> = match planner.unwrap_or(PLANNERS[0]) {
            "multi_skill" => Box::new(MultiSkill::new(settings)),
            other => return Err(invalid_argument(py, format!("planner: \"{other}\" is not a planner ({})", PLANNERS.join(", ")))),
        };
        let (result, interrupted) = run_watched(py, || planner.solve(&problem, &stop), &cancel, progress);
        if let Some(e) = constraint_error.lock().ok().and_then(|mut e| e.take()) {
            return Err(e);
        }
        if let Some(e) = interrupted {
            // Ctrl-C: the search stopped cleanly; re-raise KeyboardInterrupt for the caller.
            return Err(e);
        }
        let record = if learn {
            let scene_name = scene.inner.path.as_ref().map(|p| p.display().to_string()).or_else(|| scene.inner.name.clone());
            learning::record_of(&problem, &result, &RecordSettings::default(), scene_name, Some(seed_value)).map(|r| r.to_json())
        } else {
            None
        };
        Ok(PyPlanResult { inner: result, task, record })
    })
}

/// Plans the scene's relocation (with its constraint, or `carry` instead: none, orientation,
/// line, position). `Ok(Err(e))`: Ctrl-C or a failing progress callback.
#[allow(clippy::too_many_arguments)]
fn relocate(
    py: Python<'_>,
    h: &PyHumanoid,
    scene: &PyScene,
    reloc: &multiskill::scene::Relocation,
    task: &Task,
    settings: &PlannerSettings,
    extra: &[Arc<dyn Constraint>],
    carry: Option<&str>,
    segments_text: Option<&str>,
    cancel: &Arc<AtomicBool>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyResult<PlanResult>> {
    use multiskill::scene::ConstraintSpec;
    if carry.is_some() && segments_text.is_some() {
        return Err(invalid_argument(py, "carry: give a carry constraint or a demonstration, not both"));
    }
    let spec = match carry {
        None if segments_text.is_some() => ConstraintSpec::Demonstration("(given)".into()),
        None => reloc.constraint.clone(),
        Some("none") => ConstraintSpec::Free,
        Some("orientation") => ConstraintSpec::Orientation,
        Some("line") => ConstraintSpec::Line,
        Some("position") => ConstraintSpec::Position,
        Some(other) => return Err(invalid_argument(py, format!("carry: \"{other}\" (none, orientation, line, position; the scene's constraint when not given)"))),
    };
    let segments = match (&spec, segments_text) {
        (_, Some(text)) => Some(learning::read_segments(text).map_err(|e| invalid_argument(py, format!("demonstration: {e}")))?),
        (ConstraintSpec::Demonstration(path), None) => {
            let text = multiskill::error::read_text(path).map_err(|e| invalid_argument(py, format!("task.constraint.demonstration: {e}")))?;
            Some(learning::read_segments(&text).map_err(|e| invalid_argument(py, format!("task.constraint.demonstration: {}: {e}", path.display())))?)
        }
        _ => None,
    };
    let sc = &scene.inner;
    let ctx = Context { humanoid: h.inner.clone(), ik: h.body_ik(py)?, scene: sc.clone(), interrupt: Default::default() };
    let q = match &sc.humanoid {
        Some(p) => p.standing(&h.inner),
        None => h.inner.standing.clone(),
    };
    let mode = Checker::new(&h.inner, sc).mode(&q).map_err(|r| invalid_argument(py, format!("the standing start: {r}")))?;
    let standing = State { q, t: 0.0, mode };
    let pieces = match learning::pieces(&spec, segments.as_deref(), &reloc.from, reloc.to, reloc.to_orientation, task) {
        Ok(p) => p,
        Err(why) => {
            let status = multiskill::planner::Status::TargetBreaksConstraint(why);
            return Ok(Ok(PlanResult::unsolved(status, Default::default(), settings.clone(), &standing.q)));
        }
    };
    let stop = StopCondition::none().with_cancel(cancel.clone());
    let (result, interrupted) = run_watched(py, || learning::plan_relocation(&ctx, &standing, reloc, &pieces, task, settings, extra, &stop), cancel, progress);
    Ok(match interrupted {
        Some(e) => Err(e),
        None => Ok(result),
    })
}

/// The problem of a task in a scene, from `q` (default: standing where the scene places the
/// humanoid) in `mode` (default: the one `q` stands in), with the given skills (default:
/// the task's default set).
pub fn problem_from(py: Python<'_>, h: &PyHumanoid, scene: &PyScene, q: Option<&Bound<'_, PyAny>>, mode: Option<&str>, task: &Task, skills: Option<Vec<PyRef<'_, PySkill>>>) -> PyResult<Problem> {
    let sc = &scene.inner;
    let ctx = Context { humanoid: h.inner.clone(), ik: h.body_ik(py)?, scene: sc.clone(), interrupt: Default::default() };
    let q = match q {
        Some(q) => config(q, "q", h.inner.nq(), true)?,
        None => match &sc.humanoid {
            Some(p) => p.standing(&h.inner),
            None => h.inner.standing.clone(),
        },
    };
    let mode = match parse_mode(py, mode)? {
        Some(m) => m,
        None => Checker::new(&h.inner, sc).mode(&q).map_err(|r| invalid_argument(py, format!("q: {r}")))?,
    };
    let mut problem = Problem::from_task(ctx, State { q, t: 0.0, mode }, task);
    if let Some(skills) = skills {
        if skills.is_empty() {
            return Err(invalid_argument(py, "skills: expected at least one skill"));
        }
        problem.skills = skills.iter().map(|s| s.inner.clone()).collect();
    }
    Ok(problem)
}

/// Runs `solve` in its own thread so that this one can watch for Ctrl-C and call `progress`
/// (about twice a second); either stops the search through `cancel`. The search wakes this
/// thread when done, so that the caller is not kept waiting out a polling interval.
fn run_watched<F: FnOnce() -> PlanResult + Send>(py: Python<'_>, solve: F, cancel: &AtomicBool, progress: Option<&Bound<'_, PyAny>>) -> (PlanResult, Option<PyErr>) {
    let done = AtomicBool::new(false);
    let caller = std::thread::current();
    let (result, interrupted) = std::thread::scope(|s| {
        // (A wakeup this loop does not consume leaves a token: one spurious return from a
        // later park on this thread, which parks tolerate.)
        let handle = s.spawn(|| {
            let r = solve();
            done.store(true, Ordering::Release);
            caller.unpark();
            r
        });
        let mut interrupted = None;
        let t0 = std::time::Instant::now();
        let mut next_report = 0.5;
        // `is_finished` too: a thread that panicked never sets `done`.
        while !done.load(Ordering::Acquire) && !handle.is_finished() {
            py.detach(|| std::thread::park_timeout(Duration::from_millis(5)));
            if interrupted.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    interrupted = Some(e);
                }
            }
            let elapsed = t0.elapsed().as_secs_f64();
            if let (Some(cb), true, None) = (progress, elapsed >= next_report, &interrupted) {
                next_report += 0.5;
                if let Err(e) = cb.call1((elapsed,)) {
                    // A failing callback (or Ctrl-C inside it) stops the search.
                    cancel.store(true, Ordering::Relaxed);
                    interrupted = Some(e);
                }
            }
        }
        (handle.join(), interrupted)
    });
    // A panic in the planner thread: re-raised here, where `guard` makes it an InternalError.
    let result = result.unwrap_or_else(|payload| std::panic::resume_unwind(payload));
    (result, interrupted)
}

#[pymethods]
impl PyPlanResult {
    /// "solved", "timed_out", "expansion_limit", "cancelled", "infeasible_start",
    /// "target_never_in_range" or "exhausted".
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status.code()
    }

    /// Why the start was infeasible (None otherwise).
    #[getter]
    fn start_reason(&self) -> Option<String> {
        self.inner.status.reason()
    }

    /// The skill sequence: dicts with skill, param, start_time, duration, length, mode_before,
    /// mode_after.
    #[getter]
    fn skills<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .skills
            .iter()
            .map(|s| {
                let d = PyDict::new(py);
                d.set_item("skill", s.skill())?;
                d.set_item("param", s.motion.param().as_slice().to_vec())?;
                d.set_item("start_time", s.start_time)?;
                d.set_item("duration", s.duration())?;
                d.set_item("length", s.motion.length())?;
                d.set_item("mode_before", s.motion.start_mode().to_string())?;
                d.set_item("mode_after", s.motion.end_mode().to_string())?;
                Ok(d)
            })
            .collect()
    }

    /// Counters and times (seconds) of the search.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner.stats;
        let d = PyDict::new(py);
        d.set_item("expansions", s.expansions)?;
        d.set_item("rrt_nodes", s.rrt_nodes)?;
        d.set_item("motions_tried", s.motions_tried)?;
        d.set_item("motions_valid", s.motions_valid)?;
        d.set_item("collision_checks", s.collision_checks)?;
        d.set_item("mobility_expansions", s.mobility_expansions)?;
        d.set_item("manipulation_expansions", s.manipulation_expansions)?;
        d.set_item("tree_states", s.tree_states)?;
        d.set_item("recheck_failures", s.recheck_failures)?;
        d.set_item("reach_checks", s.reach_checks)?;
        d.set_item("landmarks_guided", s.landmarks_guided)?;
        d.set_item("landmarks_uniform", s.landmarks_uniform)?;
        d.set_item("hint_motions", s.hint_motions)?;
        d.set_item("hint_memos", s.hint_memos)?;
        d.set_item("time_mobility", s.time_mobility.as_secs_f64())?;
        d.set_item("time_manipulation", s.time_manipulation.as_secs_f64())?;
        d.set_item("time_post", s.time_post.as_secs_f64())?;
        d.set_item("time_total", s.time_total.as_secs_f64())?;
        Ok(d)
    }

    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        settings_dict(py, &self.inner.settings)
    }

    /// Total duration of the planned motion, seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The start configuration.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec1(py, self.inner.start.clone()).into_any()
    }

    /// The trajectory at ``fps``: (times (T,), configurations (T, nq)).
    fn trajectory<'py>(&self, py: Python<'py>, fps: f64) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        self.inner.check_fps(fps).map_err(|m| invalid_argument(py, m))?;
        let (t, q) = py.detach(|| self.inner.trajectory(fps));
        let n = t.len();
        let nq = self.inner.start.len();
        Ok((vec1(py, t).into_any(), shaped(py, q.into_iter().flatten().collect(), &[n, nq])?))
    }

    /// At the trajectory's times at ``fps``: the floor point balance was checked at where it
    /// is not the centre of mass's projection (a dynamic walk's zero-moment point, (x, y)),
    /// else None.
    fn balance_points(&self, py: Python<'_>, fps: f64) -> PyResult<Vec<Option<(f64, f64)>>> {
        self.inner.check_fps(fps).map_err(|m| invalid_argument(py, m))?;
        Ok(self.inner.balance_points(fps).into_iter().map(|p| p.map(|p| (p.x, p.y))).collect())
    }

    /// The RRT trees of the solving reach search as palm segments, (n, 2, 3).
    #[getter]
    fn rrt_edges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let e = &self.inner.rrt_edges;
        let flat: Vec<f64> = e.iter().flat_map(|(a, b)| [a.x, a.y, a.z, b.x, b.y, b.z]).collect();
        shaped(py, flat, &[e.len(), 2, 3])
    }

    /// The plan's task record as JSON (planned with ``learn=True``, solved, and ending with a
    /// reach the memory can keep), else None.
    #[getter]
    fn record(&self) -> Option<String> {
        self.record.clone()
    }

    /// The task planned (resolved from the arguments and the scene): hand, target,
    /// orientation (a unit quaternion x, y, z, w, or None), tolerance (m), angular_tolerance_deg.
    #[getter]
    fn task<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.task;
        let d = PyDict::new(py);
        d.set_item("hand", t.hand.as_str())?;
        d.set_item("target", t.target.to_array().to_vec())?;
        d.set_item("orientation", t.orientation.map(|o| o.to_array().to_vec()))?;
        d.set_item("tolerance", t.tolerance)?;
        d.set_item("angular_tolerance_deg", t.angular_tolerance.to_degrees())?;
        Ok(d)
    }

    /// Re-checks every motion of the plan at a given resolution (m, degrees): None if valid,
    /// else the first failure.
    #[pyo3(signature = (h, scene, resolution_m=0.005, resolution_deg=0.5))]
    fn recheck(&self, py: Python<'_>, h: &PyHumanoid, scene: &PyScene, resolution_m: f64, resolution_deg: f64) -> PyResult<Option<String>> {
        guard(py, || {
            // Bounded below: a resolution of 0 (or 1e-12) would take forever.
            use multiskill::planner::{MIN_RESOLUTION_DEG, MIN_RESOLUTION_M};
            if !(resolution_m >= MIN_RESOLUTION_M && resolution_m.is_finite() && resolution_deg >= MIN_RESOLUTION_DEG && resolution_deg.is_finite()) {
                return Err(invalid_argument(py, format!("resolution: expected resolution_m >= {MIN_RESOLUTION_M:e} (m) and resolution_deg >= {MIN_RESOLUTION_DEG:e} (degrees), got {resolution_m} and {resolution_deg}")));
            }
            let res = Resolution { max_travel: resolution_m, max_joint: resolution_deg.to_radians() };
            let mut checker = Checker::new(&h.inner, &scene.inner);
            Ok(self.inner.recheck(&mut checker, &res).err().map(|f| format!("skill {} ({}): {}", f.index, f.skill, f.why.describe(&h.inner))))
        })
    }
}
