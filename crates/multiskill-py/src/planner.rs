//! The planner entry point (`multiskill.plan` wraps `_plan`): conversion only.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use multiskill::math::DVec3;
use multiskill::planner::{default_skills, plan, PlanResult, PlannerSettings, StopCondition};
use multiskill::scene::{Hand, Task, DEFAULT_TOLERANCE};
use multiskill::skills::{Context, Resolution, State};
use multiskill::validity::Checker;

use crate::arrays::{config, shaped, vec1};
use crate::errors::{guard, invalid_argument};
use crate::humanoid::PyHumanoid;
use crate::scene::PyScene;
use crate::validity::parse_mode;

/// The result of a planning run.
#[pyclass(name = "PlanResult", module = "multiskill._native", frozen)]
pub struct PyPlanResult {
    inner: PlanResult,
}

fn settings_from(py: Python<'_>, d: Option<&Bound<'_, PyDict>>, seed: u64, time_limit: f64) -> PyResult<PlannerSettings> {
    let mut s = PlannerSettings { seed, time_limit, ..Default::default() };
    if !(time_limit >= 0.0) {
        return Err(invalid_argument(py, format!("time_limit: must be >= 0, got {time_limit}")));
    }
    let Some(d) = d else { return Ok(s) };
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let num = |what: &str| -> PyResult<f64> {
            v.extract::<f64>().map_err(|_| invalid_argument(py, format!("{key}: expected {what}")))
        };
        let count = |what: &str| -> PyResult<usize> {
            v.extract::<usize>().map_err(|_| invalid_argument(py, format!("{key}: expected {what}")))
        };
        let positive = |x: f64| -> PyResult<f64> {
            if x > 0.0 && x.is_finite() { Ok(x) } else { Err(invalid_argument(py, format!("{key}: must be > 0, got {x}"))) }
        };
        match key.as_str() {
            "k1" => s.k1 = count("a number of RRT extensions (int >= 0)")?,
            "k2" => s.k2 = count("a number of samples (int >= 0)")?,
            "w_g" => s.w_g = num("a float")?,
            "w_e" => s.w_e = num("a float")?,
            "w_skill" => s.w_skill = num("a float")?,
            "max_expansions" => s.max_expansions = count("an int")?,
            "rrt_step" => s.rrt_step = positive(num("a float (m)")?)?,
            "connect_bias" => {
                let x = num("a probability")?;
                if !(0.0..=1.0).contains(&x) {
                    return Err(invalid_argument(py, format!("connect_bias: must be in [0, 1], got {x}")));
                }
                s.connect_bias = x;
            }
            "resolution_m" => s.resolution.max_travel = positive(num("a float (m)")?)?,
            "resolution_deg" => s.resolution.max_joint = positive(num("a float (degrees)")?)?.to_radians(),
            "reach_resolution_m" => s.reach_resolution.max_travel = positive(num("a float (m)")?)?,
            "reach_resolution_deg" => s.reach_resolution.max_joint = positive(num("a float (degrees)")?)?.to_radians(),
            "shortcut" => s.shortcut = v.extract::<bool>().map_err(|_| invalid_argument(py, "shortcut: expected a bool"))?,
            "max_mobility" => s.max_mobility = count("an int")?,
            "concurrent" => {
                if v.is_none() {
                    s.concurrent = None;
                } else {
                    let x = num("a phase in [0, 1) or None")?;
                    if !(0.0..1.0).contains(&x) {
                        return Err(invalid_argument(py, format!("concurrent: must be in [0, 1), got {x}")));
                    }
                    s.concurrent = Some(x);
                }
            }
            "mobility" => s.mobility = v.extract::<bool>().map_err(|_| invalid_argument(py, "mobility: expected a bool"))?,
            "max_repeat" => s.max_repeat = count("an int")?,
            "sample_attempts" => s.sample_attempts = count("an int")?,
            "refills" => s.refills = count("an int")?,
            "merge_mobility" => s.merge_mobility = v.extract::<bool>().map_err(|_| invalid_argument(py, "merge_mobility: expected a bool"))?,
            other => {
                return Err(invalid_argument(
                    py,
                    format!(
                        "{other}: unknown planner setting (k1, k2, w_g, w_e, w_skill, max_expansions, rrt_step, connect_bias, resolution_m, resolution_deg, reach_resolution_m, reach_resolution_deg, shortcut, max_mobility, mobility, max_repeat, sample_attempts, refills, merge_mobility, concurrent)"
                    ),
                ))
            }
        }
    }
    Ok(s)
}

pub fn settings_dict<'py>(py: Python<'py>, s: &PlannerSettings) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("k1", s.k1)?;
    d.set_item("k2", s.k2)?;
    d.set_item("w_g", s.w_g)?;
    d.set_item("w_e", s.w_e)?;
    d.set_item("w_skill", s.w_skill)?;
    d.set_item("seed", s.seed)?;
    d.set_item("time_limit", s.time_limit)?;
    d.set_item("max_expansions", s.max_expansions)?;
    d.set_item("rrt_step", s.rrt_step)?;
    d.set_item("connect_bias", s.connect_bias)?;
    d.set_item("resolution_m", s.resolution.max_travel)?;
    d.set_item("resolution_deg", s.resolution.max_joint.to_degrees())?;
    d.set_item("reach_resolution_m", s.reach_resolution.max_travel)?;
    d.set_item("reach_resolution_deg", s.reach_resolution.max_joint.to_degrees())?;
    d.set_item("final_resolution_m", s.final_resolution.max_travel)?;
    d.set_item("final_resolution_deg", s.final_resolution.max_joint.to_degrees())?;
    d.set_item("shortcut", s.shortcut)?;
    d.set_item("max_mobility", s.max_mobility)?;
    d.set_item("mobility", s.mobility)?;
    d.set_item("max_repeat", s.max_repeat)?;
    d.set_item("sample_attempts", s.sample_attempts)?;
    d.set_item("refills", s.refills)?;
    d.set_item("merge_mobility", s.merge_mobility)?;
    d.set_item("concurrent", s.concurrent)?;
    Ok(d)
}

/// Plans a reaching task (Algorithm 1). Runs in a Rust thread; Ctrl-C in Python stops it
/// cleanly and re-raises KeyboardInterrupt, as does an exception raised by `progress`.
#[pyfunction]
#[pyo3(signature = (h, scene, q=None, hand=None, target=None, tolerance=None, seed=0, time_limit=10.0, settings=None, mode=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn _plan(
    py: Python<'_>,
    h: &PyHumanoid,
    scene: &PyScene,
    q: Option<&Bound<'_, PyAny>>,
    hand: Option<&str>,
    target: Option<[f64; 3]>,
    tolerance: Option<f64>,
    seed: u64,
    time_limit: f64,
    settings: Option<&Bound<'_, PyDict>>,
    mode: Option<&str>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyPlanResult> {
    guard(py, || {
        let settings = settings_from(py, settings, seed, time_limit)?;
        let sc = &scene.inner;
        let task = match (target, &sc.task) {
            (Some(t), st) => {
                let hand = match hand.or(st.as_ref().map(|t| t.hand.as_str())) {
                    Some(s) => Hand::parse(s).ok_or_else(|| invalid_argument(py, format!("hand: \"{s}\" (left, right or either)")))?,
                    None => Hand::Either,
                };
                if t.iter().any(|v| !v.is_finite()) {
                    return Err(invalid_argument(py, "target: values must be finite"));
                }
                Task { hand, target: DVec3::from_array(t), orientation: None, tolerance: tolerance.unwrap_or(DEFAULT_TOLERANCE) }
            }
            (None, Some(t)) => {
                let mut t = t.clone();
                if let Some(s) = hand {
                    t.hand = Hand::parse(s).ok_or_else(|| invalid_argument(py, format!("hand: \"{s}\" (left, right or either)")))?;
                }
                t
            }
            (None, None) => return Err(invalid_argument(py, "target: the scene has no [task]; give target=[x, y, z]")),
        };
        let ctx = Context { humanoid: h.inner.clone(), ik: h.body_ik(py)?, scene: sc.clone() };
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
        let start = State { q, t: 0.0, mode };
        let cancel = Arc::new(AtomicBool::new(false));
        let stop = StopCondition::none().with_cancel(cancel.clone());
        let skills = default_skills(&task);
        // The search runs in its own thread so that this one can watch for Ctrl-C. It wakes
        // this one when done, so that the caller is not kept waiting out a polling interval
        // (a 3 ms plan would otherwise return after 5 ms).
        let done = AtomicBool::new(false);
        let caller = std::thread::current();
        let (result, interrupted) = std::thread::scope(|s| {
            // (A wakeup this loop does not consume leaves a token: one spurious return from a
            // later park on this thread, which parks tolerate.)
            let handle = s.spawn(|| {
                let r = plan(&ctx, &skills, &start, &task, &settings, &stop);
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
        if let Some(e) = interrupted {
            // Ctrl-C: the search stopped cleanly; re-raise KeyboardInterrupt for the caller.
            return Err(e);
        }
        Ok(PyPlanResult { inner: result })
    })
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
        match &self.inner.status {
            multiskill::planner::Status::InfeasibleStart(r) => Some(r.to_string()),
            _ => None,
        }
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
        if !(fps > 0.0 && fps.is_finite()) {
            return Err(invalid_argument(py, format!("fps: must be > 0, got {fps}")));
        }
        let (t, q) = py.detach(|| self.inner.trajectory(fps));
        let n = t.len();
        let nq = self.inner.start.len();
        Ok((vec1(py, t).into_any(), shaped(py, q.into_iter().flatten().collect(), &[n, nq])?))
    }

    /// The RRT trees of the solving reach search as palm segments, (n, 2, 3).
    #[getter]
    fn rrt_edges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let e = &self.inner.rrt_edges;
        let flat: Vec<f64> = e.iter().flat_map(|(a, b)| [a.x, a.y, a.z, b.x, b.y, b.z]).collect();
        shaped(py, flat, &[e.len(), 2, 3])
    }

    /// Re-checks every motion of the plan at a given resolution (m, degrees): None if valid,
    /// else the first failure.
    #[pyo3(signature = (h, scene, resolution_m=0.005, resolution_deg=0.5))]
    fn recheck(&self, py: Python<'_>, h: &PyHumanoid, scene: &PyScene, resolution_m: f64, resolution_deg: f64) -> PyResult<Option<String>> {
        guard(py, || {
            let res = Resolution { max_travel: resolution_m, max_joint: resolution_deg.to_radians() };
            let mut checker = Checker::new(&h.inner, &scene.inner);
            for (k, s) in self.inner.skills.iter().enumerate() {
                if let Err(f) = multiskill::skills::validate_motion(s.motion.as_ref(), &mut checker, &res) {
                    return Ok(Some(format!("skill {k} ({}): {}", s.skill(), f.describe(&h.inner))));
                }
            }
            Ok(None)
        })
    }
}
