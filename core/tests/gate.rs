//! The validation gate: `Scene::validate` checks every rule setup depends on, in the rule
//! tables `scene::compat::RULES` and `scene::magnitude::RULES`; type and value errors are
//! collected together; text-level problems (NaN literals, repeated keys) carry the pointer
//! of their field; a scene that validates sets up.

use mlemp_core::grid::MacGrid;
use mlemp_core::scene::{
    Boundary, G2pScheme, P2gScheme, PressureSplit, Solid, TransferScheme, ViscousScheme, compat,
    magnitude,
};
use mlemp_core::{Scene, SceneError, SetupError, Simulation};

/// The pointers of a scene text's errors, sorted (empty when it is accepted).
fn pointers(text: &str) -> Vec<String> {
    let mut p: Vec<String> = Scene::from_json(text)
        .err()
        .unwrap_or_default()
        .into_iter()
        .map(|e| e.pointer)
        .collect();
    p.sort();
    p
}

fn rule(id: &str) -> &'static compat::Rule {
    compat::RULES
        .iter()
        .chain(magnitude::RULES)
        .find(|r| r.id == id)
        .unwrap_or_else(|| panic!("no rule {id}"))
}

/// The scene of the issue: a type error and three value errors in four sections.
pub const FOUR_MISTAKES: &str = r#"{
    "fluid": {"viscosity": -0.01},
    "grid": {"nx": 0},
    "particles": {"per_cell": -3},
    "boundaries": {"left": {"type": "periodic"}, "right": {"type": "wall"}}
}"#;

#[test]
fn the_four_mistake_scene_reports_exactly_its_four_pointers() {
    assert_eq!(
        pointers(FOUR_MISTAKES),
        [
            "/boundaries/left/type",
            "/fluid/viscosity",
            "/grid/nx",
            "/particles/per_cell"
        ]
    );
    let errs = Scene::from_json(FOUR_MISTAKES).unwrap_err();
    let per_cell = errs.iter().find(|e| e.pointer == "/particles/per_cell");
    assert_eq!(
        per_cell.map(|e| e.value.clone()),
        Some(serde_json::json!(-3))
    );
}

/// The scene refused by `rule` and by setup without validation: the same pointer and message.
fn refused_by_table_and_grid(text: &str, id: &str) {
    let r = rule(id);
    let errs = Scene::from_json(text).unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:#?}");
    assert_eq!(
        (errs[0].pointer.as_str(), errs[0].message.as_str()),
        (r.pointer, r.message)
    );
    // the grid (setup) refuses an unvalidated scene with the same row
    let scene = Scene::parse_value(&serde_json::from_str(text).unwrap()).unwrap();
    let e = MacGrid::from_scene(&scene).unwrap_err();
    assert_eq!(
        (e.pointer.as_str(), e.message.as_str()),
        (r.pointer, r.message)
    );
    assert!(matches!(
        Simulation::new(&scene),
        Err(SetupError::Invalid(_))
    ));
}

#[test]
fn mps_with_a_solid_is_refused_with_the_table_pointer() {
    let text = r#"{"schemes": {"viscous": "mps", "transfer": "flip", "pressure_split": "end"},
                   "solids": [{"x0": 0.0, "y0": 0.0, "x1": 0.25, "y1": 0.25}]}"#;
    refused_by_table_and_grid(text, "mps_closed_box");
    assert_eq!(rule("mps_closed_box").pointer, "/schemes/viscous");
}

#[test]
fn rbf_mq_with_an_outflow_is_refused_with_the_table_pointer() {
    let text = r#"{"schemes": {"p2g": "rbf_mq", "transfer": "flip"},
                   "boundaries": {"left": {"type": "inflow", "velocity": 1.0},
                                  "right": {"type": "outflow"}}}"#;
    refused_by_table_and_grid(text, "rbf_mq_p2g_closed_box");
    assert_eq!(rule("rbf_mq_p2g_closed_box").pointer, "/schemes/p2g");
}

#[test]
fn semi_lagrangian_with_walls_is_refused_with_the_table_pointer() {
    let text = r#"{"schemes": {"transfer": "semi_lagrangian"},
                   "boundaries": {"left": {"type": "periodic"}, "right": {"type": "periodic"}}}"#;
    let r = rule("semi_lagrangian_periodic");
    let errs = Scene::from_json(text).unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:#?}");
    assert_eq!(
        (errs[0].pointer.as_str(), errs[0].message.as_str()),
        ("/schemes/transfer", r.message)
    );
    // setup validates first: refused there too (the grid itself would build)
    let scene = Scene::parse_value(&serde_json::from_str(text).unwrap()).unwrap();
    assert!(matches!(
        Simulation::new(&scene),
        Err(SetupError::Invalid(_))
    ));
    // the doubly periodic box without solids is accepted
    let ok = r#"{"schemes": {"transfer": "semi_lagrangian"},
                 "boundaries": {"left": {"type": "periodic"}, "right": {"type": "periodic"},
                                "top": {"type": "periodic"}, "bottom": {"type": "periodic"}}}"#;
    assert!(Scene::from_json(ok).is_ok());
}

#[test]
fn mirrored_surface_images_need_cut_solids() {
    let r = rule("surface_p2g_mirrored");
    let circle = r#""solids": [{"shape": "circle", "centre": [0.5, 0.5], "radius": 0.2}]"#;
    for text in [
        r#"{"schemes": {"surface_p2g": "mirrored"}, "solids_method": "cut"}"#.to_string(),
        format!(r#"{{"schemes": {{"surface_p2g": "mirrored"}}, {circle}}}"#),
    ] {
        let errs = Scene::from_json(&text).unwrap_err();
        assert_eq!(errs.len(), 1, "{text}: {errs:#?}");
        assert_eq!(
            (errs[0].pointer.as_str(), errs[0].message.as_str()),
            ("/schemes/surface_p2g", r.message)
        );
    }
    // P2G `rbf_mq` (which sends no images) is refused with solids by its own rule; the
    // combination breaks this rule too
    let rbf = format!(
        r#"{{"schemes": {{"surface_p2g": "mirrored", "p2g": "rbf_mq", "transfer": "flip"}},
            "solids_method": "cut", {circle}}}"#
    );
    let errs = Scene::from_json(&rbf).unwrap_err();
    assert!(
        errs.iter().any(|e| e.pointer == "/schemes/surface_p2g"),
        "{errs:#?}"
    );
    let ok = format!(
        r#"{{"schemes": {{"surface_p2g": "mirrored"}}, "solids_method": "cut", {circle}}}"#
    );
    let scene = Scene::from_json(&ok).unwrap();
    assert!(Simulation::new(&scene).is_ok());
    let bad = Scene::from_json(r#"{"schemes": {"surface_p2g": "both"}}"#).unwrap_err();
    assert_eq!(bad[0].pointer, "/schemes/surface_p2g", "{bad:#?}");
}

#[test]
fn every_rule_of_the_tables_has_a_scene_that_triggers_it() {
    let rules: Vec<&compat::Rule> = compat::RULES.iter().chain(magnitude::RULES).collect();
    assert_eq!(rules.len(), 25 + 14);
    for r in rules {
        let errs: Vec<SceneError> = Scene::from_json(r.example).unwrap_err();
        assert!(
            errs.iter()
                .any(|e| e.pointer == r.pointer && e.message == r.message),
            "{}: {errs:#?}",
            r.id
        );
        let scene = Scene::parse_value(&serde_json::from_str(r.example).unwrap()).unwrap();
        assert!((r.broken)(&scene), "{}", r.id);
        assert!(
            !(r.broken)(&Scene::default()),
            "{} on the default scene",
            r.id
        );
    }
}

/// Small scenes of every boundary topology: closed box, periodic in x, open channel, solid
/// block in a closed box, solid step in an open channel.
fn topologies() -> Vec<(&'static str, Scene)> {
    let mut base = Scene::default();
    base.grid.nx = 8;
    base.grid.ny = 8;
    base.boundaries.top = Boundary::Wall {
        velocity: [1.0, 0.0],
    };
    let mut periodic = base.clone();
    periodic.boundaries.left = Boundary::Periodic;
    periodic.boundaries.right = Boundary::Periodic;
    let mut open = base.clone();
    open.boundaries.left = Boundary::Inflow {
        profile: Default::default(),
        velocity: mlemp_core::scene::Amplitude::Constant(1.0),
        from: None,
        to: None,
    };
    open.boundaries.right = Boundary::Outflow;
    let block = Solid::rectangle(0.0, 0.0, 0.25, 0.25);
    let mut solid = base.clone();
    solid.solids.push(block.clone());
    let mut step = open.clone();
    step.solids.push(block);
    vec![
        ("closed", base),
        ("periodic", periodic),
        ("open", open),
        ("solid", solid),
        ("step", step),
    ]
}

#[test]
fn every_accepted_combination_sets_up_and_steps() {
    use G2pScheme::*;
    let viscous = [
        ViscousScheme::Grid,
        ViscousScheme::GridImplicit,
        ViscousScheme::Mps,
    ];
    let g2p = [
        Bilinear,
        RbfMq,
        RbfBubble,
        AnisoBubble,
        Bicubic,
        Divfree,
        MacLinear,
    ];
    let (mut accepted, mut refused) = (0, 0);
    for (name, base) in topologies() {
        for v in viscous {
            for p in [P2gScheme::Kernel, P2gScheme::RbfMq] {
                for g in g2p {
                    for t in [TransferScheme::Flip, TransferScheme::Apic] {
                        for split in [PressureSplit::End, PressureSplit::Midpoint] {
                            let mut s = base.clone();
                            s.schemes.viscous = v;
                            s.schemes.p2g = p;
                            s.schemes.g2p = g;
                            s.schemes.transfer = t;
                            s.schemes.pressure_split = split;
                            let errs = s.validate();
                            if !errs.is_empty() {
                                refused += 1;
                                continue;
                            }
                            accepted += 1;
                            let label = format!("{name} {v:?} {p:?} {g:?} {t:?} {split:?}");
                            let mut sim = Simulation::new(&s)
                                .unwrap_or_else(|e| panic!("{label}: validated but {e}"));
                            sim.step().unwrap_or_else(|e| panic!("{label}: {e}"));
                        }
                    }
                }
            }
        }
    }
    // 5 topologies x 168 scheme combinations; counts pinned so that a rule added or lost shows
    assert_eq!((accepted, refused), (ACCEPTED, 5 * 168 - ACCEPTED));
}

/// Accepted combinations. With `grid` or `grid_implicit`: P2G kernel with flip (7 G2P x 2
/// splits = 14) or apic (bilinear only, 2 splits) = 16, and in closed or periodic boxes P2G
/// `rbf_mq` with flip (14) too: 30. With `mps`: flip + end only, in closed or periodic boxes
/// only: 2 P2G x 7 G2P = 14.
const ACCEPTED: usize = 2 * (2 * 30 + 14) + 3 * (2 * 16);

#[test]
fn every_shipped_case_validates_and_sets_up() {
    let dir = format!("{}/../cases", env!("CARGO_MANIFEST_DIR"));
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let scene =
            Scene::from_json(&text).unwrap_or_else(|e| panic!("{}: {e:#?}", path.display()));
        Simulation::new(&scene).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    assert_eq!(n, 21);
}

#[test]
fn meaningless_magnitudes_are_refused_with_their_pointers() {
    for (text, pointer) in [
        (r#"{"domain": {"width": 1e308}}"#, "/domain/width"),
        (
            r#"{"domain": {"height": 18446744073709551616}}"#,
            "/domain/height",
        ),
        (r#"{"fluid": {"viscosity": 1e308}}"#, "/fluid/viscosity"),
        (r#"{"body_force": [1e308, -1e308]}"#, "/body_force"),
    ] {
        let p = pointers(text);
        assert!(p.contains(&pointer.to_string()), "{text}: {p:?}");
    }
    // alone, each is the only error (the rules reading a length out of range stay silent)
    assert_eq!(
        pointers(r#"{"domain": {"width": 1e308}}"#),
        ["/domain/width"]
    );
    assert_eq!(
        pointers(r#"{"fluid": {"viscosity": 1e308}}"#),
        ["/fluid/viscosity"]
    );
    assert_eq!(
        pointers(r#"{"body_force": [1e308, -1e308]}"#),
        ["/body_force"]
    );
    assert_eq!(
        pointers(r#"{"domain": {"height": 18446744073709551616}}"#),
        ["/domain/height"]
    );
}

#[test]
fn nan_and_infinity_literals_name_their_field() {
    assert_eq!(
        pointers(r#"{"fluid": {"viscosity": NaN}}"#),
        ["/fluid/viscosity"]
    );
    assert_eq!(
        pointers(r#"{"body_force": [0, -Infinity], "grid": {"nx": 0}}"#),
        ["/body_force/1", "/grid/nx"]
    );
    let e = Scene::from_json(r#"{"fluid": {"viscosity": NaN}}"#).unwrap_err();
    assert!(e[0].message.contains("not a JSON number"), "{e:?}");
}

#[test]
fn duplicate_keys_are_refused_with_their_pointer() {
    assert_eq!(
        pointers(r#"{"grid": {"nx": 8, "ny": 8, "nx": 16}}"#),
        ["/grid/nx"]
    );
    assert_eq!(pointers(r#"{"name": "a", "name": "b"}"#), ["/name"]);
}

#[test]
fn the_table_pointers_name_fields_of_the_scene() {
    // every rule's pointer resolves in the serialised default scene (or is under a field
    // that is null / absent by default)
    let v = serde_json::to_value(Scene::default()).unwrap();
    for r in compat::RULES.iter().chain(magnitude::RULES) {
        let top = r.pointer.split('/').nth(1).unwrap();
        assert!(v.get(top).is_some(), "{}: {}", r.id, r.pointer);
    }
}

/// The scene's OpenAPI schema (feature `utoipa`): every section, and a shipped case and the
/// defaults validate against it while a wrong type does not.
#[cfg(feature = "utoipa")]
#[test]
fn the_scene_schema_has_every_section_and_accepts_a_shipped_case() {
    use utoipa::OpenApi;
    #[derive(OpenApi)]
    #[openapi(components(schemas(Scene)))]
    struct Doc;
    let doc = serde_json::to_value(Doc::openapi()).unwrap();
    let schemas = doc["components"]["schemas"].clone();
    let props = schemas["Scene"]["properties"].as_object().unwrap();
    let mut sections: Vec<&str> = props.keys().map(String::as_str).collect();
    sections.sort_unstable();
    let mut expected: Vec<String> = serde_json::to_value(Scene::default())
        .unwrap()
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    expected.sort_unstable();
    assert_eq!(sections, expected);
    // defaults (from the serde(default) containers) and the doc comments (units) are carried
    assert_eq!(schemas["GridSpec"]["properties"]["nx"]["default"], 64);
    assert_eq!(schemas["Fluid"]["properties"]["viscosity"]["default"], 0.01);
    let doc_nu = schemas["Fluid"]["properties"]["viscosity"]["description"].as_str();
    assert!(doc_nu.is_some_and(|d| d.contains("M/T")), "{doc_nu:?}");
    // the root is the scene, its references resolve in the components
    let root = serde_json::json!({
        "$ref": "#/components/schemas/Scene",
        "components": {"schemas": schemas},
    });
    let validator = jsonschema::validator_for(&root).unwrap();
    let case = format!("{}/../cases/cavity.json", env!("CARGO_MANIFEST_DIR"));
    let case: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case).unwrap()).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&case)
        .map(|e| e.to_string())
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
    let defaults = serde_json::to_value(Scene::default()).unwrap();
    assert!(validator.is_valid(&defaults));
    assert!(!validator.is_valid(&serde_json::json!({"grid": {"nx": "many"}})));
    assert!(!validator.is_valid(&serde_json::json!({"boundaries": {"top": {"type": "wal"}}})));
}
