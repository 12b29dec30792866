//! The post-pass of a solution (beyond the paper's Algorithm 1, which returns the tree's
//! path as it is): the reach part shortcut and certified, consecutive motions of a mobility
//! skill merged into one, and the reach started while the last mobility motion runs.

use std::sync::Arc;

use super::concurrent::ConcurrentMotion;
use crate::planner::{PlannerSettings, StopCondition};
use crate::skills::{validate_motion_until, Context, Motion, MotionFailure, Resolution, Skill, SkillKind, State};
use crate::validity::Checker;

/// The stop condition said stop before a check could answer.
struct OutOfTime;

/// Whether a motion is valid at `res`, unless the stop condition cuts the check short.
fn valid(m: &dyn Motion, checker: &mut Checker, res: &Resolution, stop: &StopCondition) -> Result<bool, OutOfTime> {
    match validate_motion_until(m, checker, res, &[], &|| stop.interrupted()) {
        Ok(_) => Ok(true),
        Err(MotionFailure::Interrupted { .. }) => Err(OutOfTime),
        Err(_) => Ok(false),
    }
}

/// The reach part the post-pass hands on: its motions, and whether each was checked at the
/// final resolution (else the certification checks them).
pub(super) struct ManipulationPart {
    pub motions: Vec<Arc<dyn Motion>>,
    pub checked_fine: bool,
}

/// The reach part of a plan, ready to return: shortcut (when `settings.shortcut`) and every
/// motion validated at the final resolution (`settings.final_resolution`), or `None` when a
/// motion of the path fails that check (the search then goes on).
///
/// Greedy shortcutting: from each waypoint, the farthest later waypoint that one valid reach
/// motion gets to replaces the motions between. A candidate is screened at the search
/// resolution (`settings.reach_resolution`) before its final check (most fail, and fail sooner there); a motion of the
/// path that is kept unchanged is not re-made. Each returned motion is checked at the final
/// resolution exactly once. `path` is one from [`super::ManipulationTrees::grow`]: when it has more than
/// one motion, grow has found the direct reach from its start to its end not valid, so that
/// shortcut (the same motion, made the same way) is not tried again.
///
/// The stop condition bounds it: when it says stop, the path comes back as it was,
/// unshortened and not yet checked at the final resolution (`checked_fine` false), for the
/// certification to check or to give up on.
pub(super) fn shortcut_manipulation(
    ctx: &Context,
    skill: &dyn Skill,
    checker: &mut Checker,
    settings: &PlannerSettings,
    stop: &StopCondition,
    path: Vec<Arc<dyn Motion>>,
) -> Option<ManipulationPart> {
    match shortcut(ctx, skill, checker, settings, stop, &path) {
        Ok(Some(motions)) => Some(ManipulationPart { motions, checked_fine: true }),
        Ok(None) => None,
        Err(OutOfTime) => Some(ManipulationPart { motions: path, checked_fine: false }),
    }
}

/// [`shortcut_manipulation`]'s work: the checked reach part, `None` when a motion of the path
/// fails its check, or out of time.
fn shortcut(
    ctx: &Context,
    skill: &dyn Skill,
    checker: &mut Checker,
    settings: &PlannerSettings,
    stop: &StopCondition,
    path: &[Arc<dyn Motion>],
) -> Result<Option<Vec<Arc<dyn Motion>>>, OutOfTime> {
    let fine = &settings.final_resolution;
    if !settings.shortcut || path.len() < 2 {
        for m in path {
            if !valid(m.as_ref(), checker, fine, stop)? {
                return Ok(None);
            }
        }
        return Ok(Some(path.to_vec()));
    }
    let mode = path[0].start_mode();
    let mut out: Vec<Arc<dyn Motion>> = Vec::new();
    let mut q = path[0].start().to_vec();
    let mut end = vec![0.0; q.len()];
    let mut i = 0;
    while i < path.len() {
        let mut advanced = false;
        for j in (i + 1..path.len()).rev() {
            if i == 0 && j == path.len() - 1 {
                continue; // the direct reach: known not valid
            }
            if stop.interrupted() {
                return Err(OutOfTime);
            }
            let st = State { q: q.clone(), t: 0.0, mode };
            let Ok(m) = skill.instantiate(ctx, &st, path[j].param()) else { continue };
            if m.eval(1.0, &mut end).is_err() || !valid(m.as_ref(), checker, &settings.reach_resolution, stop)? || !valid(m.as_ref(), checker, fine, stop)? {
                continue;
            }
            out.push(Arc::from(m));
            std::mem::swap(&mut q, &mut end);
            i = j + 1;
            advanced = true;
            break;
        }
        if !advanced {
            // Keep the path's motion: itself when it starts where we are, else re-made.
            let m: Arc<dyn Motion> = if path[i].start() == q.as_slice() {
                path[i].clone()
            } else {
                let st = State { q: q.clone(), t: 0.0, mode };
                let Ok(m) = skill.instantiate(ctx, &st, path[i].param()) else { return Ok(None) };
                if !valid(m.as_ref(), checker, &settings.reach_resolution, stop)? {
                    return Ok(None);
                }
                Arc::from(m)
            };
            if !valid(m.as_ref(), checker, fine, stop)? || m.eval(1.0, &mut end).is_err() {
                return Ok(None);
            }
            std::mem::swap(&mut q, &mut end);
            out.push(m);
            i += 1;
        }
    }
    Ok(Some(out))
}

/// Two consecutive motions of one mobility skill become one when the skill can give the
/// parameter between their ends, the merged motion ends exactly where the second did (same
/// configuration and mode) and it is valid at the final resolution. The greedy search often
/// bends first and shifts the weight next; one motion does both. `chain_skills[i]` is the
/// skill (index into `skills`) of `chain[i]`; a merged motion is tied to no tree state
/// (`chain_nodes` gets `None`). Merging stops where the stop condition says so (what is
/// merged by then was checked).
#[allow(clippy::too_many_arguments)]
pub(super) fn merge_repeats(
    ctx: &Context,
    skills: &[Arc<dyn Skill>],
    checker: &mut Checker,
    settings: &PlannerSettings,
    stop: &StopCondition,
    chain: &mut Vec<Arc<dyn Motion>>,
    chain_nodes: &mut Vec<Option<usize>>,
    chain_skills: &mut Vec<usize>,
) {
    let mut i = 0;
    while i + 1 < chain.len() && !stop.interrupted() {
        let skill = &skills[chain_skills[i]];
        let merged = (chain_skills[i] == chain_skills[i + 1] && skill.kind() == SkillKind::Mobility)
            .then(|| merged_motion(ctx, skill.as_ref(), checker, settings, stop, &chain[i], &chain[i + 1]))
            .flatten();
        match merged {
            Some(m) => {
                chain[i] = m;
                chain.remove(i + 1);
                chain_nodes[i] = None;
                chain_nodes.remove(i + 1);
                chain_skills.remove(i + 1);
            }
            None => i += 1,
        }
    }
}

/// The one motion of `skill` that does what `a` then `b` do, if valid at the final resolution.
fn merged_motion(
    ctx: &Context,
    skill: &dyn Skill,
    checker: &mut Checker,
    settings: &PlannerSettings,
    stop: &StopCondition,
    a: &Arc<dyn Motion>,
    b: &Arc<dyn Motion>,
) -> Option<Arc<dyn Motion>> {
    let from = State { q: a.start().to_vec(), t: 0.0, mode: a.start_mode() };
    let mut end_b = vec![0.0; from.q.len()];
    b.eval(1.0, &mut end_b).ok()?;
    let p = skill.param_between(ctx, &from, &end_b)?;
    let m = skill.instantiate(ctx, &from, &p).ok()?;
    let mut end = vec![0.0; end_b.len()];
    m.eval(1.0, &mut end).ok()?;
    let same = m.end_mode() == b.end_mode() && end.iter().zip(&end_b).all(|(x, y)| (x - y).abs() <= 1e-9);
    (same && matches!(valid(m.as_ref(), checker, &settings.final_resolution, stop), Ok(true))).then(|| Arc::<dyn Motion>::from(m))
}

/// Beyond the paper (§3.2 names it as the extension): the first reach motion starts at phase
/// `from` of the last mobility motion, when the composite is shorter and valid. Returns
/// whether the two were joined (the last mobility motion is then part of a composite, tied to
/// no tree state). Not tried, or given up, when the stop condition says stop.
pub(super) fn join_concurrent(
    checker: &mut Checker,
    settings: &PlannerSettings,
    stop: &StopCondition,
    from: f64,
    chain: &mut Vec<Arc<dyn Motion>>,
    reach: &mut Vec<Arc<dyn Motion>>,
) -> bool {
    let (Some(last), Some(first_reach)) = (chain.last(), reach.first()) else { return false };
    let joined = ConcurrentMotion::new(last.clone(), first_reach.clone(), from)
        .filter(|c| c.saving() > 0.0 && matches!(valid(c, checker, &settings.resolution, stop), Ok(true)));
    match joined {
        Some(c) => {
            chain.pop();
            reach.remove(0);
            chain.push(Arc::new(c));
            true
        }
        None => false,
    }
}
