//! `plot` and `compare` on a local run directory (no server).

mod support;

use support::bin;

fn local_run(dir: &std::path::Path) {
    let o = bin()
        .args(["run", "cases/cavity-re100.json", "--quiet"])
        .args([
            "--set",
            "grid.nx=16",
            "--set",
            "grid.ny=16",
            "--set",
            "stop.t_end=0.5",
        ])
        .args([
            "--set",
            "output.average_over=null",
            "--set",
            "stop.steady_tol=null",
        ])
        .arg("--out")
        .arg(dir)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn plot_writes_a_png_of_the_requested_size_that_is_not_blank() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = tmp.path().join("run");
    local_run(&run);
    let png_path = tmp.path().join("p.png");
    let o = bin()
        .arg("plot")
        .arg(&run)
        .args(["--width", "640", "--height", "360", "--out"])
        .arg(&png_path)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).expect("png"),
    ));
    let mut reader = dec.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!((info.width, info.height), (640, 360));
    let px = &buf[..info.buffer_size()];
    let n = px.len() as f64;
    let mean = px.iter().map(|&b| f64::from(b)).sum::<f64>() / n;
    let var = px
        .iter()
        .map(|&b| (f64::from(b) - mean).powi(2))
        .sum::<f64>()
        / n;
    assert!(var > 100.0, "pixel variance {var}: blank image?");
    // some pixels are neither white nor grey: the colour map is there
    assert!(
        px.chunks(3)
            .any(|c| c.len() == 3 && (i16::from(c[0]) - i16::from(c[2])).abs() > 60)
    );
}

/// Width, height and RGB bytes of a PNG.
fn decode(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("png"),
    ));
    let mut reader = dec.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn variance(px: &[u8]) -> f64 {
    let n = px.len() as f64;
    let mean = px.iter().map(|&b| f64::from(b)).sum::<f64>() / n;
    px.iter()
        .map(|&b| (f64::from(b) - mean).powi(2))
        .sum::<f64>()
        / n
}

/// Pixels that are clearly red (r > b + 80) and clearly blue (b > r + 80).
fn red_blue(px: &[u8]) -> (usize, usize) {
    let red = px
        .chunks(3)
        .filter(|c| i16::from(c[0]) - i16::from(c[2]) > 80)
        .count();
    let blue = px
        .chunks(3)
        .filter(|c| i16::from(c[2]) - i16::from(c[0]) > 80)
        .count();
    (red, blue)
}

fn count(px: &[u8], rgb: [u8; 3]) -> usize {
    px.chunks(3).filter(|c| *c == rgb).count()
}

#[test]
fn plot_every_field_choice_gives_a_png_of_the_requested_size() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = tmp.path().join("run");
    local_run(&run);
    for (field, extra, size) in [
        ("speed", None, (500, 300)),
        ("vorticity", None, (700, 400)),
        ("pressure", None, (640, 360)),
        ("all", Some("--streamlines"), (1200, 800)),
    ] {
        let out = tmp.path().join(format!("{field}.png"));
        let o = bin()
            .arg("plot")
            .arg(&run)
            .args(["--field", field])
            .args(extra)
            .args([
                "--width",
                &size.0.to_string(),
                "--height",
                &size.1.to_string(),
            ])
            .arg("--out")
            .arg(&out)
            .output()
            .expect("spawn");
        assert!(
            o.status.success(),
            "{field}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let (w, h, px) = decode(&out);
        assert_eq!((w, h), size, "{field}");
        let var = variance(&px);
        assert!(var > 100.0, "{field}: pixel variance {var}: blank image?");
        let (red, blue) = red_blue(&px);
        if field == "pressure" || field == "all" {
            // the cavity's pressure is high in the downstream lid corner, low upstream and in
            // the vortex core: both ends of the diverging map appear
            assert!(
                red > 200 && blue > 200,
                "{field}: {red} red, {blue} blue pixels"
            );
        }
        if field == "vorticity" {
            // the lid's shear layer is strongly negative
            assert!(blue > 200, "{field}: {blue} blue pixels");
        }
    }
    // the default output names
    let o = bin()
        .arg("plot")
        .arg(&run)
        .args(["--field", "vorticity"])
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, _) = decode(&run.join("plot-vorticity.png"));
    assert_eq!((w, h), (1400, 700));
}

/// A synthetic run directory: solid-body rotation about (0.5, 0.5) on 16x16 with a solid block
/// [0.25, 0.5]^2 (its cells null), no `vorticity` in fields.json (an older run directory).
fn synthetic_run(dir: &std::path::Path) {
    let n = 16usize;
    let h = 1.0 / n as f64;
    let (mut u, mut v, mut p) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..n {
            let (x, y) = ((i as f64 + 0.5) * h, (j as f64 + 0.5) * h);
            let solid = (0.25..0.5).contains(&x) && (0.25..0.5).contains(&y);
            let val = |f: f64| {
                if solid {
                    serde_json::Value::Null
                } else {
                    f.into()
                }
            };
            u.push(val(-(y - 0.5)));
            v.push(val(x - 0.5));
            p.push(val((x - 0.5) * (y - 0.5)));
        }
    }
    std::fs::create_dir_all(dir).expect("mkdir");
    let fields = serde_json::json!({
        "grid": {"nx": n, "ny": n, "x0": 0.0, "y0": 0.0, "dx": h, "dy": h},
        "t": 1.0, "step": 10, "averaged": false,
        "fields": {"u": u, "v": v, "p": p}
    });
    std::fs::write(dir.join("fields.json"), fields.to_string()).expect("write");
    let scene = serde_json::json!({
        "name": "rotation",
        "solids": [{"x0": 0.25, "y0": 0.25, "x1": 0.5, "y1": 0.5}]
    });
    std::fs::write(dir.join("scene.json"), scene.to_string()).expect("write");
}

#[test]
fn plot_derives_vorticity_when_missing_and_draws_solids_grey() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = tmp.path().join("rot");
    synthetic_run(&run);
    let out = tmp.path().join("w.png");
    let o = bin()
        .arg("plot")
        .arg(&run)
        .args([
            "--field",
            "vorticity",
            "--width",
            "800",
            "--height",
            "800",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, px) = decode(&out);
    assert_eq!((w, h), (800, 800));
    // omega = 2 in every fluid cell (the client's finite differences: exact for this field),
    // which is the top of the symmetric colour range: the darkest red of the map
    let top_red = count(&px, [178, 24, 43]);
    // the map is about 640 x 640 pixels; the solid block is 1/16 of it
    assert!(top_red > 200_000, "{top_red} pixels at omega = +max");
    let grey = count(&px, [150, 150, 150]);
    assert!(
        (15_000..40_000).contains(&grey),
        "{grey} grey pixels for a solid of 1/16 of the domain"
    );
}

#[test]
fn plot_of_a_missing_directory_fails_cleanly() {
    let o = bin()
        .args(["plot", "/nonexistent/run"])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(6));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read"));
}

#[test]
fn compare_exit_code_follows_the_tolerance() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let run = tmp.path().join("run");
    local_run(&run);
    let o = bin()
        .arg("compare")
        .arg(&run)
        .args(["--tolerance", "10"])
        .output()
        .expect("spawn");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("ghia_u_max_abs") && out.contains("ghia_v_max_abs"),
        "{out}"
    );
    let o = bin()
        .arg("compare")
        .arg(&run)
        .args(["--tolerance", "1e-9", "--json"])
        .output()
        .expect("spawn");
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(v["failed"].as_u64().is_some_and(|n| n >= 2), "{v}");
}
