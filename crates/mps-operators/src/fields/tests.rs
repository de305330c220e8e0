//! Operator identities on perfect lattices.

use super::*;
use crate::boundary::{MirrorHeight, WallModel, boundary_velocity};
use glam::DMat2;
use mps_core::{Domain, KernelRadii};

struct Lattice {
    positions: Vec<DVec2>,
    kinds: Vec<ParticleKind>,
    list: NeighbourList,
    constants: ReferenceConstants,
}

fn lattice(nx: usize, ny: usize, l0: f64, periodic: [bool; 2]) -> Lattice {
    let domain = Domain::new(DVec2::ZERO, DVec2::new(nx as f64 * l0, ny as f64 * l0), periodic).unwrap();
    let mut positions = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            positions.push(DVec2::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0));
        }
    }
    let constants = ReferenceConstants::from_lattice(l0, KernelRadii::default());
    let mut list = NeighbourList::new(domain, constants.max_radius(), 0.1 * l0).unwrap();
    list.build(&positions).unwrap();
    let kinds = vec![ParticleKind::Fluid; positions.len()];
    Lattice { positions, kinds, list, constants }
}

impl Lattice {
    fn ops(&self) -> Operators<'_> {
        Operators::new(&self.positions, &self.kinds, &self.list, &self.constants)
    }
    /// Interior particles: at least `margin` from every non-periodic edge.
    fn interior(&self, margin: f64) -> Vec<usize> {
        let d = self.list.domain();
        (0..self.positions.len())
            .filter(|&i| {
                let p = self.positions[i];
                (d.periodic[0] || (p.x - d.min.x > margin && d.max.x - p.x > margin))
                    && (d.periodic[1] || (p.y - d.min.y > margin && d.max.y - p.y > margin))
            })
            .collect()
    }
}

#[test]
fn number_density_is_the_reference_everywhere_on_a_periodic_lattice() {
    let l = lattice(20, 12, 0.05, [true, true]);
    let mut n = vec![0.0; l.positions.len()];
    l.ops().number_density(&mut n);
    for (i, &v) in n.iter().enumerate() {
        // Exact lattice sum: only round-off separates the two.
        assert!((v - l.constants.number_density).abs() < 1e-12, "particle {i}: {v}");
    }
}

#[test]
fn laplacian_of_r_squared_is_2d_on_the_lattice() {
    // On the lattice, sum (|r_j|^2 - |r_i|^2) w = sum |r_ij|^2 w = n0 lambda by symmetry, so Eq. 6 with the
    // lattice lambda gives exactly 2d = 4.
    let l = lattice(24, 24, 0.1, [false, false]);
    let field: Vec<f64> = l.positions.iter().map(|p| p.length_squared()).collect();
    let mut lap = vec![0.0; field.len()];
    l.ops().laplacian(&field, &mut lap);
    for i in l.interior(3.2 * 0.1) {
        assert!((lap[i] - 4.0).abs() < 1e-9, "particle {i}: {}", lap[i]);
    }
}

#[test]
fn gradient_of_a_linear_field_is_exact() {
    // sum r_ij (x) r_ij w / r^2 = (n0/d) I on a square lattice, so Eq. 5 reproduces a linear field exactly.
    let l = lattice(24, 24, 0.1, [false, false]);
    let a = DVec2::new(2.5, -1.25);
    let field: Vec<f64> = l.positions.iter().map(|p| a.dot(*p) + 7.0).collect();
    let mut g = vec![DVec2::ZERO; field.len()];
    l.ops().gradient(&field, &mut g);
    for i in l.interior(2.2 * 0.1) {
        assert!((g[i] - a).length() < 1e-10, "particle {i}: {:?}", g[i]);
    }
    let velocity: Vec<DVec2> = l.positions.iter().map(|p| DVec2::new(3.0 * p.x, -0.5 * p.y)).collect();
    let mut div = vec![0.0; velocity.len()];
    let n = velocity.len();
    let (body, normal, depth) = (vec![0; n], vec![DVec2::ZERO; n], vec![0.0; n]);
    let boundary = Boundary { body: &body, normal: &normal, depth: &depth, models: &[] };
    l.ops().divergence(&velocity, &boundary, &mut div);
    for i in l.interior(2.2 * 0.1) {
        assert!((div[i] - 2.5).abs() < 1e-10, "particle {i}: {}", div[i]);
    }
}

#[test]
fn divergence_next_to_a_free_slip_wall_sees_only_the_normal_flow() {
    // A free-slip wall row (two dummy rows below it) under fluid rows shifted by 0.37 l0 along the wall, all
    // fluid moving uniformly: a uniform stream is divergence-free, but read with the raw wall velocity the
    // wall particles see fluid arriving on one side and leaving on the other in unequal measure, because
    // the shifted rows do not sit symmetrically about them. That lattice artefact is what the mixed source
    // turned into a drag on free-slip tunnel walls; the normal projection removes it exactly, and keeps a
    // flow into the wall as compression.
    let l0 = 0.1;
    let mut l = lattice(24, 24, l0, [true, false]);
    let n = l.positions.len();
    let (mut body, mut normal) = (vec![0u32; n], vec![DVec2::ZERO; n]);
    for k in 0..n {
        let row = k / 24;
        if row < 3 {
            l.kinds[k] = if row == 2 { ParticleKind::Wall } else { ParticleKind::Dummy };
            body[k] = 1;
            normal[k] = DVec2::Y;
        } else {
            l.positions[k].x = (l.positions[k].x + 0.37 * l0) % (24.0 * l0);
        }
    }
    l.list.build(&l.positions).unwrap();
    let depth = vec![0.0; n];
    let near_wall: Vec<usize> = (2 * 24..6 * 24).collect();
    let divergence = |models: &[WallModel], stream: DVec2| {
        let velocity: Vec<DVec2> =
            (0..n).map(|k| if l.kinds[k] == ParticleKind::Fluid { stream } else { DVec2::ZERO }).collect();
        let boundary = Boundary { body: &body, normal: &normal, depth: &depth, models };
        let mut div = vec![0.0; n];
        l.ops().divergence(&velocity, &boundary, &mut div);
        div
    };
    let free_slip = [WallModel::NoSlip, WallModel::FreeSlip];
    let sliding = divergence(&free_slip, DVec2::new(3.0, 0.0));
    for &k in &near_wall {
        assert!(sliding[k].abs() < 1e-10, "particle {k} (row {}): {}", k / 24, sliding[k]);
    }
    let raw = divergence(&[WallModel::NoSlip, WallModel::NoSlip], DVec2::new(3.0, 0.0));
    let worst = near_wall.iter().map(|&k| raw[k].abs()).fold(0.0, f64::max);
    assert!(worst > 0.1, "the raw wall velocity should show the sliding artefact, worst {worst} 1/s");
    let inflow = divergence(&free_slip, DVec2::new(3.0, -0.5));
    for (k, d) in inflow.iter().enumerate().take(3 * 24).skip(2 * 24) {
        assert!(*d < -0.1, "wall particle {k}: a flow into the wall reads {d}");
    }
}

#[test]
fn corrected_gradients_are_exact_for_linear_fields_on_a_disordered_arrangement() {
    // Perturb the lattice by up to 0.2 l0 (a deterministic pattern): the plain Eq. 5 gradient of a linear
    // field is then off by tens of per cent, the corrected one exact to round-off, for the pressure form and
    // the velocity-gradient tensor alike.
    let l0 = 0.1;
    let mut l = lattice(24, 24, l0, [false, false]);
    for (k, p) in l.positions.iter_mut().enumerate() {
        let s = (k as f64 * 0.618_034).fract() * std::f64::consts::TAU;
        *p += 0.2 * l0 * DVec2::new(s.cos(), (1.7 * s).sin());
    }
    l.list.build(&l.positions).unwrap();
    let a = DVec2::new(2.5, -1.25);
    let p: Vec<f64> = l.positions.iter().map(|x| a.dot(*x) + 7.0).collect();
    let min = vec![0.0; p.len()];
    let mut g = vec![DVec2::ZERO; p.len()];
    let inner = l.interior(2.3 * l0);
    l.ops().pressure_gradient(&p, &min, GradientForm::Difference, false, &mut g);
    let plain = inner.iter().map(|&i| (g[i] - a).length()).fold(0.0, f64::max);
    assert!(plain > 0.05 * a.length(), "plain gradient unexpectedly exact: {plain}");
    l.ops().pressure_gradient(&p, &min, GradientForm::Difference, true, &mut g);
    for &i in &inner {
        assert!((g[i] - a).length() < 1e-9, "particle {i}: {:?}", g[i]);
    }
    let m = DMat2::from_cols(DVec2::new(0.5, -2.0), DVec2::new(3.0, 0.25));
    let u: Vec<DVec2> = l.positions.iter().map(|x| m * *x).collect();
    let mut grad = vec![DMat2::ZERO; u.len()];
    l.ops().velocity_gradient(&u, true, &mut grad);
    for &i in &inner {
        assert!(grad[i].abs_diff_eq(m, 1e-9), "particle {i}: {:?}", grad[i]);
    }
}

#[test]
fn shifting_vanishes_on_the_lattice_and_pushes_away_from_a_crowded_neighbour() {
    let l0 = 0.1;
    let mut l = lattice(12, 12, l0, [true, true]);
    let mut s = vec![DVec2::ZERO; l.positions.len()];
    l.ops().shifting_direction(&mut s);
    assert!(s.iter().all(|v| v.length() < 1e-9));
    // Move particle k towards its right neighbour: it must be pushed back left, the neighbour right.
    let k = 5 * 12 + 5;
    l.positions[k].x += 0.3 * l0;
    l.list.build(&l.positions).unwrap();
    l.ops().shifting_direction(&mut s);
    assert!(s[k].x < 0.0 && s[k].y.abs() < 1e-9, "{:?}", s[k]);
    assert!(s[k + 1].x > 0.0, "{:?}", s[k + 1]);
}

#[test]
fn vorticity_of_linear_flows_is_exact() {
    // Same lattice identity as the gradient: a linear velocity field has its curl reproduced exactly.
    // Solid-body rotation u = omega (-y, x) has vorticity 2 omega; pure shear u = (s y, 0) has -s.
    let l = lattice(24, 24, 0.1, [false, false]);
    for (velocity, expected) in [
        (l.positions.iter().map(|p| 1.5 * DVec2::new(-p.y, p.x)).collect::<Vec<_>>(), 3.0),
        (l.positions.iter().map(|p| DVec2::new(4.0 * p.y, 0.0)).collect(), -4.0),
    ] {
        let mut w = vec![0.0; velocity.len()];
        let n = velocity.len();
        let (body, normal, depth) = (vec![0; n], vec![DVec2::ZERO; n], vec![0.0; n]);
        let boundary = Boundary { body: &body, normal: &normal, depth: &depth, models: &[] };
        l.ops().vorticity(&velocity, &boundary, &mut w);
        for i in l.interior(2.2 * 0.1) {
            assert!((w[i] - expected).abs() < 1e-10, "particle {i}: {} against {expected}", w[i]);
        }
    }
}

#[test]
fn periodic_laplacian_of_a_sine_wave_converges() {
    // -k^2 sin(k y): the lattice Laplacian's error is O((k l0)^2); at k l0 = 2 pi / 40 a relative error below
    // 2 % (the measured value is about 0.3 %) shows the seam rows are treated like every other row.
    let n = 40;
    let l0 = 1.0 / n as f64;
    let l = lattice(n, n, l0, [true, true]);
    let k = 2.0 * std::f64::consts::PI;
    let field: Vec<f64> = l.positions.iter().map(|p| (k * p.y).sin()).collect();
    let mut lap = vec![0.0; field.len()];
    l.ops().laplacian(&field, &mut lap);
    let mut worst: f64 = 0.0;
    for (i, p) in l.positions.iter().enumerate() {
        let exact = -k * k * (k * p.y).sin();
        worst = worst.max((lap[i] - exact).abs() / (k * k));
    }
    assert!(worst < 0.02, "relative error {worst}");
}

#[test]
fn minimum_pressure_gradient_of_a_linear_pressure_points_up_the_slope() {
    let l = lattice(24, 24, 0.1, [false, false]);
    let slope = DVec2::new(0.0, -9810.0);
    let p: Vec<f64> = l.positions.iter().map(|q| slope.dot(*q) + 1e5).collect();
    let mut min = vec![0.0; p.len()];
    l.ops().minimum_pressure(&p, &mut min);
    let mut g = vec![DVec2::ZERO; p.len()];
    l.ops().pressure_gradient(&p, &min, GradientForm::Difference, false, &mut g);
    for i in l.interior(2.2 * 0.1) {
        assert!((g[i] - slope).length() < 1e-6 * slope.length());
    }
    l.ops().pressure_gradient(&p, &min, GradientForm::MinimumPressure, false, &mut g);
    // The minimum form adds a repulsive, isotropic part that cancels on the full lattice, so in the
    // interior it equals the plain difference form.
    for i in l.interior(2.2 * 0.1) {
        assert!((g[i] - slope).length() < 1e-6 * slope.length(), "{:?}", g[i]);
    }
}

#[test]
fn wall_models_mirror_as_documented() {
    let normal = DVec2::Y;
    let fluid = DVec2::new(2.0, 0.5);
    // Fluid particle 0.5 above the surface, wall particle 0.5 below: displacement -1.0 along y.
    let disp = DVec2::new(0.0, -1.0);
    assert_eq!(
        boundary_velocity(WallModel::NoSlip, fluid, DVec2::ZERO, disp, normal, 0.5, None),
        DVec2::ZERO
    );
    let mirrored = boundary_velocity(
        WallModel::NoSlipMirror { beta_max: 1.5, height: MirrorHeight::PairPlane },
        fluid,
        DVec2::ZERO,
        disp,
        normal,
        0.5,
        None,
    );
    // beta = 1 + 0.5/0.5 = 2, capped at 1.5: u_eff = u - 1.5 u = -0.5 u.
    assert!((mirrored - (-0.5) * fluid).length() < 1e-14);
    let slip = boundary_velocity(WallModel::FreeSlip, fluid, DVec2::ZERO, disp, normal, 0.5, None);
    assert!((slip - DVec2::new(2.0, -0.5)).length() < 1e-14);
}

/// A flat wall across a lattice periodic along it (spacing 0.1: two dummy rows, one wall row, fluid above)
/// under the linear pressure `slope . r + offset`: the exact field, the field as solved (pressure unknowns
/// only, the dummies 0) and the first two fluid rows.
struct FlatWall {
    lattice: Lattice,
    exact: Vec<f64>,
    solved: Vec<f64>,
    first_rows: Vec<usize>,
}

fn flat_wall(slope: DVec2, offset: f64) -> FlatWall {
    let l0 = 0.1;
    let mut l = lattice(24, 16, l0, [true, false]);
    let row = |p: DVec2| (p.y / l0 - 0.5).round() as usize;
    for (k, p) in l.kinds.iter_mut().zip(&l.positions) {
        *k = match row(*p) {
            0 | 1 => ParticleKind::Dummy,
            2 => ParticleKind::Wall,
            _ => ParticleKind::Fluid,
        };
    }
    let exact: Vec<f64> = l.positions.iter().map(|q| slope.dot(*q) + offset).collect();
    let solved = exact.iter().zip(&l.kinds).map(|(&p, k)| if k.has_pressure() { p } else { 0.0 }).collect();
    let first_rows = (0..l.positions.len()).filter(|&i| matches!(row(l.positions[i]), 3 | 4)).collect();
    FlatWall { lattice: l, exact, solved, first_rows }
}

/// Hydrostatic pressure over a flat wall (two dummy rows, one wall row, fluid above): the exact gradient is
/// rho g everywhere. The first fluid row reaches the first dummy row (at 2 l0, weight 0.05 with the 2.1 l0
/// radius), so with dummies left out (the paper) its gradient misses those pairs: 1.5 % low. With the
/// extrapolated dummy pressure, which is exact for a hydrostatic field, the lattice sum is whole again and
/// the gradient exact to round-off.
#[test]
fn extrapolated_dummy_pressure_makes_the_hydrostatic_gradient_exact_at_the_wall() {
    let (density, g) = (1000.0, DVec2::new(0.0, -9.81));
    let slope = density * g;
    let FlatWall { lattice: l, exact, solved, first_rows } = flat_wall(slope, 1e5);
    let mut min = vec![0.0; solved.len()];
    let mut grad = vec![DVec2::ZERO; solved.len()];
    let worst = |grad: &[DVec2]| first_rows.iter().map(|&i| (grad[i] - slope).length()).fold(0.0, f64::max);

    let paper = l.ops();
    paper.minimum_pressure(&solved, &mut min);
    paper.pressure_gradient(&solved, &min, GradientForm::Difference, false, &mut grad);
    let without = worst(&grad);
    assert!(without > 0.01 * slope.length(), "dummies left out, error only {without}");

    let ops = l.ops().with_dummy_pressure(true);
    let mut extrapolated = vec![0.0; solved.len()];
    ops.dummy_pressure(&solved, density, g, |_| DVec2::ZERO, &mut extrapolated);
    for (i, (&p, &e)) in extrapolated.iter().zip(&exact).enumerate() {
        assert!((p - e).abs() < 1e-9 * e, "particle {i} ({:?}): {p} vs {e}", l.kinds[i]);
    }
    for form in [GradientForm::Difference, GradientForm::MinimumPressure] {
        ops.minimum_pressure(&extrapolated, &mut min);
        ops.pressure_gradient(&extrapolated, &min, form, false, &mut grad);
        let with = worst(&grad);
        assert!(with < 1e-6 * slope.length(), "{form:?}: error {with}");
    }
}

/// A wall accelerating at `a` through fluid that moves with it (no gravity): the momentum equation gives the
/// pressure `P = P0 - rho a . r`, the field of gravity `-a` in the wall's frame. The dummies' pressure
/// extrapolated with their wall's acceleration is that field to round-off, and the gradient at the first
/// fluid rows is exact; extrapolated as for a wall at rest each dummy gets the mean of its neighbours'
/// pressure instead (off by `rho |a|` times their mean distance, 1-2 spacings), and the first rows'
/// gradient is 0.8 % off (the dummy pairs' share of the lattice sum; 0.5 % is the test's floor).
#[test]
fn dummies_of_an_accelerating_wall_carry_the_pressure_of_its_acceleration() {
    // A vibrating body's wall: 5.7 m/s^2 is A (2 pi f)^2 at A = 0.4 m, f = 0.6 Hz; normal to the wall, as
    // the lattice is periodic along it (a linear field along it would jump at the seam).
    let (density, a) = (1000.0, DVec2::new(0.0, 5.7));
    let slope = -density * a;
    let FlatWall { lattice: l, exact, solved, first_rows } = flat_wall(slope, 1e4);
    let ops = l.ops().with_dummy_pressure(true);
    let kinds = l.kinds.clone();
    let moving = |i: usize| if kinds[i] == ParticleKind::Fluid { DVec2::ZERO } else { a };
    let (mut min, mut grad) = (vec![0.0; solved.len()], vec![DVec2::ZERO; solved.len()]);
    let mut worst = |p: &[f64]| {
        ops.minimum_pressure(p, &mut min);
        ops.pressure_gradient(p, &min, GradientForm::Difference, false, &mut grad);
        first_rows.iter().map(|&i| (grad[i] - slope).length()).fold(0.0, f64::max)
    };

    let mut extrapolated = vec![0.0; solved.len()];
    ops.dummy_pressure(&solved, density, DVec2::ZERO, moving, &mut extrapolated);
    for (i, (&p, &e)) in extrapolated.iter().zip(&exact).enumerate() {
        assert!((p - e).abs() < 1e-9 * e.abs().max(1e4), "particle {i} ({:?}): {p} vs {e}", l.kinds[i]);
    }
    let with = worst(&extrapolated);
    assert!(with < 1e-6 * slope.length(), "with the wall's acceleration: error {with}");

    let mut at_rest = vec![0.0; solved.len()];
    ops.dummy_pressure(&solved, density, DVec2::ZERO, |_| DVec2::ZERO, &mut at_rest);
    let without = worst(&at_rest);
    assert!(without > 0.005 * slope.length(), "as a wall at rest, error only {without}");
}

#[test]
fn the_fused_minimum_and_gradient_give_the_bits_of_the_two_walks() {
    // A jittered lattice with walls and dummies (kinds by row) and a non-linear pressure, 2,000 particles
    // (more than one chunk of the fused walk), plain and corrected, dummies carrying pressure or not.
    let mut l = lattice(50, 40, 0.1, [true, false]);
    for (k, p) in l.positions.iter_mut().enumerate() {
        *p += 0.02 * DVec2::new((1.7 * k as f64).sin(), (0.9 * k as f64).cos());
        p.y = p.y.clamp(0.0, 4.0);
    }
    l.list.build(&l.positions).unwrap();
    l.kinds = (0..l.positions.len())
        .map(|k| match k / 50 {
            0 | 1 => ParticleKind::Dummy,
            2 => ParticleKind::Wall,
            _ => ParticleKind::Fluid,
        })
        .collect();
    let p: Vec<f64> = l.positions.iter().map(|q| 1e3 * (3.0 * q.x).sin() + 50.0 * q.y * q.y).collect();
    let bits = |v: &[DVec2]| v.iter().map(|g| [g.x.to_bits(), g.y.to_bits()]).collect::<Vec<_>>();
    for (dummies, corrected) in [(false, false), (false, true), (true, true)] {
        let ops = l.ops().with_dummy_pressure(dummies);
        let (mut min, mut grad) = (vec![0.0; p.len()], vec![DVec2::ZERO; p.len()]);
        ops.minimum_pressure(&p, &mut min);
        ops.pressure_gradient(&p, &min, GradientForm::MinimumPressure, corrected, &mut grad);
        let (mut fused_min, mut fused_grad) = (vec![1.0; p.len()], vec![DVec2::ONE; p.len()]);
        ops.minimum_pressure_and_gradient(&p, corrected, &mut fused_min, &mut fused_grad);
        assert!(grad.iter().any(|g| *g != DVec2::ZERO));
        let to_bits = |v: &[f64]| v.iter().map(|m| m.to_bits()).collect::<Vec<_>>();
        assert_eq!(to_bits(&fused_min), to_bits(&min), "dummies {dummies}, corrected {corrected}");
        assert_eq!(bits(&fused_grad), bits(&grad), "dummies {dummies}, corrected {corrected}");
    }
}

/// A circle of radius `radius` (in l0 = 1) laid as the rings construction lays it: a wall ring half a
/// spacing inside, dummy rings at 1.5 and 2.5, each with round(2 pi r) particles, and fluid rings at 0.5,
/// 1.5, 2.5 and 3.5 outside, in an open domain; body id 1, radial normals, depths below r = radius.
fn rings(radius: f64) -> (Lattice, Vec<u32>, Vec<DVec2>, Vec<f64>) {
    let l0 = 1.0;
    let (mut positions, mut kinds, mut body, mut normal, mut depth) =
        (vec![], vec![], vec![], vec![], vec![]);
    for offset in [-2.5f64, -1.5, -0.5, 0.5, 1.5, 2.5, 3.5] {
        let r = radius + offset * l0;
        let n = (2.0 * std::f64::consts::PI * r / l0).round() as usize;
        for k in 0..n {
            let e = DVec2::from_angle(2.0 * std::f64::consts::PI * k as f64 / n as f64);
            positions.push(radius * 4.0 * DVec2::ONE + r * e);
            kinds.push(match offset {
                o if o > 0.0 => ParticleKind::Fluid,
                -0.5 => ParticleKind::Wall,
                _ => ParticleKind::Dummy,
            });
            body.push(if offset > 0.0 { 0 } else { 1 });
            normal.push(if offset > 0.0 { DVec2::ZERO } else { e });
            depth.push(if offset > 0.0 { 0.0 } else { -offset * l0 });
        }
    }
    let domain = Domain::new(DVec2::ZERO, DVec2::splat(radius * 8.0), [false, false]).unwrap();
    let constants = ReferenceConstants::from_lattice(l0, KernelRadii::default());
    let mut list = NeighbourList::new(domain, constants.max_radius(), 0.0).unwrap();
    list.build(&positions).unwrap();
    (Lattice { positions, kinds, list, constants }, body, normal, depth)
}

#[test]
fn the_nearest_surface_height_follows_a_curved_wall_where_the_pair_plane_overshoots() {
    // On a convex body the tangent plane of an oblique pair passes outside the surface, so the pair-plane
    // height is too small and the mirror's beta = 1 + d_w / d_i too large. The quantity the viscous term
    // sees is the wall weighting sum_j w_ij beta_ij of a first-row fluid particle; its exact value uses
    // the particle's true height d_i = |x_i - c| - R (the Morris extrapolation along the wall distance).
    // At R = 5 l0 (D/dp 10) the pair planes overshoot it by about 29 %, at R = 10 l0 by about 9 %; the
    // nearest surface point's plane is off by the chord's sagitta, (R + d_i)(1 - cos(pi / N_wall)) for the
    // N_wall wall particles, i.e. at most 0.03 l0 in d_i at R = 5: a few per cent in the weighting.
    let cap = 6.0;
    for (radius, plane_excess_at_least) in [(5.0, 0.2), (10.0, 0.06)] {
        let (l, body, normal, depth) = rings(radius);
        let centre = DVec2::splat(radius * 4.0);
        let weighting = |height: MirrorHeight| {
            let models = [WallModel::NoSlip, WallModel::NoSlipMirror { beta_max: cap, height }];
            let boundary = Boundary { body: &body, normal: &normal, depth: &depth, models: &models };
            let ops = l.ops();
            let re = l.constants.laplacian_radius;
            let first_row: Vec<usize> = (0..l.positions.len())
                .filter(|&i| {
                    l.kinds[i] == ParticleKind::Fluid && (l.positions[i] - centre).length() < radius + 1.0
                })
                .collect();
            let mut worst: f64 = 0.0;
            let mut mean = 0.0;
            for &i in &first_row {
                let true_height = (l.positions[i] - centre).length() - radius;
                let foot = ops.surface_foot(i, &boundary);
                if height == MirrorHeight::NearestSurface {
                    let f = foot.expect("a first-row particle has a foot");
                    let sagitta = (radius + 0.5)
                        * (1.0
                            - (std::f64::consts::PI / (2.0 * std::f64::consts::PI * (radius - 0.5)).round())
                                .cos());
                    assert!(
                        f.height <= true_height + 1e-12 && f.height >= true_height - sagitta - 1e-12,
                        "{} against {true_height}",
                        f.height
                    );
                } else {
                    assert!(foot.is_none(), "the pair plane needs no foot");
                }
                let (mut sum, mut sum_exact) = (0.0, 0.0);
                for nb in ops.neighbours.neighbours(i, ops.positions, re) {
                    if l.kinds[nb.j] == ParticleKind::Fluid {
                        continue;
                    }
                    // With u_w = 0 the effective velocity is (1 - beta) u_i: read beta back.
                    let u = boundary.velocity_seen_by(nb.j, DVec2::X, DVec2::ZERO, nb.displacement, foot);
                    let w = weight(nb.distance, re);
                    sum += w * (1.0 - u.x);
                    sum_exact += w * (1.0 + depth[nb.j] / true_height).min(cap);
                }
                let ratio = sum / sum_exact;
                worst = worst.max((ratio - 1.0).abs());
                mean += ratio / first_row.len() as f64;
            }
            (mean, worst)
        };
        let (plane, _) = weighting(MirrorHeight::PairPlane);
        let (nearest, worst) = weighting(MirrorHeight::NearestSurface);
        assert!(
            plane - 1.0 > plane_excess_at_least,
            "R = {radius}: the pair plane's weighting is only {plane}"
        );
        assert!(
            worst < 0.05,
            "R = {radius}: the nearest surface's weighting is off by {worst} (mean {nearest})"
        );
    }
}

#[test]
fn the_nearest_surface_height_is_the_pair_plane_on_a_flat_wall_and_at_a_corner_face() {
    // A flat no-slip wall: every surface point has the same plane, so both rules give the same Laplacian up
    // to the rounding of the heights (measured from another particle of the same plane). At a corner (a
    // second wall whose normal is 90 degrees off) the other face's pairs keep their own planes.
    let l0 = 0.1;
    let mut l = lattice(20, 20, l0, [false, false]);
    let n = l.positions.len();
    let (mut body, mut normal, mut depth) = (vec![0u32; n], vec![DVec2::ZERO; n], vec![0.0; n]);
    for k in 0..n {
        let (col, row) = (k % 20, k / 20);
        if row < 3 {
            l.kinds[k] = if row == 2 { ParticleKind::Wall } else { ParticleKind::Dummy };
            (body[k], normal[k], depth[k]) = (1, DVec2::Y, (2.5 - row as f64) * l0);
        } else if col < 3 {
            l.kinds[k] = if col == 2 { ParticleKind::Wall } else { ParticleKind::Dummy };
            (body[k], normal[k], depth[k]) = (1, DVec2::X, (2.5 - col as f64) * l0);
        }
    }
    l.list.build(&l.positions).unwrap();
    let velocity: Vec<DVec2> =
        l.positions.iter().map(|p| DVec2::new(p.y * p.y + 0.3 * p.x, p.x - p.y)).collect();
    let laplacian = |height: MirrorHeight| {
        let models = [WallModel::NoSlip, WallModel::NoSlipMirror { beta_max: 6.0, height }];
        let boundary = Boundary { body: &body, normal: &normal, depth: &depth, models: &models };
        let mut out = vec![DVec2::ZERO; n];
        l.ops().velocity_laplacian(&velocity, &boundary, &mut out);
        out
    };
    let (plane, nearest) = (laplacian(MirrorHeight::PairPlane), laplacian(MirrorHeight::NearestSurface));
    let mut compared = 0;
    for k in 0..n {
        if l.kinds[k] == ParticleKind::Fluid && l.positions[k].x > 0.65 {
            // Away from the corner only the flat floor is in reach.
            assert!((plane[k] - nearest[k]).length() < 1e-12 * plane[k].length().max(1.0), "particle {k}");
            compared += 1;
        }
    }
    assert!(compared > 100);
    // Next to the corner the two faces are both in reach; each face's pairs are measured from that face.
    let corner = (0..n)
        .find(|&k| {
            l.kinds[k] == ParticleKind::Fluid && (l.positions[k] - DVec2::new(0.35, 0.55)).length() < 1e-9
        })
        .unwrap();
    assert!((plane[corner] - nearest[corner]).length() < 1e-12 * plane[corner].length().max(1.0));
}

/// The fused walk of the assembly gives both fields to the bit: over a free-slip wall (whose pairs take the
/// normal projection) and a no-slip one, on a disordered arrangement with a non-uniform velocity, dummies
/// included (number density only).
#[test]
fn number_density_and_divergence_in_one_walk_are_the_two_walks() {
    let l0 = 0.1;
    let mut l = lattice(24, 24, l0, [true, false]);
    let n = l.positions.len();
    let (mut body, mut normal) = (vec![mps_core::NO_BODY; n], vec![DVec2::ZERO; n]);
    for k in 0..n {
        let row = k / 24;
        if !(3..=20).contains(&row) {
            let wall = row == 2 || row == 21;
            l.kinds[k] = if wall { ParticleKind::Wall } else { ParticleKind::Dummy };
            body[k] = u32::from(row > 20);
            normal[k] = if row < 3 { DVec2::Y } else { -DVec2::Y };
        } else {
            let a = k as f64;
            l.positions[k] += 0.2 * l0 * DVec2::new((0.7 * a).sin(), (1.3 * a).cos());
        }
    }
    l.list.build(&l.positions).unwrap();
    let depth = vec![0.5 * l0; n];
    let velocity: Vec<DVec2> = l.positions.iter().map(|p| DVec2::new(p.y * p.y, (3.0 * p.x).sin())).collect();
    let models = [WallModel::FreeSlip, WallModel::NoSlip];
    let boundary = Boundary { body: &body, normal: &normal, depth: &depth, models: &models };
    let (mut density, mut divergence) = (vec![0.0; n], vec![0.0; n]);
    l.ops().number_density(&mut density);
    l.ops().divergence(&velocity, &boundary, &mut divergence);
    let (mut fused_density, mut fused_divergence) = (vec![1.0; n], vec![1.0; n]);
    l.ops().number_density_and_divergence(&velocity, &boundary, &mut fused_density, &mut fused_divergence);
    for k in 0..n {
        assert_eq!(density[k].to_bits(), fused_density[k].to_bits(), "number density of particle {k}");
        assert_eq!(divergence[k].to_bits(), fused_divergence[k].to_bits(), "divergence of particle {k}");
    }
    assert!(divergence.iter().any(|d| d.abs() > 1e-3), "a divergence-free field compares nothing");
}
