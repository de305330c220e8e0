//! The rectangular computational domain and its periodic axes. Periodic wrapping and the minimum-image
//! convention live here and nowhere else.

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    /// The flow direction in the tunnel scenes.
    X,
    /// The transverse (or vertical) direction.
    Y,
}

/// Errors about positions and the domain.
#[derive(Debug, Error, PartialEq)]
pub enum DomainError {
    /// A particle left the domain along an axis that is not periodic. Nothing wraps it back, so the run
    /// cannot continue: usually a wall was penetrated or the run blew up.
    #[error(
        "particle {index} at ({x:.6}, {y:.6}) is outside the domain [{min_x}, {max_x}] x [{min_y}, {max_y}] \
         on the non-periodic {axis:?} axis"
    )]
    OutsideDomain {
        /// Particle index (storage order).
        index: usize,
        /// Position of the particle.
        x: f64,
        /// Position of the particle.
        y: f64,
        /// The axis along which it is outside.
        axis: Axis,
        /// Domain bounds.
        min_x: f64,
        /// Domain bounds.
        max_x: f64,
        /// Domain bounds.
        min_y: f64,
        /// Domain bounds.
        max_y: f64,
    },
    /// The domain has no extent, or a periodic length is not positive.
    #[error("domain [{min:?}, {max:?}] has no positive extent")]
    Empty {
        /// Lower corner.
        min: DVec2,
        /// Upper corner.
        max: DVec2,
    },
}

/// Axis-aligned rectangle `[min, max)` with any subset of its axes periodic.
///
/// On a periodic axis the length `max - min` is the period; particles are wrapped back into
/// `[min, max)` and pairs are measured with the minimum image.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Lower corner (m).
    pub min: DVec2,
    /// Upper corner (m).
    pub max: DVec2,
    /// Periodicity of the x and y axes.
    pub periodic: [bool; 2],
}

impl Domain {
    /// A domain, checked for positive extent.
    pub fn new(min: DVec2, max: DVec2, periodic: [bool; 2]) -> Result<Self, DomainError> {
        if !(max.x > min.x && max.y > min.y) {
            return Err(DomainError::Empty { min, max });
        }
        Ok(Self { min, max, periodic })
    }

    /// Extent along each axis (m): the periods on periodic axes.
    #[inline]
    pub fn size(&self) -> DVec2 {
        self.max - self.min
    }

    /// Brings a position back into `[min, max)` on the periodic axes; other axes are left alone.
    #[inline]
    pub fn wrap(&self, p: DVec2) -> DVec2 {
        let size = self.size();
        let mut q = p;
        if self.periodic[0] {
            q.x = self.min.x + (p.x - self.min.x).rem_euclid(size.x);
            // rem_euclid can return exactly `size` for tiny negative inputs through rounding.
            if q.x >= self.max.x {
                q.x = self.min.x;
            }
        }
        if self.periodic[1] {
            q.y = self.min.y + (p.y - self.min.y).rem_euclid(size.y);
            if q.y >= self.max.y {
                q.y = self.min.y;
            }
        }
        q
    }

    /// Minimum-image form of a displacement `d = r_j - r_i`: on each periodic axis the shortest of the
    /// periodic copies. Valid for displacements shorter than one period, which every pair of wrapped
    /// positions satisfies.
    #[inline]
    pub fn minimum_image(&self, d: DVec2) -> DVec2 {
        let size = self.size();
        let mut m = d;
        if self.periodic[0] {
            if m.x > 0.5 * size.x {
                m.x -= size.x;
            } else if m.x < -0.5 * size.x {
                m.x += size.x;
            }
        }
        if self.periodic[1] {
            if m.y > 0.5 * size.y {
                m.y -= size.y;
            } else if m.y < -0.5 * size.y {
                m.y += size.y;
            }
        }
        m
    }

    /// Displacement `r_j - r_i` between two wrapped positions under the minimum image.
    #[inline]
    pub fn displacement(&self, from: DVec2, to: DVec2) -> DVec2 {
        self.minimum_image(to - from)
    }

    /// Checks that a position lies inside the domain on every non-periodic axis.
    pub fn check_inside(&self, index: usize, p: DVec2) -> Result<(), DomainError> {
        let outside_x = !self.periodic[0] && !(self.min.x..=self.max.x).contains(&p.x);
        let outside_y = !self.periodic[1] && !(self.min.y..=self.max.y).contains(&p.y);
        if outside_x || outside_y {
            return Err(DomainError::OutsideDomain {
                index,
                x: p.x,
                y: p.y,
                axis: if outside_x { Axis::X } else { Axis::Y },
                min_x: self.min.x,
                max_x: self.max.x,
                min_y: self.min.y,
                max_y: self.max.y,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn periodic_x() -> Domain {
        Domain::new(DVec2::new(0.0, 0.0), DVec2::new(10.0, 2.0), [true, false]).unwrap()
    }

    #[test]
    fn wrap_brings_positions_back() {
        let d = periodic_x();
        assert_eq!(d.wrap(DVec2::new(10.5, 1.0)), DVec2::new(0.5, 1.0));
        assert_eq!(d.wrap(DVec2::new(-0.5, 1.0)), DVec2::new(9.5, 1.0));
        assert_eq!(d.wrap(DVec2::new(-1e-17, 1.0)).x, 0.0);
        // Non-periodic axis untouched.
        assert_eq!(d.wrap(DVec2::new(1.0, 3.0)).y, 3.0);
    }

    #[test]
    fn minimum_image_crosses_the_seam() {
        let d = periodic_x();
        let disp = d.displacement(DVec2::new(9.8, 1.0), DVec2::new(0.1, 1.0));
        assert!((disp.x - 0.3).abs() < 1e-12);
        let disp = d.displacement(DVec2::new(0.1, 0.0), DVec2::new(0.1, 1.9));
        assert!((disp.y - 1.9).abs() < 1e-12, "y is not periodic");
    }

    #[test]
    fn outside_on_a_wall_axis_is_an_error() {
        let d = periodic_x();
        assert!(d.check_inside(0, DVec2::new(50.0, 1.0)).is_ok());
        let e = d.check_inside(3, DVec2::new(1.0, 2.5)).unwrap_err();
        assert!(e.to_string().contains("particle 3"));
        assert!(d.check_inside(0, DVec2::new(1.0, f64::NAN)).is_err());
    }
}
