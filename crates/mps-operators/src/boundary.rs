//! Velocity that a wall or dummy particle presents to a fluid particle in the viscous term.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// How the velocity of wall and dummy particles enters the viscous Laplacian of a fluid neighbour.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum WallModel {
    /// The particle's own prescribed velocity (the standard MPS no-slip wall of Koshizuka et al.). The
    /// effective no-slip plane then sits near the wall-particle layer: first order in the wall position.
    #[default]
    NoSlip,
    /// No-slip with the fluid velocity extrapolated into the wall (Morris, Fox & Zhu 1997):
    /// `u_eff = u_i - beta (u_i - u_w)`, `beta = min(beta_max, 1 + d_w / d_i)`, with `d_w` the particle's
    /// depth below the surface and `d_i` the fluid particle's distance above it. Puts the no-slip plane on
    /// the nominal surface, half a spacing beyond the last fluid row.
    NoSlipMirror {
        /// Cap on `beta`. Default 6 = `1 + 2.5 / 0.5`, the exact linear extrapolation from the first fluid
        /// row to the deepest dummy row. Morris et al.'s SPH value 1.5 caps even the first wall row
        /// (`beta = 2`) and was measured to give a 7.4 % Poiseuille error at 20 particles across, against
        /// 1.0 % with 6.
        #[serde(default = "default_beta_max")]
        beta_max: f64,
    },
    /// Free slip: the tangential fluid velocity is mirrored unchanged and the normal component relative to
    /// the wall reversed, so the wall exerts no shear. Used on tunnel side walls so no boundary layer grows.
    FreeSlip,
}

/// Effective velocity of boundary particle `j` seen from fluid particle `i`.
///
/// `displacement = r_j - r_i`, `normal` and `depth` are those of `j` (outward normal into the fluid, depth
/// below the surface), `wall_velocity` its prescribed velocity and `fluid_velocity` that of `i`.
#[inline]
pub fn boundary_velocity(
    model: WallModel,
    fluid_velocity: DVec2,
    wall_velocity: DVec2,
    displacement: DVec2,
    normal: DVec2,
    depth: f64,
) -> DVec2 {
    match model {
        WallModel::NoSlip => wall_velocity,
        WallModel::NoSlipMirror { beta_max } => {
            // Height of the fluid particle above the wall surface, measured along the wall normal.
            let height = -displacement.dot(normal) - depth;
            let beta = if height > 0.0 { (1.0 + depth / height).min(beta_max) } else { beta_max };
            fluid_velocity - beta * (fluid_velocity - wall_velocity)
        }
        WallModel::FreeSlip => {
            let relative = fluid_velocity - wall_velocity;
            fluid_velocity - 2.0 * relative.dot(normal) * normal
        }
    }
}

fn default_beta_max() -> f64 {
    6.0
}
