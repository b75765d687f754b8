//! `plot` and `compare` on a local run directory (no server).

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mlemp-client"));
    c.current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".."));
    c
}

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
