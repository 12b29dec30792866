//! The limb map file (`*.limbs.toml`, format `multiskill.limbs/1`, documented in
//! `docs/limb-map.md`): raw records as read, before names are resolved against the URDF.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::math::{MAX_ANGLE_RAD, MAX_LENGTH_M};

pub const LIMB_MAP_FORMAT: &str = "multiskill.limbs/1";

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbMapFile {
    pub format: String,
    #[serde(default)]
    pub model: Option<String>,
    /// Optional one-line description, shown to users.
    #[serde(default)]
    pub description: Option<String>,
    /// Optional: the floating-base link; if given it must be the URDF's root link.
    #[serde(default)]
    pub root: Option<String>,
    pub limbs: LimbsTable,
    #[serde(default)]
    pub standing: StandingTable,
    #[serde(default)]
    pub collision: CollisionTable,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbsTable {
    pub left_arm: LimbEntry,
    pub right_arm: LimbEntry,
    pub left_leg: LimbEntry,
    pub right_leg: LimbEntry,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbEntry {
    pub joints: Vec<String>,
    pub ik: String,
    pub base: String,
    pub end: String,
    #[serde(default)]
    pub end_offset_xyz: Option<[f64; 3]>,
    #[serde(default)]
    pub end_offset_rpy: Option<[f64; 3]>,
    #[serde(default)]
    pub ball: Vec<BallEntry>,
    #[serde(default)]
    pub sole_size: Option<[f64; 2]>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallEntry {
    pub name: String,
    pub joints: [String; 3],
    pub twist_axis: [f64; 3],
    pub swing_x_axis: [f64; 3],
    pub swing_deg: [f64; 4],
    pub twist_deg: [f64; 2],
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StandingTable {
    #[serde(default)]
    pub joints: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionTable {
    #[serde(default)]
    pub capsule: Vec<CapsuleEntry>,
    #[serde(default)]
    pub allow: Vec<[String; 2]>,
    #[serde(default)]
    pub check: Vec<[String; 2]>,
    #[serde(default)]
    pub ignore: Vec<String>,
    #[serde(default)]
    pub merge: Vec<MergeEntry>,
}

/// `[[collision.merge]]`: links whose geometry joins the `into` link's in one convex hull,
/// placed as at the standing configuration (for joints the planner never moves: fingers).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MergeEntry {
    pub into: String,
    pub links: Vec<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapsuleEntry {
    pub link: String,
    pub from: [f64; 3],
    pub to: [f64; 3],
    pub radius: f64,
}

/// Parses limb-map text; `path` names the file in errors.
pub fn parse_limb_map(text: &str, path: &Path) -> Result<LimbMapFile> {
    let file: LimbMapFile = toml::from_str(text).map_err(|e| toml_error(text, path, &e))?;
    if file.format != LIMB_MAP_FORMAT {
        return Err(Error::parse(path, "format", format!("is \"{}\", expected \"{LIMB_MAP_FORMAT}\"", file.format)));
    }
    check_ranges(&file, path)?;
    Ok(file)
}

/// Every number of the map within its range (`MAX_LENGTH_M`, `MAX_ANGLE_RAD`), before any
/// loop uses it: an end offset of 1e20 m made the leg IK run forever, a sole of 1e308 m
/// overflowed the support polygon. Signs and finer checks are the assembler's.
fn check_ranges(file: &LimbMapFile, path: &Path) -> Result<()> {
    let check = |field: String, values: &[f64], max: f64, unit: &str| -> Result<()> {
        match values.iter().find(|v| !(v.abs() <= max)) {
            None => Ok(()),
            Some(v) => Err(Error::parse(path, field, format!("{v} is out of range: each value must be finite and within ±{max:e} {unit}"))),
        }
    };
    let l = &file.limbs;
    for (name, e) in [("left_arm", &l.left_arm), ("right_arm", &l.right_arm), ("left_leg", &l.left_leg), ("right_leg", &l.right_leg)] {
        let f = format!("limbs.{name}");
        check(format!("{f}.end_offset_xyz"), &e.end_offset_xyz.unwrap_or_default(), MAX_LENGTH_M, "m")?;
        check(format!("{f}.end_offset_rpy"), &e.end_offset_rpy.unwrap_or_default(), MAX_ANGLE_RAD, "rad")?;
        check(format!("{f}.sole_size"), &e.sole_size.unwrap_or_default(), MAX_LENGTH_M, "m")?;
    }
    for (k, c) in file.collision.capsule.iter().enumerate() {
        let f = format!("collision.capsule[{k}]");
        check(format!("{f}.from"), &c.from, MAX_LENGTH_M, "m")?;
        check(format!("{f}.to"), &c.to, MAX_LENGTH_M, "m")?;
        check(format!("{f}.radius"), &[c.radius], MAX_LENGTH_M, "m")?;
    }
    for (joint, v) in &file.standing.joints {
        check(format!("standing.joints.{joint}"), &[*v], MAX_ANGLE_RAD.max(MAX_LENGTH_M), "rad or m")?;
    }
    Ok(())
}

pub fn read_limb_map(path: &Path) -> Result<LimbMapFile> {
    let text = crate::error::read_text(path)?;
    parse_limb_map(&text, path)
}

/// A TOML/serde error as a `Parse` error: the field named by the offending key where the
/// span allows, and the line number.
pub(crate) fn toml_error(text: &str, path: &Path, e: &toml::de::Error) -> Error {
    let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
    let key = e
        .span()
        .and_then(|s| text.get(s.clone()))
        .map(|k| k.lines().next().unwrap_or("").trim().to_string())
        .filter(|k| !k.is_empty() && k.len() < 60);
    let field = match (line, key) {
        (Some(l), Some(k)) => format!("line {l} (`{k}`)"),
        (Some(l), None) => format!("line {l}"),
        _ => "toml".to_string(),
    };
    Error::parse(path, field, e.message().trim().to_string())
}
