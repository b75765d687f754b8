//! Unit tests.

use super::*;
use serde_json::json;

fn parse(v: Value) -> Result<Shape, String> {
    serde_path_to_error::deserialize::<_, Shape>(v).map_err(|e| e.inner().to_string())
}

#[test]
fn all_three_json_forms_deserialize_and_round_trip() {
    let plain = parse(json!({"x0": 0.1, "y0": 0.0, "x1": 0.4, "y1": 0.2})).unwrap();
    let tagged =
        parse(json!({"shape": "rectangle", "x0": 0.1, "y0": 0.0, "x1": 0.4, "y1": 0.2})).unwrap();
    assert_eq!(plain, tagged);
    assert_eq!(
        serde_json::to_value(&plain).unwrap(),
        json!({"x0": 0.1, "y0": 0.0, "x1": 0.4, "y1": 0.2}),
        "rectangles serialise as before issue 14"
    );
    let c = parse(json!({"shape": "circle", "centre": [0.2, 0.2], "radius": 0.05})).unwrap();
    assert_eq!(
        c,
        Shape::Circle(Circle {
            centre: [0.2, 0.2],
            radius: 0.05
        })
    );
    let p = parse(json!({"shape": "polygon", "vertices": [[0, 0], [1, 0], [0, 1]]})).unwrap();
    assert_eq!(parse(serde_json::to_value(&p).unwrap()).unwrap(), p);
    assert_eq!(parse(serde_json::to_value(&c).unwrap()).unwrap(), c);
}

#[test]
fn bad_json_names_the_field() {
    let e = parse(json!({"shape": "circle", "centre": [0, 0], "radius": 1, "x0": 0})).unwrap_err();
    assert!(e.contains("`x0` is not a field of a circle"), "{e}");
    let e = parse(json!({"shape": "circle", "centre": [0, 0]})).unwrap_err();
    assert!(e.contains("missing `radius`"), "{e}");
    let e = parse(json!({"shape": "circle", "centre": [0, 0], "radus": 1})).unwrap_err();
    assert!(e.contains("unknown field `radus`"), "{e}");
    let e = parse(json!({"shape": "ellipse"})).unwrap_err();
    assert!(e.contains("unknown variant `ellipse`"), "{e}");
    let e = parse(json!({"x0": 0, "y0": 0, "x1": 1})).unwrap_err();
    assert!(e.contains("missing `y1`"), "{e}");
}

fn pointers(e: &[SceneError]) -> Vec<&str> {
    e.iter().map(|e| e.pointer.as_str()).collect()
}

#[test]
fn validation_reports_every_error_with_its_pointer() {
    let c = Shape::Circle(Circle {
        centre: [f64::NAN, 0.0],
        radius: 0.0,
    });
    assert_eq!(pointers(&c.validate()), ["/centre/0", "/radius"]);
    let few = Shape::Polygon(Polygon {
        vertices: vec![[0.0, 0.0], [1.0, 0.0]],
    });
    assert_eq!(pointers(&few.validate()), ["/vertices"]);
    let inf = Shape::Polygon(Polygon {
        vertices: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [f64::INFINITY, 1.0]],
    });
    assert_eq!(pointers(&inf.validate()), ["/vertices/3"]);
    let flat = Shape::Polygon(Polygon {
        vertices: vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]],
    });
    assert_eq!(pointers(&flat.validate()), ["/vertices"]);
    assert!(flat.validate()[0].message.contains("zero area"));
    // a bow tie: edges 0 (0-1) and 2 (2-3) cross
    let bow = Shape::Polygon(Polygon {
        vertices: vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]],
    });
    let e = bow.validate();
    assert_eq!(pointers(&e), ["/vertices/0"]);
    assert_eq!(e[0].value, json!([[0, 1], [2, 3]]));
    let rect = Shape::Rectangle(Rectangle {
        x0: 1.0,
        y0: 0.0,
        x1: 0.5,
        y1: f64::NAN,
    });
    assert_eq!(pointers(&rect.validate()), ["/y1", "/x1"]);
    let u = Union::new(vec![c, bow]);
    assert_eq!(
        pointers(&u.validate()),
        [
            "/solids/0/centre/0",
            "/solids/0/radius",
            "/solids/1/vertices/0"
        ]
    );
    let ok = Shape::Polygon(Polygon {
        vertices: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.5], [0.0, 2.0]],
    });
    assert!(ok.validate().is_empty(), "{:?}", ok.validate());
}

#[test]
fn domain_checks() {
    let domain = Aabb {
        x0: 0.0,
        y0: 0.0,
        x1: 2.2,
        y1: 0.41,
    };
    let cyl = Shape::Circle(Circle {
        centre: [0.2, 0.2],
        radius: 0.05,
    });
    let out = Shape::Circle(Circle {
        centre: [0.2, 0.39],
        radius: 0.05,
    });
    let u = Union::new(vec![cyl.clone(), out]);
    assert_eq!(pointers(&check_inside_domain(&u, &domain)), ["/solids/1"]);
    let grid = UniformGrid::new(22, 4, 0.1, 0.1025, [0.0, 0.0]);
    assert!(check_leaves_fluid(&Union::new(vec![cyl]), &grid).is_none());
    let all = Shape::Rectangle(Rectangle {
        x0: 0.0,
        y0: 0.0,
        x1: 2.2,
        y1: 0.41,
    });
    let e = check_leaves_fluid(&Union::new(vec![all]), &grid).unwrap();
    assert_eq!(e.pointer, "/solids");
}

#[test]
fn distances_and_normals_are_exact() {
    let c = Shape::Circle(Circle {
        centre: [1.0, 2.0],
        radius: 0.5,
    });
    assert_eq!(c.distance([1.0, 3.0]), 0.5);
    assert_eq!(c.distance([1.0, 2.0]), -0.5);
    assert_eq!(c.normal([1.0, 1.0]), [0.0, -1.0]);
    let r = Shape::Rectangle(Rectangle {
        x0: 0.0,
        y0: 0.0,
        x1: 2.0,
        y1: 1.0,
    });
    assert_eq!(r.distance([3.0, 2.0]), 2f64.sqrt());
    assert_eq!(r.distance([1.0, 0.25]), -0.25);
    assert_eq!(r.normal([1.0, 0.25]), [0.0, -1.0]);
    assert_eq!(r.normal([2.5, 0.5]), [1.0, 0.0]);
    let p = Shape::Polygon(r_poly());
    for q in [
        [3.0, 2.0],
        [1.0, 0.25],
        [0.3, 0.9],
        [-1.0, 0.5],
        [1.9, -0.4],
    ] {
        assert!((p.distance(q) - r.distance(q)).abs() < 1e-15, "{q:?}");
        let (a, b) = (p.normal(q), r.normal(q));
        assert!((a[0] - b[0]).abs() + (a[1] - b[1]).abs() < 1e-15, "{q:?}");
    }
    // clockwise orientation gives the same solid
    let mut cw = r_poly();
    cw.vertices.reverse();
    let cw = Shape::Polygon(cw);
    assert_eq!(cw.distance([1.0, 0.25]), -0.25);
    assert_eq!(cw.normal([1.0, 0.0]), [0.0, -1.0]);
    // union: min of the distances, normal of the nearer solid
    let u = Union::new(vec![c, r]);
    assert_eq!(u.distance([1.0, 1.25]), 0.25);
    assert_eq!(u.nearest([1.0, 1.7]).1, Some(0));
    let q = u.project([1.0, 2.9]);
    assert!((q[0] - 1.0).abs() < 1e-15 && (q[1] - 2.5).abs() < 1e-15);
}

fn r_poly() -> Polygon {
    Rectangle {
        x0: 0.0,
        y0: 0.0,
        x1: 2.0,
        y1: 1.0,
    }
    .to_polygon()
}
