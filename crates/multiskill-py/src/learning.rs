//! The learning module's Python face (`multiskill.memory` builds on it): a task's queries,
//! the ranking of remembered tasks, blocked attractor segments. Conversion only.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use multiskill::learning::{self, distance, RecordSettings, SimilarityWeights, TaskKey, TaskRecord};
use multiskill::math::{DQuat, DVec3};
use multiskill::planner::{PlannerSettings, Problem};
use multiskill::skills::Param;

use crate::arrays::{rows, vector};
use crate::errors::{guard, invalid_argument};
use crate::humanoid::PyHumanoid;
use crate::planner::{problem_from, task_from};
use crate::scene::PyScene;
use crate::skills::PySkill;

/// One hand's query of a task: what the memory's pre-filter and the similarity need.
#[pyclass(name = "TaskQuery", module = "multiskill._native", frozen)]
pub struct PyTaskQuery {
    problem: Problem,
    query: learning::Query,
}

/// The queries of a task (one per hand it allows), from `q` in the scene.
#[pyfunction]
#[pyo3(signature = (h, scene, q=None, hand=None, target=None, tolerance=None, orientation=None, orientation_rpy_deg=None, angular_tolerance_deg=None, mode=None, skills=None))]
#[allow(clippy::too_many_arguments)]
pub fn _task_queries(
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
    mode: Option<&str>,
    skills: Option<Vec<PyRef<'_, PySkill>>>,
) -> PyResult<Vec<PyTaskQuery>> {
    guard(py, || {
        let task = task_from(py, scene, hand, target, orientation, orientation_rpy_deg, tolerance, angular_tolerance_deg)?;
        let problem = problem_from(py, h, scene, q, mode, &task, skills)?;
        Ok(learning::queries(&problem, &RecordSettings::default()).into_iter().map(|query| PyTaskQuery { problem: problem.clone(), query }).collect())
    })
}

fn quat_wxyz(v: &[f64]) -> Option<DQuat> {
    (v.len() == 4 && v.iter().all(|x| x.is_finite())).then(|| DQuat::from_xyzw(v[1], v[2], v[3], v[0]).normalize())
}

#[pymethods]
impl PyTaskQuery {
    /// The manipulation skill ("reach_right") and hand ("left" / "right").
    #[getter]
    fn skill(&self) -> String {
        self.query.skill.name().to_string()
    }
    #[getter]
    fn hand(&self) -> &'static str {
        if self.query.hand == multiskill::LimbName::LeftArm {
            "left"
        } else {
            "right"
        }
    }
    #[getter]
    fn model_hash(&self) -> String {
        self.query.model_hash.clone()
    }
    /// The target in the start's body frame, m.
    #[getter]
    fn target(&self) -> [f64; 3] {
        self.query.key.target.to_array()
    }
    /// The local obstacles' radius, m.
    #[getter]
    fn radius(&self) -> f64 {
        self.query.key.radius
    }
    /// The key, as the memory's scoring fields: start_param, target, orientation (w, x, y, z
    /// or None), obstacles_start, obstacles_goal (n, 10), radius.
    fn key<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let k = &self.query.key;
        let d = PyDict::new(py);
        d.set_item("start_param", k.start_param.to_vec())?;
        d.set_item("target", k.target.to_array().to_vec())?;
        d.set_item("orientation", k.orientation.map(|o| vec![o.w, o.x, o.y, o.z]))?;
        d.set_item("obstacles_start", k.obstacles_start.iter().map(|o| o.to_vec()).collect::<Vec<_>>())?;
        d.set_item("obstacles_goal", k.obstacles_goal.iter().map(|o| o.to_vec()).collect::<Vec<_>>())?;
        d.set_item("radius", k.radius)?;
        Ok(d)
    }

    /// dist(this task, each candidate) (paper §4.1, `learning::similarity`): per candidate
    /// (total, start, goal, obstacles), m. A candidate is a mapping with `start_param`,
    /// `target`, `orientation` (w, x, y, z; None or NaN: none), `obstacles_start`,
    /// `obstacles_goal` ((n, 10) arrays) and `radius`.
    #[pyo3(signature = (candidates, h1=1.0, h2=1.0, rotation_length=0.1))]
    fn distances(&self, py: Python<'_>, candidates: Vec<Bound<'_, PyAny>>, h1: f64, h2: f64, rotation_length: f64) -> PyResult<Vec<(f64, f64, f64, f64)>> {
        guard(py, || {
            let w = SimilarityWeights { h1, h2, rotation_length };
            let mut out = Vec::with_capacity(candidates.len());
            for (i, c) in candidates.iter().enumerate() {
                let field = |name: &str| c.get_item(name).map_err(|_| invalid_argument(py, format!("candidates[{i}]: no field {name}")));
                let target = vector(&field("target")?, &format!("candidates[{i}].target"))?;
                if target.len() != 3 {
                    return Err(invalid_argument(py, format!("candidates[{i}].target: expected 3 values, got {}", target.len())));
                }
                let orientation = field("orientation")?;
                let orientation = if orientation.is_none() { None } else { quat_wxyz(&vector(&orientation, &format!("candidates[{i}].orientation"))?) };
                let key = TaskKey {
                    start_param: Param::new(&vector(&field("start_param")?, &format!("candidates[{i}].start_param"))?),
                    target: DVec3::from_slice(&target),
                    orientation,
                    obstacles_start: rows::<10>(&field("obstacles_start")?, &format!("candidates[{i}].obstacles_start"))?,
                    obstacles_goal: rows::<10>(&field("obstacles_goal")?, &format!("candidates[{i}].obstacles_goal"))?,
                    radius: field("radius")?.extract().map_err(|_| invalid_argument(py, format!("candidates[{i}].radius: expected a number")))?,
                };
                if key.start_param.len() != self.query.key.start_param.len() {
                    return Err(invalid_argument(py, format!("candidates[{i}].start_param: {} values, this skill's have {}", key.start_param.len(), self.query.key.start_param.len())));
                }
                let d = distance(&self.problem.ctx, self.query.skill.as_ref(), &self.query.key, &key, &w);
                out.push((d.total, d.start, d.goal, d.obstacles));
            }
            Ok(out)
        })
    }

    /// How many of a record's attractor segments this scene blocks, of how many; None when the
    /// record does not fit this task (another skill or model).
    fn blocked(&self, py: Python<'_>, record: &str) -> PyResult<Option<(usize, usize)>> {
        guard(py, || {
            let r = TaskRecord::from_json(record).map_err(|e| invalid_argument(py, format!("record: {e}")))?;
            let res = PlannerSettings::default().reach_resolution;
            Ok(py.detach(|| learning::blocked_segments(&self.problem, &r, &res)))
        })
    }
}

/// The attractors of a palm path (n, 3) at a line-fit tolerance (m): their indices, ends
/// included (line-tracking segmentation, paper §4.2).
#[pyfunction]
pub fn _segment_by_lines(py: Python<'_>, points: &Bound<'_, PyAny>, tolerance: f64) -> PyResult<Vec<usize>> {
    let p = rows::<3>(points, "points")?;
    if !(tolerance > 0.0 && tolerance.is_finite()) {
        return Err(invalid_argument(py, format!("tolerance: expected a number > 0, got {tolerance}")));
    }
    let p: Vec<DVec3> = p.iter().map(|r| DVec3::from_array(*r)).collect();
    Ok(learning::segment_by_lines(&p, tolerance))
}

/// Checks a record (JSON) as the core reads it: the record back as JSON, or a clear error.
#[pyfunction]
pub fn _check_record(py: Python<'_>, record: &str) -> PyResult<String> {
    TaskRecord::from_json(record).map(|r| r.to_json()).map_err(|e| invalid_argument(py, format!("record: {e}")))
}

/// A segments file's text checked (`learning::read_segments`): the types of its segments in
/// order, or an InvalidArgumentError naming the bad field.
#[pyfunction]
pub fn _check_segments(py: Python<'_>, text: &str) -> PyResult<Vec<String>> {
    use multiskill::learning::SegmentKind;
    let segs = multiskill::learning::read_segments(text).map_err(|e| invalid_argument(py, format!("segments: {e}")))?;
    Ok(segs
        .iter()
        .map(|s| {
            match s.kind {
                SegmentKind::Stationary => "stationary",
                SegmentKind::Rotation => "rotation",
                SegmentKind::Translation => "translation",
                SegmentKind::RotationAxis => "rotation_axis",
                SegmentKind::TranslationLine => "translation_line",
                SegmentKind::TranslationPlane => "translation_plane",
            }
            .to_string()
        })
        .collect())
}

/// A record's palm path (n, 3) and attractors (m, 3) placed in the world for the start
/// configuration `q` (`learning::placed_path`).
#[pyfunction]
pub fn _placed_path<'py>(py: Python<'py>, record: &str, q: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let r = TaskRecord::from_json(record).map_err(|e| invalid_argument(py, format!("record: {e}")))?;
    let q = vector(q, "q")?;
    if q.len() < 7 || q.len() != r.start_q.len() {
        return Err(invalid_argument(py, format!("q: expected {} values (the record's model), got {}", r.start_q.len(), q.len())));
    }
    let (path, attractors) = learning::placed_path(&r, &q);
    let flat = |v: Vec<DVec3>| v.into_iter().flat_map(|p| p.to_array()).collect::<Vec<f64>>();
    let (n, m) = (path.len(), attractors.len());
    Ok((crate::arrays::shaped(py, flat(path), &[n, 3])?, crate::arrays::shaped(py, flat(attractors), &[m, 3])?))
}
