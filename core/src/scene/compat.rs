//! The compatibility table: which combinations of schemes, boundaries, solids, initial field
//! and reference the solver models (scheme x boundary x transfer x split).
//!
//! Every refusal that setup could make is a row here; [`Scene::validate`] checks them all, and
//! [`crate::grid::MacGrid::from_scene`] refuses with the same rows, so a scene that validates
//! always sets up. The fields' own ranges are in `validate`; the physical magnitudes in
//! [`super::magnitude`].

use super::{Boundary, P2gScheme, PressureSplit, Reference, Scene, Side, SolidsMethod};
use super::{G2pScheme, SurfaceP2g, TransferScheme, ViscousScheme, Vortex};

/// One rule of the gate: the field an error names, what the rule requires, and a scene that
/// breaks it.
#[derive(Debug, Clone, Copy)]
pub struct Rule {
    /// Stable identifier, e.g. `mps_closed_box`.
    pub id: &'static str,
    /// JSON pointer (RFC 6901) of the field an error names.
    pub pointer: &'static str,
    /// What the rule requires: the error message.
    pub message: &'static str,
    /// True when `scene` breaks the rule (false when a field it reads is itself out of its
    /// range: that field's own rule reports it).
    pub broken: fn(&Scene) -> bool,
    /// A scene (JSON) that breaks the rule: its test, and the example in the docs.
    pub example: &'static str,
}

impl Rule {
    /// The rule applied to `scene`: the error when it is broken.
    pub fn check(&self, scene: &Scene) -> Option<super::SceneError> {
        (self.broken)(scene).then(|| {
            let v = serde_json::to_value(scene).unwrap_or_default();
            let value = v.pointer(self.pointer).cloned().unwrap_or_default();
            super::err(self.pointer, self.message, value)
        })
    }
}

/// The grid is usable for cell-by-cell rules (the field rules report the rest).
fn cells_ok(s: &Scene) -> bool {
    s.grid.nx >= 2 && s.grid.ny >= 2 && s.grid.nx.saturating_mul(s.grid.ny) <= super::MAX_CELLS
}

fn periodic_alone(s: &Scene, side: Side, opposite: Side) -> bool {
    matches!(s.boundaries.get(side), Boundary::Periodic)
        && !matches!(s.boundaries.get(opposite), Boundary::Periodic)
}

fn has_slip(s: &Scene) -> bool {
    Side::ALL
        .iter()
        .any(|&o| matches!(s.boundaries.get(o), Boundary::Slip))
}

fn inflow_alone(s: &Scene, side: Side) -> bool {
    matches!(s.boundaries.get(side), Boundary::Inflow { .. })
        && !Side::ALL
            .iter()
            .any(|&o| matches!(s.boundaries.get(o), Boundary::Outflow))
}

fn odd_half_waves(s: &Scene, axis: usize) -> bool {
    let periodic = [s.boundaries.periodic_x(), s.boundaries.periodic_y()][axis];
    match s.initial.vortex {
        Some(Vortex::TaylorGreen { half_waves, .. }) => {
            let m = half_waves[axis];
            periodic && (1..=4096).contains(&m) && m % 2 != 0
        }
        None => false,
    }
}

/// Number of connected regions of fluid cells (4-neighbours, across periodic sides).
pub fn fluid_regions(s: &Scene) -> usize {
    let (nx, ny) = (s.grid.nx, s.grid.ny);
    let mut seen: Vec<bool> = (0..nx * ny)
        .map(|c| s.cell_is_solid(c % nx, c / nx))
        .collect();
    let (px, py) = (s.boundaries.periodic_x(), s.boundaries.periodic_y());
    let mut regions = 0;
    let mut stack = Vec::new();
    for start in 0..nx * ny {
        if seen[start] {
            continue;
        }
        regions += 1;
        seen[start] = true;
        stack.push(start);
        while let Some(c) = stack.pop() {
            let (i, j) = (c % nx, c / nx);
            let left = if i > 0 {
                Some(c - 1)
            } else {
                px.then(|| c + nx - 1)
            };
            let right = if i + 1 < nx {
                Some(c + 1)
            } else {
                px.then(|| c + 1 - nx)
            };
            let below = if j > 0 {
                Some(c - nx)
            } else {
                py.then(|| c + nx * (ny - 1))
            };
            let above = if j + 1 < ny {
                Some(c + nx)
            } else {
                py.then_some(i)
            };
            for n in [left, right, below, above].into_iter().flatten() {
                if !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
    }
    regions
}

const MPS_CLOSED: &str = r#"{"schemes": {"viscous": "mps", "transfer": "flip", "pressure_split": "end"},
  "solids": [{"x0": 0.0, "y0": 0.0, "x1": 0.5, "y1": 0.5}]}"#;

/// The compatibility rules, in the order they are checked.
pub const RULES: &[Rule] = &[
    Rule {
        id: "mps_flip_end",
        pointer: "/schemes/viscous",
        message: "mps is validated with transfer: flip and pressure_split: end only (cavity Re \
                  100 64²: 0.019 / 0.022 against Ghia; with apic + midpoint 0.027 / 0.113)",
        broken: |s| {
            s.schemes.viscous == ViscousScheme::Mps
                && (s.schemes.transfer != TransferScheme::Flip
                    || s.schemes.pressure_split != PressureSplit::End)
        },
        example: r#"{"schemes": {"viscous": "mps"}}"#,
    },
    Rule {
        id: "mps_closed_box",
        pointer: "/schemes/viscous",
        message: "`mps` models closed and periodic boxes only (no solids, inflow or outflow) \
                  in this build; use `grid_implicit` or `grid`",
        broken: |s| {
            s.schemes.viscous == ViscousScheme::Mps
                && (s.is_open() || (cells_ok(s) && s.has_solid_cells()))
        },
        example: MPS_CLOSED,
    },
    Rule {
        id: "rbf_mq_p2g_closed_box",
        pointer: "/schemes/p2g",
        message: "P2G `rbf_mq` models closed and periodic boxes only (no solids, inflow or \
                  outflow) in this build; use `kernel`",
        broken: |s| {
            s.schemes.p2g == P2gScheme::RbfMq
                && (s.is_open() || (cells_ok(s) && s.has_solid_cells()))
        },
        example: r#"{"schemes": {"p2g": "rbf_mq", "transfer": "flip"},
  "boundaries": {"left": {"type": "inflow", "velocity": 1.0}, "right": {"type": "outflow"}}}"#,
    },
    Rule {
        id: "mps_slip",
        pointer: "/schemes/viscous",
        message: "`mps` builds no-slip ghost particles only: free-slip walls (`slip`) need \
                  `grid_implicit` or `grid`",
        broken: |s| s.schemes.viscous == ViscousScheme::Mps && has_slip(s),
        example: r#"{"schemes": {"viscous": "mps", "transfer": "flip", "pressure_split": "end"},
  "boundaries": {"top": {"type": "slip"}}}"#,
    },
    Rule {
        id: "rbf_mq_p2g_slip",
        pointer: "/schemes/p2g",
        message: "P2G `rbf_mq` mirrors no-slip walls only: free-slip walls (`slip`) need \
                  `kernel`",
        broken: |s| s.schemes.p2g == P2gScheme::RbfMq && has_slip(s),
        example: r#"{"schemes": {"p2g": "rbf_mq", "transfer": "flip"},
  "boundaries": {"top": {"type": "slip"}}}"#,
    },
    Rule {
        id: "apic_kernel_bilinear",
        pointer: "/schemes/transfer",
        message: "apic needs p2g: kernel and g2p: bilinear (its affine part is the bilinear \
                  gradient); use transfer: flip with the other transfer schemes",
        broken: |s| {
            s.schemes.transfer == TransferScheme::Apic
                && (s.schemes.p2g != P2gScheme::Kernel || s.schemes.g2p != G2pScheme::Bilinear)
        },
        example: r#"{"schemes": {"g2p": "divfree"}}"#,
    },
    Rule {
        id: "semi_lagrangian_periodic",
        pointer: "/schemes/transfer",
        message: "transfer `semi_lagrangian` models doubly periodic boxes without solids in \
                  this build (its Catmull-Rom stencil has no wall or solid ghosts yet); use \
                  `apic`",
        broken: |s| {
            s.schemes.transfer == TransferScheme::SemiLagrangian
                && !(s.boundaries.periodic_x() && s.boundaries.periodic_y() && s.solids.is_empty())
        },
        example: r#"{"schemes": {"transfer": "semi_lagrangian"}}"#,
    },
    Rule {
        id: "semi_lagrangian_schemes",
        pointer: "/schemes/transfer",
        message: "transfer `semi_lagrangian` replaces the P2G scheme and moves the particles \
                  with the bilinear G2P velocity: it needs p2g: kernel, g2p: bilinear and \
                  flip: 0",
        broken: |s| {
            s.schemes.transfer == TransferScheme::SemiLagrangian
                && (s.schemes.p2g != P2gScheme::Kernel
                    || s.schemes.g2p != G2pScheme::Bilinear
                    || s.schemes.flip != 0.0)
        },
        example: r#"{"schemes": {"transfer": "semi_lagrangian", "flip": 0.5},
  "boundaries": {"left": {"type": "periodic"}, "right": {"type": "periodic"},
                 "top": {"type": "periodic"}, "bottom": {"type": "periodic"}}}"#,
    },
    Rule {
        id: "surface_p2g_mirrored",
        pointer: "/schemes/surface_p2g",
        message: "surface_p2g: mirrored sends images across the true surface of cut-cell \
                  solids: it needs solids, solids_method: cut and p2g: kernel (staircase \
                  solids have their own images across the cell edges)",
        broken: |s| {
            s.schemes.surface_p2g == SurfaceP2g::Mirrored
                && (s.solids.is_empty()
                    || s.solids_method != SolidsMethod::Cut
                    || s.schemes.p2g != P2gScheme::Kernel)
        },
        example: r#"{"schemes": {"surface_p2g": "mirrored"}}"#,
    },
    Rule {
        id: "periodic_pair_left",
        pointer: "/boundaries/left/type",
        message: "periodic on one side only: the opposite side must be periodic too",
        broken: |s| periodic_alone(s, Side::Left, Side::Right),
        example: r#"{"boundaries": {"left": {"type": "periodic"}}}"#,
    },
    Rule {
        id: "periodic_pair_right",
        pointer: "/boundaries/right/type",
        message: "periodic on one side only: the opposite side must be periodic too",
        broken: |s| periodic_alone(s, Side::Right, Side::Left),
        example: r#"{"boundaries": {"right": {"type": "periodic"}}}"#,
    },
    Rule {
        id: "periodic_pair_bottom",
        pointer: "/boundaries/bottom/type",
        message: "periodic on one side only: the opposite side must be periodic too",
        broken: |s| periodic_alone(s, Side::Bottom, Side::Top),
        example: r#"{"boundaries": {"bottom": {"type": "periodic"}}}"#,
    },
    Rule {
        id: "periodic_pair_top",
        pointer: "/boundaries/top/type",
        message: "periodic on one side only: the opposite side must be periodic too",
        broken: |s| periodic_alone(s, Side::Top, Side::Bottom),
        example: r#"{"boundaries": {"top": {"type": "periodic"}}}"#,
    },
    Rule {
        id: "inflow_outflow_left",
        pointer: "/boundaries/left/type",
        message: "an inflow needs an outflow somewhere: the volume entering must be able to leave",
        broken: |s| inflow_alone(s, Side::Left),
        example: r#"{"boundaries": {"left": {"type": "inflow", "velocity": 1.0}}}"#,
    },
    Rule {
        id: "inflow_outflow_right",
        pointer: "/boundaries/right/type",
        message: "an inflow needs an outflow somewhere: the volume entering must be able to leave",
        broken: |s| inflow_alone(s, Side::Right),
        example: r#"{"boundaries": {"right": {"type": "inflow", "velocity": 1.0}}}"#,
    },
    Rule {
        id: "inflow_outflow_bottom",
        pointer: "/boundaries/bottom/type",
        message: "an inflow needs an outflow somewhere: the volume entering must be able to leave",
        broken: |s| inflow_alone(s, Side::Bottom),
        example: r#"{"boundaries": {"bottom": {"type": "inflow", "velocity": 1.0}}}"#,
    },
    Rule {
        id: "inflow_outflow_top",
        pointer: "/boundaries/top/type",
        message: "an inflow needs an outflow somewhere: the volume entering must be able to leave",
        broken: |s| inflow_alone(s, Side::Top),
        example: r#"{"boundaries": {"top": {"type": "inflow", "velocity": 1.0}}}"#,
    },
    Rule {
        id: "taylor_green_periodic_x",
        pointer: "/initial/vortex/half_waves/0",
        message: "must be even on a periodic axis (a whole number of wavelengths)",
        broken: |s| odd_half_waves(s, 0),
        example: r#"{"initial": {"vortex": {"kind": "taylor_green", "half_waves": [1, 2]}},
  "boundaries": {"left": {"type": "periodic"}, "right": {"type": "periodic"}}}"#,
    },
    Rule {
        id: "taylor_green_periodic_y",
        pointer: "/initial/vortex/half_waves/1",
        message: "must be even on a periodic axis (a whole number of wavelengths)",
        broken: |s| odd_half_waves(s, 1),
        example: r#"{"initial": {"vortex": {"kind": "taylor_green", "half_waves": [2, 1]}},
  "boundaries": {"bottom": {"type": "periodic"}, "top": {"type": "periodic"}}}"#,
    },
    Rule {
        id: "reference_needs_inflow",
        pointer: "/output/reference/kind",
        message: "this reference needs an inflow boundary (its mean speed sets the scale)",
        broken: |s| {
            matches!(
                s.output.reference,
                Some(Reference::Channel | Reference::PoiseuilleOpen)
            ) && !Side::ALL
                .iter()
                .any(|&o| matches!(s.boundaries.get(o), Boundary::Inflow { .. }))
        },
        example: r#"{"output": {"reference": {"kind": "channel"}}}"#,
    },
    Rule {
        id: "step_reference_geometry",
        pointer: "/output/reference/kind",
        message: "a backward-facing step needs a solid at the lower-left corner or a left \
                  inflow span starting above the bottom",
        broken: |s| {
            matches!(
                s.output.reference,
                Some(Reference::BackwardFacingStep { .. })
            ) && crate::geometry::step::step_geometry(
                s.solids.iter().filter_map(|b| b.as_rectangle()),
                s.domain.height,
                match &s.boundaries.left {
                    Boundary::Inflow { from, .. } => *from,
                    _ => None,
                },
            )
            .is_none()
        },
        example: r#"{"output": {"reference": {"kind": "backward_facing_step"}}}"#,
    },
    Rule {
        id: "cut_cells_schemes",
        pointer: "/solids_method",
        message: "`cut` (docs/design/cut-cells.md) is built for the implicit viscous steps \
                  (`grid_implicit`, `crank_nicolson`: the explicit step would need \
                  dt <= theta h^2 / (2 nu) on a face cut at theta h), the `kernel` P2G and \
                  the `bilinear` G2P",
        broken: |s| {
            s.solids_method == SolidsMethod::Cut
                && (!matches!(
                    s.schemes.viscous,
                    ViscousScheme::GridImplicit | ViscousScheme::CrankNicolson
                ) || s.schemes.p2g != P2gScheme::Kernel
                    || s.schemes.g2p != G2pScheme::Bilinear)
        },
        example: r#"{"solids_method": "cut", "schemes": {"viscous": "grid"}}"#,
    },
    Rule {
        id: "dfg_cylinder_forces",
        pointer: "/output/forces",
        message: "the DFG cylinder reference reports cd and cl: it needs `output.forces` \
                  (`length`: the diameter, `velocity`: the mean inflow speed)",
        broken: |s| {
            matches!(s.output.reference, Some(Reference::DfgCylinder { .. }))
                && s.output.forces.is_none()
        },
        example: r#"{"output": {"reference": {"kind": "dfg_cylinder", "case": "2d1"}}}"#,
    },
    Rule {
        id: "fluid_left",
        pointer: "/solids",
        message: "the solids cover every cell: no fluid left",
        broken: |s| cells_ok(s) && !s.solids.is_empty() && fluid_regions(s) == 0,
        example: r#"{"grid": {"nx": 4, "ny": 4}, "solids": [{"x0": 0, "y0": 0, "x1": 1, "y1": 1}]}"#,
    },
    Rule {
        id: "fluid_connected",
        pointer: "/solids",
        message: "the fluid cells must form one connected region: a pocket cut off by solids \
                  has no pressure level of its own (the pressure operator is singular)",
        broken: |s| cells_ok(s) && !s.solids.is_empty() && fluid_regions(s) > 1,
        example: r#"{"grid": {"nx": 8, "ny": 8},
  "solids": [{"x0": 0.4, "y0": 0, "x1": 0.6, "y1": 1}]}"#,
    },
];

/// A rule table as a Markdown table (id, pointer, requirement, a scene that breaks it): the
/// form the docs show.
pub fn markdown(rules: &[Rule]) -> String {
    let mut out =
        String::from("| rule | pointer | requires | refused example |\n|---|---|---|---|\n");
    for r in rules {
        let example: String = r.example.split_whitespace().collect::<Vec<_>>().join(" ");
        out.push_str(&format!(
            "| `{}` | `{}` | {} | `{}` |\n",
            r.id,
            r.pointer,
            r.message.replace('|', "\\|"),
            example.replace('|', "\\|")
        ));
    }
    out
}

/// The errors of every compatibility rule `scene` breaks.
pub fn check(scene: &Scene) -> Vec<super::SceneError> {
    RULES.iter().filter_map(|r| r.check(scene)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fluid_regions_counts_across_periodic_sides() {
        let mut s: Scene = serde_json::from_str(
            r#"{"grid": {"nx": 8, "ny": 8}, "solids": [{"x0": 0.4, "y0": 0, "x1": 0.6, "y1": 1}]}"#,
        )
        .unwrap();
        assert_eq!(fluid_regions(&s), 2);
        s.boundaries.left = Boundary::Periodic;
        s.boundaries.right = Boundary::Periodic;
        assert_eq!(fluid_regions(&s), 1);
        s.solids.clear();
        assert_eq!(fluid_regions(&s), 1);
    }

    #[test]
    fn the_markdown_table_has_a_row_per_rule() {
        let t = markdown(RULES);
        assert_eq!(t.lines().count(), 2 + RULES.len());
        assert!(
            t.contains("| `mps_closed_box` | `/schemes/viscous` |"),
            "{t}"
        );
    }

    #[test]
    fn rule_ids_are_unique() {
        let mut ids: Vec<&str> = RULES.iter().map(|r| r.id).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), RULES.len());
    }
}
