//! Scene files: good ones load into query-ready obstacles, bad ones give errors that name
//! the file, the field and the problem.

mod common;

use std::path::{Path, PathBuf};

use multiskill::math::DVec3;
use multiskill::scene::{Geometry, Hand, ModelRef, Obstacle, Scene};
use multiskill::Error;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// Parses `text` as if it were `tests/data/scene.toml` (so relative files resolve there).
fn parse(text: &str) -> multiskill::Result<Scene> {
    Scene::parse(text, data("scene.toml"))
}

/// The (field, message) of a parse error, and its full text, or a panic with what came back.
fn parse_err(text: &str) -> (String, String, String) {
    match parse(text) {
        Err(e @ Error::Parse { .. }) => {
            let full = e.to_string();
            let Error::Parse { field, message, .. } = e else { unreachable!() };
            (field, message, full)
        }
        Err(e) => panic!("expected a parse error, got {e:?}"),
        Ok(s) => panic!("expected a parse error, got a scene: {s:?}"),
    }
}

const ONE_BOX: &str = r#"
[[obstacle]]
name = "table"
shape = "box"
size = [0.8, 1.2, 0.04]
position = [0.75, 0.0, 0.73]
"#;

#[test]
fn empty_scene_has_a_floor_only() {
    let s = Scene::empty();
    assert!(s.floor && s.obstacles.is_empty() && s.humanoid.is_none() && s.task.is_none());
    let s = parse("").unwrap();
    assert!(s.floor && s.obstacles.is_empty());
    let s = parse("[floor]\nenabled = false\n").unwrap();
    assert!(!s.floor);
}

#[test]
fn all_shapes_load_with_poses_and_bounds() {
    let text = r#"
name = "every shape"
[humanoid]
model = "hoap3"
position = [0.5, -0.25]
yaw_deg = 90

[[obstacle]]
name = "table"
shape = "box"
size = [0.8, 1.2, 0.04]
position = [0.75, 0.0, 0.73]
rpy_deg = [0.0, 0.0, 90.0]

[[obstacle]]
name = "ball"
shape = "sphere"
radius = 0.1
position = [1, 2, 3]

[[obstacle]]
name = "pole"
shape = "cylinder"
radius = 0.05
length = 2.0
position = [0.0, 1.0, 1.0]

[[obstacle]]
name = "pipe"
shape = "capsule"
radius = 0.05
length = 1.0
position = [0.0, -1.0, 1.0]
rpy_deg = [90, 0, 0]

[[obstacle]]
name = "cube"
shape = "mesh"
file = "cube.stl"
scale = 2.0
position = [2.0, 0.0, 0.5]

[[obstacle]]
name = "tetra"
shape = "mesh"
file = "tetra.obj"
scale = [1, 1, 2]
position = [3.0, 0.0, 0.0]

[[obstacle]]
name = "wedge"
shape = "mesh"
vertices = [[0,0,0],[1,0,0],[0,1,0],[0,0,1],[0.1,0.1,0.1]]
position = [0, 0, 0]

[task]
hand = "left"
target = [0.7, -0.15, 0.9]
orientation_rpy_deg = [0, 90, 0]
"#;
    let s = parse(text).unwrap();
    assert_eq!(s.name.as_deref(), Some("every shape"));
    let p = s.humanoid.as_ref().unwrap();
    assert_eq!(p.model, ModelRef::Builtin("hoap3".into()));
    assert!((p.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert_eq!(s.obstacles.len(), 7);

    // The table turned by 90° about z: its AABB swaps x and y extents.
    let t = s.obstacle("table").unwrap();
    let ext = t.aabb.maxs - t.aabb.mins;
    assert!((ext - DVec3::new(1.2, 0.8, 0.04)).abs().max_element() < 1e-9, "{ext:?}");

    // The cylinder's axis is the local z: 2 m tall in the world.
    let pole = s.obstacle("pole").unwrap();
    let ext = pole.aabb.maxs - pole.aabb.mins;
    assert!((ext - DVec3::new(0.1, 0.1, 2.0)).abs().max_element() < 1e-9, "{ext:?}");

    // The capsule rolled by 90° about x: its axis is along y, 1 m + two caps.
    let pipe = s.obstacle("pipe").unwrap();
    let ext = pipe.aabb.maxs - pipe.aabb.mins;
    assert!((ext - DVec3::new(0.1, 1.1, 0.1)).abs().max_element() < 1e-9, "{ext:?}");

    // The STL cube (0.2 m) scaled by 2.
    let cube = s.obstacle("cube").unwrap();
    let ext = cube.aabb.maxs - cube.aabb.mins;
    assert!((ext - DVec3::splat(0.4)).abs().max_element() < 1e-6, "{ext:?}");
    match &cube.geometry {
        Geometry::ConvexHull { file: Some(f), points, .. } => {
            assert!(f.ends_with("cube.stl"));
            assert_eq!(points.len(), 8, "hull of a cube: its 8 corners");
        }
        g => panic!("{g:?}"),
    }
    let tetra = s.obstacle("tetra").unwrap();
    let ext = tetra.aabb.maxs - tetra.aabb.mins;
    assert!((ext - DVec3::new(0.2, 0.2, 0.4)).abs().max_element() < 1e-6, "{ext:?}");
    // An interior vertex is not part of the hull.
    match &s.obstacle("wedge").unwrap().geometry {
        Geometry::ConvexHull { points, .. } => assert_eq!(points.len(), 4),
        g => panic!("{g:?}"),
    }

    let ball = s.obstacle("ball").unwrap();
    assert!((ball.bound_center - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-12);
    assert!((ball.bound_radius - 0.1).abs() < 1e-12);

    let task = s.task.as_ref().unwrap();
    assert_eq!(task.hand, Hand::Left);
    assert_eq!(task.tolerance, multiskill::scene::DEFAULT_TOLERANCE);
    assert!(task.orientation.is_some());

    // Every obstacle can be drawn.
    for o in &s.obstacles {
        let (v, f) = o.to_trimesh(12);
        assert!(v.len() >= 4 && f.len() >= 4, "{}", o.name);
    }
}

#[test]
fn model_references() {
    let s = parse("[humanoid]\nmodel = \"romeo\"\n").unwrap();
    assert_eq!(s.humanoid.unwrap().model, ModelRef::Named("romeo".into()));
    let s = parse("[humanoid]\nmodel = { urdf = \"cube.stl\", limbs = \"tetra.obj\" }\n").unwrap();
    match s.humanoid.unwrap().model {
        ModelRef::Files { urdf, limbs } => {
            assert_eq!(urdf, data("cube.stl"));
            assert_eq!(limbs, data("tetra.obj"));
        }
        m => panic!("{m:?}"),
    }
    // A named model the core cannot resolve is an argument error, not a panic.
    let err = ModelRef::Named("romeo".into()).load().unwrap_err();
    assert!(err.to_string().contains("romeo"), "{err}");
}

#[test]
fn obstacles_from_code() {
    let mut s = Scene::empty();
    let o = Obstacle::new("crate", Geometry::Box { size: DVec3::splat(0.5) }, multiskill::math::Pose::from_translation(DVec3::X)).unwrap();
    s.add_obstacle(o.clone()).unwrap();
    let e = s.add_obstacle(o).unwrap_err();
    assert!(e.to_string().contains("duplicate obstacle name \"crate\""), "{e}");
    let e = Obstacle::new("bad", Geometry::Sphere { radius: -1.0 }, multiskill::math::Pose::IDENTITY).unwrap_err();
    assert!(matches!(e, Error::InvalidArgument(_)));
    assert!(e.to_string().contains("radius"), "{e}");
}

#[test]
fn examples_load() {
    let mut n = 0;
    for entry in std::fs::read_dir(examples()).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let s = Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(s.humanoid.is_some() && s.task.is_some(), "{}", p.display());
            // The humanoid's standing placement is valid in its scene.
            let placement = s.humanoid.as_ref().unwrap();
            // Robots named by the scene (e.g. "romeo") come from their PyPI packages.
            let h = match &placement.model {
                ModelRef::Named(name) => match common::robot(name) {
                    Some(h) => h,
                    None => continue,
                },
                m => m.load().unwrap(),
            };
            let q = placement.standing(&h);
            let mut c = multiskill::validity::Checker::new(&h, &s);
            assert_eq!(c.check(&q), Ok(()), "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 2, "examples/*.toml: found {n}");
}

#[test]
fn load_reports_missing_file() {
    let e = Scene::load(data("no_such_scene.toml")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("no_such_scene.toml"), "{e}");
}

/// Each bad file: (text, expected field, a fragment of the expected message).
#[test]
fn bad_scenes_name_the_field() {
    let cases: &[(&str, &str, &str)] = &[
        // 1. unknown top-level key
        ("naem = \"x\"\n", "naem", "unknown field `naem`"),
        // 2. unknown key inside an obstacle (second one)
        (&format!("{ONE_BOX}[[obstacle]]\nshape = \"sphere\"\nradius = 0.1\nposition = [0,0,0]\nsise = 3\n"), "obstacle[1].sise", "unknown field `sise`"),
        // 3. missing required field
        ("[[obstacle]]\nname = \"a\"\nsize = [1, 1, 1]\nposition = [0, 0, 0]\n", "obstacle[0]", "missing field `shape`"),
        // 4. a shape's required field missing
        ("[[obstacle]]\nshape = \"box\"\nposition = [0, 0, 0]\n", "obstacle[0].size", "required for shape \"box\""),
        // 5. a field another shape uses
        ("[[obstacle]]\nshape = \"sphere\"\nradius = 0.2\nsize = [1, 1, 1]\nposition = [0, 0, 0]\n", "obstacle[0].size", "not allowed for shape \"sphere\""),
        // 6. a negative size
        ("[[obstacle]]\nshape = \"capsule\"\nradius = -0.1\nlength = 1\nposition = [0, 0, 0]\n", "obstacle[0].radius", "must be a finite number > 0"),
        // 7. duplicate names
        (&format!("{ONE_BOX}{ONE_BOX}"), "obstacle[1].name", "duplicate obstacle name \"table\""),
        // 8. bad hand
        ("[task]\nhand = \"both\"\ntarget = [1, 0, 1]\n", "task.hand", "expected \"left\", \"right\" or \"either\""),
        // 9. mesh file missing
        ("[[obstacle]]\nshape = \"mesh\"\nfile = \"nope.stl\"\nposition = [0, 0, 0]\n", "obstacle[0].file", "no such file"),
        // 10. flat mesh: no hull
        ("[[obstacle]]\nshape = \"mesh\"\nfile = \"flat.stl\"\nposition = [0, 0, 0]\n", "obstacle[0].file", "convex hull"),
        // 11. flat vertices
        ("[[obstacle]]\nshape = \"mesh\"\nvertices = [[0,0,0],[1,0,0],[0,1,0],[1,1,0]]\nposition = [0, 0, 0]\n", "obstacle[0].vertices", "convex hull"),
        // 12. wrong type
        ("[[obstacle]]\nshape = \"box\"\nsize = \"big\"\nposition = [0, 0, 0]\n", "obstacle[0].size", "invalid type: string \"big\""),
        // 13. wrong array length
        ("[[obstacle]]\nshape = \"sphere\"\nradius = 1\nposition = [0, 0]\n", "obstacle[0].position", "invalid length 2"),
        // 14. an element of the wrong type
        ("[[obstacle]]\nshape = \"box\"\nsize = [1, 1, \"a\"]\nposition = [0, 0, 0]\n", "obstacle[0].size[2]", "invalid type: string \"a\""),
        // 15. unknown shape
        ("[[obstacle]]\nshape = \"cone\"\nposition = [0, 0, 0]\n", "obstacle[0].shape", "unknown shape \"cone\""),
        // 16. zero tolerance
        ("[task]\nhand = \"right\"\ntarget = [1, 0, 1]\ntolerance = 0.0\n", "task.tolerance", "must be a finite number > 0"),
        // 17. a model that is neither a name nor a table
        ("[humanoid]\nmodel = 3\n", "humanoid.model", "must be a model name"),
        // 18. a model table without its limb map
        ("[humanoid]\nmodel = { urdf = \"cube.stl\" }\n", "humanoid.model", "missing `limbs`"),
        // 19. a model file that does not exist
        ("[humanoid]\nmodel = { urdf = \"robot.urdf\", limbs = \"cube.stl\" }\n", "humanoid.model.urdf", "no such file"),
        // 20. infinite size
        ("[[obstacle]]\nshape = \"box\"\nsize = [1, inf, 1]\nposition = [0, 0, 0]\n", "obstacle[0].size", "finite"),
        // 21. both file and vertices
        ("[[obstacle]]\nshape = \"mesh\"\nfile = \"cube.stl\"\nvertices = [[0,0,0]]\nposition = [0, 0, 0]\n", "obstacle[0].vertices", "not both"),
        // 22. floor flag of the wrong type
        ("[floor]\nenabled = \"yes\"\n", "floor.enabled", "invalid type: string \"yes\""),
        // 23. a mesh file that is not a mesh
        ("[[obstacle]]\nshape = \"mesh\"\nfile = \"not_a_mesh.stl\"\nposition = [0, 0, 0]\n", "obstacle[0].file", "not_a_mesh.stl"),
        // 24. bad scale
        ("[[obstacle]]\nshape = \"mesh\"\nfile = \"cube.stl\"\nscale = [1, 0, 1]\nposition = [0, 0, 0]\n", "obstacle[0].scale", "> 0"),
        // 25. missing target
        ("[task]\nhand = \"right\"\n", "task.target", "missing (a reaching task needs a target"),
        // 26. unknown key in the humanoid table
        ("[humanoid]\nmodel = \"human\"\nheading = 3\n", "humanoid.heading", "unknown field `heading`"),
        // 27. non-finite position
        ("[humanoid]\nmodel = \"human\"\nposition = [nan, 0]\n", "humanoid.position", "finite"),
        // 28. an empty name
        ("[[obstacle]]\nname = \"\"\nshape = \"sphere\"\nradius = 1\nposition = [0, 0, 0]\n", "obstacle[0].name", "empty"),
    ];
    for (text, field, fragment) in cases {
        let (f, m, full) = parse_err(text);
        assert_eq!(&f, field, "for:\n{text}\ngot: {full}");
        assert!(m.contains(fragment), "for:\n{text}\nexpected \"{fragment}\" in: {full}");
        assert!(full.contains("scene.toml"), "the message names the file: {full}");
    }
    assert!(cases.len() >= 10);
}

#[test]
fn toml_syntax_error_names_the_line() {
    let (f, m, full) = parse_err("name = \"x\"\n[[obstacle]\n");
    assert!(f.contains("line 2") || m.contains("line 2"), "{full}");
}

#[test]
fn type_errors_give_the_line() {
    let (_, m, _) = parse_err("\n\n[task]\nhand = 3\ntarget = [0,0,0]\n");
    assert!(m.contains("line 4"), "{m}");
}
