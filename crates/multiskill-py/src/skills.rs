//! Skills and motions (`multiskill.skills`): conversion only; the skills are the core's.

use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use multiskill::math::{pose_from_rows, DVec3};
use multiskill::model::LimbName;
use multiskill::skills::{
    validate_motion, Balance, BalanceSettings, Context, Goal, Motion, NamedSettings, Param, Reach, ReachSettings, Resolution, Skill, SkillKind, State,
    Step, StepSettings,
};
use multiskill::validity::Checker;

use crate::arrays::{config, shaped, vec1};
use crate::errors::{guard, invalid_argument};
use crate::humanoid::PyHumanoid;
use crate::scene::PyScene;
use crate::validity::parse_mode;

/// A skill: a controller with its own parameter space that turns a parameter into a motion.
/// Subclassed in Python by `multiskill.skills.Reach`, `Step` and `Balance`.
#[pyclass(name = "Skill", module = "multiskill._native", frozen, subclass)]
pub struct PySkill {
    pub(crate) inner: Arc<dyn Skill>,
    /// The skill's settings by name (all of them, defaults included), each with whether it
    /// is a count.
    settings: Vec<(&'static str, f64, bool)>,
}

/// Settings of a skill from its defaults and a dict of overrides (the core checks each).
fn skill_settings<S: NamedSettings>(py: Python<'_>, mut s: S, d: Option<&Bound<'_, PyDict>>) -> PyResult<(S, Vec<(&'static str, f64, bool)>)> {
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| invalid_argument(py, "settings: keys must be strings"))?;
            let x: f64 = v.extract().map_err(|_| invalid_argument(py, format!("{key}: expected a number")))?;
            s.set(&key, x).map_err(|e| invalid_argument(py, e))?;
        }
    }
    let named = s.names().iter().map(|&n| (n, s.get(n).expect("a declared name"), s.is_count(n))).collect();
    Ok((s, named))
}

impl PySkill {
    fn make(py: Python<'_>, kind: &str, side_name: Option<&str>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<PySkill> {
        match kind {
            "reach" => {
                let arm = side(py, "hand", side_name.unwrap_or("right"), true)?.expect("an arm");
                let (s, named) = skill_settings(py, ReachSettings::default(), settings)?;
                Ok(PySkill { inner: Arc::new(Reach::new(arm, s)), settings: named })
            }
            "step" => {
                let foot = side(py, "foot", side_name.unwrap_or("either"), false)?;
                let (s, named) = skill_settings(py, StepSettings::default(), settings)?;
                Ok(PySkill { inner: Arc::new(Step::new(foot, s)), settings: named })
            }
            "balance" => {
                if side_name.is_some() {
                    return Err(invalid_argument(py, "balance takes no hand or foot"));
                }
                let (s, named) = skill_settings(py, BalanceSettings::default(), settings)?;
                Ok(PySkill { inner: Arc::new(Balance::new(s)), settings: named })
            }
            other => Err(invalid_argument(py, format!("kind: \"{other}\" is not a skill (reach, step, balance)"))),
        }
    }
}

fn side(py: Python<'_>, arg: &str, v: &str, arm: bool) -> PyResult<Option<LimbName>> {
    Ok(Some(match (v, arm) {
        ("left", true) => LimbName::LeftArm,
        ("right", true) => LimbName::RightArm,
        ("left", false) => LimbName::LeftLeg,
        ("right", false) => LimbName::RightLeg,
        ("either", false) => return Ok(None),
        _ => {
            let allowed = if arm { "\"left\" or \"right\"" } else { "\"left\", \"right\" or \"either\"" };
            return Err(invalid_argument(py, format!("{arg}: \"{v}\" (expected {allowed})")));
        }
    }))
}

fn context(py: Python<'_>, h: &PyHumanoid, scene: &PyScene) -> PyResult<Context> {
    Ok(Context { humanoid: h.inner.clone(), ik: h.body_ik(py)?, scene: scene.inner.clone(), interrupt: Default::default() })
}

fn start_state(py: Python<'_>, ctx: &Context, q: &Bound<'_, PyAny>, mode: Option<&str>) -> PyResult<State> {
    let q = config(q, "q", ctx.humanoid.nq(), true)?;
    let mode = match parse_mode(py, mode)? {
        Some(m) => m,
        None => Checker::new(&ctx.humanoid, &ctx.scene)
            .mode(&q)
            .map_err(|r| invalid_argument(py, format!("q: {r}")))?,
    };
    Ok(State { q, t: 0.0, mode })
}

#[pymethods]
impl PySkill {
    /// A skill of `kind` (``"reach"``, ``"step"``, ``"balance"``) for a hand or foot, with
    /// settings overriding its defaults (see ``settings``).
    #[new]
    #[pyo3(signature = (kind, side=None, settings=None))]
    fn new(py: Python<'_>, kind: &str, side: Option<&str>, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        PySkill::make(py, kind, side, settings)
    }

    /// The reaching skill for one arm (``"left"`` or ``"right"``).
    #[staticmethod]
    fn reach(py: Python<'_>, hand: &str) -> PyResult<Self> {
        PySkill::make(py, "reach", Some(hand), None)
    }

    /// The stepping skill for one foot, or ``"either"`` (whichever is free).
    #[staticmethod]
    #[pyo3(signature = (foot="either"))]
    fn step(py: Python<'_>, foot: &str) -> PyResult<Self> {
        PySkill::make(py, "step", Some(foot), None)
    }

    /// The balance skill.
    #[staticmethod]
    fn balance(py: Python<'_>) -> PyResult<Self> {
        PySkill::make(py, "balance", None, None)
    }

    /// The skill's settings (every one, defaults included): name → value.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for &(k, v, count) in &self.settings {
            if count {
                d.set_item(k, v as u64)?;
            } else {
                d.set_item(k, v)?;
            }
        }
        Ok(d)
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// ``"mobility"`` or ``"manipulation"``.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.kind() {
            SkillKind::Mobility => "mobility",
            SkillKind::Manipulation => "manipulation",
        }
    }

    #[getter]
    fn explorative(&self) -> bool {
        self.inner.explorative()
    }

    /// The declared parameters: a list of dicts with name, unit, lower, upper.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .param_space()
            .params
            .iter()
            .map(|d| {
                let o = PyDict::new(py);
                o.set_item("name", d.name)?;
                o.set_item("unit", d.unit)?;
                o.set_item("lower", d.lower)?;
                o.set_item("upper", d.upper)?;
                Ok(o)
            })
            .collect()
    }

    /// Whether the skill can take control from configuration ``q`` (mode from ``q`` unless given).
    #[pyo3(signature = (h, scene, q, mode=None))]
    fn applicable(&self, py: Python<'_>, h: &PyHumanoid, scene: &PyScene, q: &Bound<'_, PyAny>, mode: Option<&str>) -> PyResult<bool> {
        guard(py, || {
            let ctx = context(py, h, scene)?;
            let st = start_state(py, &ctx, q, mode)?;
            Ok(self.inner.applicable(&ctx, &st))
        })
    }

    /// ``n`` parameters sampled from ``q`` towards ``goal`` (a world point, default: the
    /// scene's task target), reproducibly from ``seed``: an (n, k) array.
    #[pyo3(signature = (h, scene, q, n=None, goal=None, seed=None, mode=None))]
    #[allow(clippy::too_many_arguments)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        h: &PyHumanoid,
        scene: &PyScene,
        q: &Bound<'py, PyAny>,
        n: Option<&Bound<'py, PyAny>>,
        goal: Option<[f64; 3]>,
        seed: Option<&Bound<'py, PyAny>>,
        mode: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = n.map_or(Ok(1), |n| crate::arrays::count(n, "n", 0))?;
        let seed: u64 = match seed {
            None => 0,
            Some(s) => s.extract().ok().filter(|_| !s.is_instance_of::<pyo3::types::PyBool>()).ok_or_else(|| {
                invalid_argument(py, format!("seed: expected a whole number in [0, 2**64), got {}", s.repr().map(|r| r.to_string()).unwrap_or_default()))
            })?,
        };
        guard(py, || {
            let ctx = context(py, h, scene)?;
            let st = start_state(py, &ctx, q, mode)?;
            let target = match goal {
                Some(g) => DVec3::from_array(g),
                None => ctx.scene.task.as_ref().map(|t| t.target).ok_or_else(|| invalid_argument(py, "goal: the scene has no task; give goal=[x, y, z]"))?,
            };
            let goal = Goal::position(target, None);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let params = multiskill::skills::sample_params(self.inner.as_ref(), &ctx, &st, &goal, n, &mut rng);
            let k = params.first().map_or(0, |p| p.len());
            if params.iter().any(|p| p.len() != k) {
                return Err(invalid_argument(py, "the skill drew parameters of different lengths: use n=1"));
            }
            shaped(py, params.iter().flat_map(|p| p.iter().copied()).collect(), &[n, k])
        })
    }

    /// The motion from ``q`` for ``param``. For a reach, ``param`` is a (3,) palm position or
    /// a (4, 4) palm pose in the world frame, with ``psi`` the final orbit angle (None:
    /// automatic; given, every sample takes the interpolated angle or the motion fails there); for a step ``[dx, dy, dyaw]``; for balance ``[dz, dx, dy, yaw, pitch, roll]``.
    #[pyo3(signature = (h, scene, q, param, psi=None, mode=None))]
    #[allow(clippy::too_many_arguments)]
    fn instantiate(
        &self,
        py: Python<'_>,
        h: &PyHumanoid,
        scene: &PyScene,
        q: &Bound<'_, PyAny>,
        param: &Bound<'_, PyAny>,
        psi: Option<f64>,
        mode: Option<&str>,
    ) -> PyResult<PyMotion> {
        guard(py, || {
            let ctx = context(py, h, scene)?;
            let st = start_state(py, &ctx, q, mode)?;
            // Real numbers only: numpy's cast would drop a complex part or read a bool as 0/1.
            let (shape, flat) = crate::arrays::read(param, "param", "(the skill's parameter)")?;
            let p = self.to_param(py, &shape, &flat, psi)?;
            let motion = self.inner.instantiate(&ctx, &st, &p).map(Arc::from).map_err(|f| f.describe(&ctx.humanoid));
            Ok(PyMotion { ctx, motion, nq: st.q.len(), start: st.q, check: std::sync::OnceLock::new() })
        })
    }
}

impl PySkill {
    fn to_param(&self, py: Python<'_>, shape: &[usize], flat: &[f64], psi: Option<f64>) -> PyResult<Param> {
        let psi = psi.unwrap_or(f64::NAN);
        if flat.iter().any(|v| !v.is_finite()) {
            return Err(invalid_argument(py, "param: values must be finite"));
        }
        if self.inner.kind() == SkillKind::Manipulation {
            let psi = Some(psi).filter(|p| !p.is_nan());
            let (target, orientation) = match shape {
                [3] => (DVec3::new(flat[0], flat[1], flat[2]), None),
                [4, 4] => {
                    let m = [
                        [flat[0], flat[1], flat[2], flat[3]],
                        [flat[4], flat[5], flat[6], flat[7]],
                        [flat[8], flat[9], flat[10], flat[11]],
                        [flat[12], flat[13], flat[14], flat[15]],
                    ];
                    let pose = pose_from_rows(&m).ok_or_else(|| invalid_argument(py, "param: not a rigid transform"))?;
                    (pose.translation, Some(pose.rotation))
                }
                _ => return Err(invalid_argument(py, format!("param: {} takes a (3,) position or a (4, 4) pose", self.inner.name()))),
            };
            return self.inner.target_param(target, orientation, psi).map_err(|f| invalid_argument(py, format!("param: {f}")));
        }
        let k = self.inner.param_space().params.len();
        if shape != [k] {
            return Err(invalid_argument(py, format!("param: {} takes {k} values ({})", self.inner.name(), self.inner.param_space().names())));
        }
        Ok(Param::new(&flat))
    }
}

/// A motion produced by a skill, on s in [0, 1]; or, if the skill refused, the reason.
#[pyclass(name = "Motion", module = "multiskill._native", frozen)]
pub struct PyMotion {
    ctx: Context,
    motion: Result<Arc<dyn Motion>, String>,
    start: Vec<f64>,
    nq: usize,
    check: std::sync::OnceLock<Result<usize, (String, String, f64)>>,
}

impl PyMotion {
    fn motion(&self, py: Python<'_>) -> PyResult<&Arc<dyn Motion>> {
        self.motion.as_ref().map_err(|m| invalid_argument(py, format!("this motion was not produced: {m}")))
    }
    fn checked(&self) -> &Result<usize, (String, String, f64)> {
        self.check.get_or_init(|| match &self.motion {
            Err(m) => Err((m.clone(), "not_produced".into(), 0.0)),
            Ok(m) => {
                let mut checker = Checker::new(&self.ctx.humanoid, &self.ctx.scene);
                match validate_motion(m.as_ref(), &mut checker, &Resolution::default()) {
                    Ok(c) => Ok(c.samples),
                    Err(f) => {
                        let kind = match &f {
                            multiskill::skills::validate::MotionFailure::Invalid { reason, .. } => reason.kind().to_string(),
                            multiskill::skills::validate::MotionFailure::Skill { .. } => "ik".to_string(),
                            multiskill::skills::validate::MotionFailure::Discontinuous { .. } => "discontinuous".to_string(),
                            multiskill::skills::validate::MotionFailure::Interrupted { .. } => "interrupted".to_string(),
                        };
                        Err((f.describe(&self.ctx.humanoid), kind, f.s()))
                    }
                }
            }
        })
    }
}

#[pymethods]
impl PyMotion {
    /// True when the skill produced the motion (``reason`` says why not otherwise).
    #[getter]
    fn produced(&self) -> bool {
        self.motion.is_ok()
    }

    /// True when the motion was produced and every sample is valid (1 cm / 1° resolution).
    #[getter]
    fn valid(&self, py: Python<'_>) -> bool {
        py.detach(|| self.checked().is_ok())
    }

    /// Why the motion is not valid (None when valid).
    #[getter]
    fn reason(&self, py: Python<'_>) -> Option<String> {
        py.detach(|| self.checked().as_ref().err().map(|e| e.0.clone()))
    }

    /// A short code for ``reason`` (None when valid).
    #[getter]
    fn kind(&self, py: Python<'_>) -> Option<String> {
        py.detach(|| self.checked().as_ref().err().map(|e| e.1.clone()))
    }

    /// The phase s of the first invalid sample (None when valid).
    #[getter]
    fn failure_s(&self, py: Python<'_>) -> Option<f64> {
        py.detach(|| self.checked().as_ref().err().map(|e| e.2))
    }

    /// Number of samples validation checked (None when invalid).
    #[getter]
    fn samples_checked(&self, py: Python<'_>) -> Option<usize> {
        py.detach(|| self.checked().as_ref().ok().copied())
    }

    #[getter]
    fn skill(&self, py: Python<'_>) -> PyResult<String> {
        Ok(self.motion(py)?.skill().to_string())
    }
    #[getter]
    fn duration(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.motion(py)?.duration())
    }
    #[getter]
    fn length(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.motion(py)?.length())
    }
    #[getter]
    fn start_mode(&self, py: Python<'_>) -> PyResult<String> {
        Ok(self.motion(py)?.start_mode().to_string())
    }
    #[getter]
    fn end_mode(&self, py: Python<'_>) -> PyResult<String> {
        Ok(self.motion(py)?.end_mode().to_string())
    }
    #[getter]
    fn param<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(vec1(py, self.motion(py)?.param().as_slice().to_vec()).into_any())
    }
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec1(py, self.start.clone()).into_any()
    }

    /// The configuration at phase ``s`` in [0, 1].
    fn eval<'py>(&self, py: Python<'py>, s: f64) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            if !(0.0..=1.0).contains(&s) {
                return Err(invalid_argument(py, format!("s: {s} is outside [0, 1]")));
            }
            let m = self.motion(py)?;
            let mut q = vec![0.0; self.nq];
            m.eval(s, &mut q).map_err(|f| invalid_argument(py, format!("s = {s}: {}", f.describe(&self.ctx.humanoid))))?;
            Ok(vec1(py, q).into_any())
        })
    }

    /// ``n`` configurations uniform in s (s = 0 and s = 1 included): an (n, nq) array.
    fn sample<'py>(&self, py: Python<'py>, n: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = crate::arrays::count(n, "n", 2)?; // at least the two ends
        guard(py, || {
            let m = self.motion(py)?.clone();
            let nq = self.nq;
            let h = &self.ctx.humanoid;
            let out = py.detach(|| multiskill::skills::sample_motion(m.as_ref(), n).map_err(|(s, f)| format!("s = {s}: {}", f.describe(h))));
            shaped(py, out.map_err(|m| invalid_argument(py, m))?, &[n, nq])
        })
    }

    fn __repr__(&self) -> String {
        match &self.motion {
            Ok(m) => format!("<Motion {} duration={:.3}s {}→{}>", m.skill(), m.duration(), m.start_mode(), m.end_mode()),
            Err(r) => format!("<Motion not produced: {r}>"),
        }
    }
}
