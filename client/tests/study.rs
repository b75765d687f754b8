//! `mlemp-client study` end to end on tiny cavities (8^2 and 16^2, 20 fixed steps): the
//! variants run as child processes; csv, json and the Pareto PNG are checked.

mod support;

use serde_json::{Value, json};
use support::{bin, text, workspace, write_json as write};

/// 2 x 2: n in {8, 16} x viscous in {grid_implicit, grid} at a fixed dt = 0.5 for 10 time
/// units. The explicit grid Laplacian at 16^2 is beyond its stability limit (dt > h^2 / (4 nu))
/// and diverges; the other three succeed.
fn tiny_study(mode: &str) -> Value {
    json!({
        "name": "tiny",
        "base": workspace().join("cases/cavity-re100.json"),
        "mode": mode,
        "axes": [
            {"path": ["grid.nx", "grid.ny"], "values": [8, 16], "name": "n"},
            {"path": "schemes.viscous", "values": ["grid_implicit", "grid"]}
        ],
        "set": {
            "time.dt": 0.5,
            "stop.t_end": 10,
            "output.average_over": null,
            "stop.steady_tol": null
        }
    })
}

#[test]
fn a_tiny_study_runs_every_variant_and_records_the_diverged_one() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let file = write(tmp.path(), "tiny.json", &tiny_study("product"));
    let out = tmp.path().join("out");
    let o = bin()
        .arg("study")
        .arg(&file)
        .args(["--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .expect("spawn");
    // the study ran, although one variant diverged
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("4 variant(s), 3 succeeded"), "{}", text(&o));
    assert!(stdout.contains("Pareto front"), "{}", text(&o));

    // study.csv: a header and 4 rows, every metric a column
    let csv = std::fs::read_to_string(out.join("study.csv")).expect("study.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    let head: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "id",
        "n",
        "schemes.viscous",
        "status",
        "reason",
        "error",
        "cpu_s",
        "wall_s",
        "steps",
        "peak_rss_mib",
        "ghia_u_max_abs",
        "ghia_v_max_abs",
    ] {
        assert!(head.contains(&col), "no column {col}: {}", lines[0]);
    }

    // study.json: the same rows with their numbers
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).expect("study.json"))
            .expect("json");
    let rows = doc["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 4);
    for r in rows {
        let (n, visc) = (&r["values"]["n"], &r["values"]["schemes.viscous"]);
        if n == 16 && visc == "grid" {
            assert_eq!(r["status"], "diverged", "{r}");
            assert_eq!(r["reason"], "diverged", "{r}");
            let msg = r["message"].as_str().unwrap_or("");
            assert!(msg.contains("explicit viscous limit"), "{r}");
            assert!(r["error"].is_null(), "{r}");
        } else {
            assert_eq!(r["status"], "succeeded", "{r}");
            let err = r["error"].as_f64().expect("error");
            assert!(err.is_finite() && err > 0.0 && err < 1.0, "{r}");
            let gu = r["metrics"]["ghia_u_max_abs"].as_f64().expect("metric");
            let gv = r["metrics"]["ghia_v_max_abs"].as_f64().expect("metric");
            assert_eq!(
                err,
                gu.max(gv),
                "error is the max of the primary metrics: {r}"
            );
            assert_eq!(r["steps"], 20, "{r}");
        }
        // measured for every variant, diverged or not
        let cpu = r["cpu_s"].as_f64().expect("cpu_s");
        assert!(cpu > 0.0 && cpu < 30.0, "{r}");
        assert!(r["wall_s"].as_f64().is_some_and(|w| w > 0.0), "{r}");
        let rss = r["peak_rss_mib"].as_f64().expect("peak_rss_mib");
        assert!(rss > 1.0 && rss < 4096.0, "{r}");
        // each variant's run directory and scene are kept
        let id = r["id"].as_str().expect("id");
        assert!(out.join("runs").join(id).join("result.json").is_file());
        let scene: Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("runs").join(format!("{id}.scene.json")))
                .expect("variant scene"),
        )
        .expect("json");
        assert_eq!(scene["grid"]["nx"], *n);
        assert_eq!(scene["grid"]["ny"], *n);
        assert_eq!(scene["schemes"]["viscous"], *visc);
        assert_eq!(scene["time"]["dt"], 0.5);
    }
    let front = doc["pareto"].as_array().expect("pareto");
    assert!(!front.is_empty() && front.len() <= 3, "{doc}");

    // the Pareto plot: a real image
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(out.join("pareto.png")).expect("pareto.png"),
    ));
    let mut reader = dec.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("frame");
    assert_eq!((info.width, info.height), (1200, 800));
    let px = &buf[..info.buffer_size()];
    // markers in the series colours (not only black text on white)
    let coloured = px
        .chunks(3)
        .filter(|c| {
            c.iter().max().copied().unwrap_or(0) - c.iter().min().copied().unwrap_or(0) > 100
        })
        .count();
    assert!(coloured > 100, "{coloured} coloured pixels");
}

#[test]
fn json_output_is_the_study_document() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let file = write(tmp.path(), "z.json", &tiny_study("zip"));
    let out = tmp.path().join("out");
    let o = bin()
        .arg("study")
        .arg(&file)
        .arg("--json")
        .arg("--out")
        .arg(&out)
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    // zip: (8, grid_implicit), (16, grid)
    let rows = doc["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["status"], "succeeded");
    assert_eq!(rows[1]["status"], "diverged");
    assert_eq!(doc["mode"], "zip");
    assert_eq!(doc["runner"], "local");
}

#[test]
fn product_and_zip_give_the_expected_variant_counts() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let count = |study: &Value, extra: &[&str]| -> usize {
        let file = write(tmp.path(), "c.json", study);
        let o = bin()
            .arg("study")
            .arg(&file)
            .args(["--check", "--json"])
            .args(extra)
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let v: Value = serde_json::from_slice(&o.stdout).expect("json");
        v["variants"].as_array().map_or(0, Vec::len)
    };
    let three = |mode: &str| {
        json!({
            "base": workspace().join("cases/cavity-re100.json"),
            "mode": mode,
            "axes": [
                {"path": ["grid.nx", "grid.ny"], "values": [8, 16, 32]},
                {"path": "schemes.g2p", "values": ["bilinear", "divfree", "bicubic"]},
                {"path": "particles.per_cell", "values": [1, 4, 9]}
            ],
            "set": {"schemes.transfer": "flip"}
        })
    };
    assert_eq!(count(&three("product"), &[]), 27);
    assert_eq!(count(&three("zip"), &[]), 3);
    assert_eq!(count(&tiny_study("product"), &[]), 4);
    // --only keeps the variants with one of the values named
    assert_eq!(
        count(
            &three("product"),
            &["--only", "grid.nx=8", "--only", "grid.nx=32"]
        ),
        18
    );
    assert_eq!(
        count(
            &three("product"),
            &["--only", "grid.nx=8", "--only", "schemes.g2p=divfree"]
        ),
        3
    );
    // an exclusion drops the matching variants
    let mut ex = three("product");
    ex["exclude"] = json!([{"grid.nx": 32, "schemes.g2p": "bicubic"}]);
    assert_eq!(count(&ex, &[]), 24);
    // nothing was run: no output directory
    assert!(!workspace().join("studies/c").exists());
}

#[test]
fn an_invalid_study_reports_every_error_with_its_pointer_and_runs_nothing() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let file = write(
        tmp.path(),
        "bad.json",
        &json!({
            "name": "bad",
            "base": "no-such-scene.json",
            "axes": [
                {"path": "grid.nx", "values": [8]},
                {"path": "schemes.g2p", "values": ["bilinear"], "colour": 1}
            ],
            "typo": 1
        }),
    );
    let out = tmp.path().join("out");
    let o = bin()
        .arg("study")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    for p in [
        "/base: cannot read `no-such-scene.json`",
        "/axes/1/colour",
        "/typo",
    ] {
        assert!(err.contains(p), "no `{p}` in\n{err}");
    }
    assert!(!out.exists(), "an invalid study must not create its output");

    // structurally valid, but two variants' scenes are invalid: every one is reported at the
    // axis value responsible, before anything runs
    let file = write(
        tmp.path(),
        "bad2.json",
        &json!({
            "base": workspace().join("cases/cavity-re100.json"),
            "axes": [
                {"path": ["grid.nx", "grid.ny"], "values": [8, 0]},
                {"path": "schemes.g2p", "values": ["bilinear", "trilinear"]},
                {"path": "schemes.eps.policy", "values": ["optimum", "fixed"]}
            ],
            "set": {"schemes.flip": 1.5}
        }),
    );
    let o = bin()
        .arg("study")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    for p in [
        "/axes/0/values/1: /grid/nx",
        "/axes/1/values/1: /schemes/g2p",
        // eps policy "fixed" without a value
        "/axes/2/values/1: /schemes",
        "/set/schemes.flip: /schemes/flip",
        "8 of 8 variant(s) have an invalid scene; nothing was run",
    ] {
        assert!(err.contains(p), "no `{p}` in\n{err}");
    }
    for p in ["/axes/0/values/0", "/axes/1/values/0", "/axes/2/values/0"] {
        assert!(!err.contains(p), "valid value {p} reported:\n{err}");
    }
    assert!(!out.exists(), "an invalid study must not create its output");
}

#[test]
fn the_shipped_studies_are_valid() {
    for (file, n) in [
        ("cases/studies/cavity-re100.json", 21),
        ("cases/studies/cavity-re100-p2g.json", 12),
        ("cases/studies/cavity-re100-ppc.json", 9),
        ("cases/studies/cavity-re100-viscous.json", 6),
        ("cases/studies/cavity-re1000.json", 10),
    ] {
        let o = bin()
            .args(["study", file, "--check", "--json"])
            .output()
            .expect("spawn");
        assert_eq!(o.status.code(), Some(0), "{file}: {}", text(&o));
        let v: Value = serde_json::from_slice(&o.stdout).expect("json");
        let variants = v["variants"].as_array().expect("variants");
        assert_eq!(variants.len(), n, "{file}");
        // the base is resolved relative to the study file and the axes reach the scene
        for x in variants {
            assert_eq!(
                x["scene"]["output"]["reference"]["kind"], "ghia1982",
                "{file}"
            );
            assert_eq!(x["scene"]["grid"]["nx"], x["scene"]["grid"]["ny"], "{file}");
        }
    }
}
