//! Wire encodings of fields (DESIGN section 5), as bytes in memory (no file I/O here):
//! NumPy `.npy` (v1.0, little-endian float64, C order) and legacy VTK `STRUCTURED_POINTS`.

use crate::output::fields::{FIELD_NAMES, Fields};
use crate::particles::Particles;

/// Encode `data` (row-major, `shape`) as a NumPy v1.0 `.npy` file.
pub fn npy(data: &[f64], shape: &[usize]) -> Vec<u8> {
    let dims = match shape.len() {
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {dims}, }}");
    // magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple of 64, ending in \n
    let total = 10 + header.len() + 1;
    let pad = (64 - total % 64) % 64;
    header.push_str(&" ".repeat(pad));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 8 * data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// One field of `f` as `.npy`, shape (ny, nx); None for an unknown name.
pub fn field_npy(f: &Fields, name: &str) -> Option<Vec<u8>> {
    f.fields.get(name).map(|d| npy(d, &[f.grid.ny, f.grid.nx]))
}

/// Particles as `.npy`, shape (N, 4): x, y, u, v.
pub fn particles_npy(p: &Particles) -> Vec<u8> {
    let mut d = Vec::with_capacity(4 * p.len());
    for k in 0..p.len() {
        d.extend_from_slice(&[p.x[k], p.y[k], p.u[k], p.v[k]]);
    }
    npy(&d, &[p.len(), 4])
}

/// All fields as legacy VTK STRUCTURED_POINTS (cell data on a (nx+1) x (ny+1) point lattice).
/// `names` selects fields (all when empty). Solid cells are written as NaN.
pub fn vtk(f: &Fields, names: &[&str]) -> String {
    let g = f.grid;
    let mut s = String::with_capacity(32 * g.nx * g.ny * 5 + 256);
    s.push_str("# vtk DataFile Version 3.0\n");
    s.push_str(&format!("mlemp fields t={} step={}\n", f.t, f.step));
    s.push_str("ASCII\nDATASET STRUCTURED_POINTS\n");
    s.push_str(&format!("DIMENSIONS {} {} 1\n", g.nx + 1, g.ny + 1));
    s.push_str(&format!("ORIGIN {} {} 0\n", g.x0, g.y0));
    s.push_str(&format!("SPACING {} {} 1\n", g.dx, g.dy));
    s.push_str(&format!("CELL_DATA {}\n", g.nx * g.ny));
    for name in FIELD_NAMES {
        if !names.is_empty() && !names.contains(&name) {
            continue;
        }
        let Some(d) = f.fields.get(name) else {
            continue;
        };
        s.push_str(&format!("SCALARS {name} double 1\nLOOKUP_TABLE default\n"));
        for v in d {
            if v.is_nan() {
                s.push_str("nan\n");
            } else {
                s.push_str(&format!("{v:e}\n"));
            }
        }
    }
    if names.is_empty() || names.contains(&"velocity") {
        s.push_str("VECTORS velocity double\n");
        for k in 0..g.nx * g.ny {
            s.push_str(&format!("{:e} {:e} 0\n", f.fields.u[k], f.fields.v[k]));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_aligned_and_parsable() {
        let b = npy(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &[2, 3]);
        assert_eq!(&b[..6], b"\x93NUMPY");
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&b[10..10 + hlen]).unwrap();
        assert!(header.contains("'shape': (2, 3)"));
        assert!(header.ends_with('\n'));
        assert_eq!(b.len(), 10 + hlen + 48);
        assert_eq!(
            f64::from_le_bytes(b[10 + hlen..18 + hlen].try_into().unwrap()),
            1.0
        );
    }
}
