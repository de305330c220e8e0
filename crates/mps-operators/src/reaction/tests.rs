use super::*;
use crate::{MirrorHeight, WallModel};
use mps_core::{Domain, KernelRadii, ReferenceConstants};
use mps_neighbours::NeighbourList;

/// A periodic channel: four boundary rows below (body 0: rows 0-2 dummy, row 3 wall) and above (body 1),
/// fluid between, every fluid particle nudged off the lattice so that no pair sum vanishes by symmetry.
struct Channel {
    x: Vec<DVec2>,
    kind: Vec<ParticleKind>,
    normal: Vec<DVec2>,
    depth: Vec<f64>,
    body: Vec<u32>,
    domain: Domain,
}

fn channel(l0: f64) -> Channel {
    let (nx, ny) = (12, 16);
    let mut c = Channel {
        x: vec![],
        kind: vec![],
        normal: vec![],
        depth: vec![],
        body: vec![],
        domain: Domain::new(DVec2::ZERO, DVec2::new(nx as f64 * l0, ny as f64 * l0), [true, false]).unwrap(),
    };
    for j in 0..ny {
        for i in 0..nx {
            let mut x = DVec2::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0);
            let (kind, body, normal, depth) = match j {
                0..=2 => (ParticleKind::Dummy, 0, DVec2::Y, (4.0 - (j as f64 + 0.5)) * l0),
                3 => (ParticleKind::Wall, 0, DVec2::Y, 0.5 * l0),
                12 => (ParticleKind::Wall, 1, -DVec2::Y, 0.5 * l0),
                13.. => (ParticleKind::Dummy, 1, -DVec2::Y, (j as f64 + 0.5 - 12.0) * l0),
                _ => {
                    let k = (i * 7 + j * 13) as f64;
                    x += 0.1 * l0 * DVec2::new((0.9 * k).sin(), (1.7 * k).cos());
                    (ParticleKind::Fluid, mps_core::NO_BODY, DVec2::ZERO, 0.0)
                }
            };
            c.x.push(x);
            c.kind.push(kind);
            c.body.push(body);
            c.normal.push(normal);
            c.depth.push(depth);
        }
    }
    c
}

fn pressure_and_velocity(c: &Channel) -> (Vec<f64>, Vec<DVec2>) {
    let p = c.x.iter().map(|x| 100.0 + 30.0 * x.y + 7.0 * (3.0 * x.x).sin()).collect();
    let u =
        c.x.iter()
            .zip(&c.kind)
            .map(
                |(x, k)| {
                    if *k == ParticleKind::Fluid { DVec2::new(x.y * x.y, 0.3 * x.x.sin()) } else { DVec2::X }
                },
            )
            .collect();
    (p, u)
}

#[test]
fn with_antisymmetric_pair_terms_the_reactions_take_all_the_momentum_the_fluid_loses() {
    let l0 = 0.1;
    let c = channel(l0);
    let constants = ReferenceConstants::from_lattice(l0, KernelRadii::default());
    let mut list = NeighbourList::new(c.domain, constants.max_radius(), 0.0).unwrap();
    list.build(&c.x).unwrap();
    let (pressure, velocity) = pressure_and_velocity(&c);
    let (density, viscosity) = (1000.0, 0.01);
    let bodies = [0, 1];
    for dummies in [false, true] {
        let ops = Operators::new(&c.x, &c.kind, &list, &constants).with_dummy_pressure(dummies);
        let minimum = vec![0.0; c.x.len()];
        let mut gradient = vec![DVec2::ZERO; c.x.len()];
        ops.pressure_gradient(&pressure, &minimum, GradientForm::Symmetric, false, &mut gradient);
        let fluid = ops.fluid_pressure_force(&gradient);
        let r = ops.pressure_reaction(&bodies, &c.body, &pressure, &minimum, GradientForm::Symmetric, false);
        let scale = fluid.length().max(r.0[0].length());
        assert!(scale > 1.0, "a force to balance: {fluid:?}");
        assert!((fluid + r.0[0] + r.0[1]).length() < 1e-10 * scale, "{fluid:?} {r:?}");
        // Only the two tracked slots are filled.
        assert_eq!((r.0[2], r.0[3]), (DVec2::ZERO, DVec2::ZERO));
    }
    // Viscous: sum over the fluid of m nu lap u is minus the walls' reactions (the Laplacian pairs are
    // antisymmetric between fluid particles), for every wall model.
    let ops = Operators::new(&c.x, &c.kind, &list, &constants);
    for model in [
        WallModel::NoSlip,
        WallModel::NoSlipMirror { beta_max: 6.0, height: MirrorHeight::PairPlane },
        WallModel::NoSlipMirror { beta_max: 6.0, height: MirrorHeight::NearestSurface },
        WallModel::FreeSlip,
    ] {
        let models = [model, model];
        let boundary = Boundary { body: &c.body, normal: &c.normal, depth: &c.depth, models: &models };
        let mut lap = vec![DVec2::ZERO; c.x.len()];
        ops.velocity_laplacian(&velocity, &boundary, &mut lap);
        let m = density * l0 * l0;
        let fluid: DVec2 = lap.iter().map(|l| m * viscosity * *l).sum();
        let r = ops.viscous_reaction(&bodies, &velocity, &boundary, None, density, viscosity);
        assert!(fluid.length() > 1e-3, "{model:?}: {fluid:?}");
        assert!((fluid + r.0[0] + r.0[1]).length() < 1e-10 * fluid.length(), "{model:?}: {fluid:?} {r:?}");
    }
}

#[test]
fn the_minimum_pressure_reaction_is_that_of_the_pair_terms_and_zero_under_uniform_pressure() {
    let l0 = 0.1;
    let c = channel(l0);
    let constants = ReferenceConstants::from_lattice(l0, KernelRadii::default());
    let mut list = NeighbourList::new(c.domain, constants.max_radius(), 0.0).unwrap();
    list.build(&c.x).unwrap();
    let ops = Operators::new(&c.x, &c.kind, &list, &constants);
    let uniform = vec![250.0; c.x.len()];
    let mut minimum = vec![0.0; c.x.len()];
    ops.minimum_pressure(&uniform, &mut minimum);
    for corrected in [false, true] {
        let r = ops.pressure_reaction(
            &[0, 1],
            &c.body,
            &uniform,
            &minimum,
            GradientForm::MinimumPressure,
            corrected,
        );
        assert_eq!(r, PerBody::default());
    }
    // Against the gradient of the fluid particles that see only the bottom body: with the walls' pressure
    // raised by dP, each such particle's gradient changes by exactly its bottom pair terms times dP.
    let (pressure, _) = pressure_and_velocity(&c);
    ops.minimum_pressure(&pressure, &mut minimum);
    let mut raised = pressure.clone();
    let dp = 5.0;
    for (i, p) in raised.iter_mut().enumerate() {
        if c.body[i] == 0 {
            *p += dp;
        }
    }
    for corrected in [false, true] {
        let form = GradientForm::MinimumPressure;
        let (mut g0, mut g1) = (vec![DVec2::ZERO; c.x.len()], vec![DVec2::ZERO; c.x.len()]);
        ops.pressure_gradient(&pressure, &minimum, form, corrected, &mut g0);
        ops.pressure_gradient(&raised, &minimum, form, corrected, &mut g1);
        let r0 = ops.pressure_reaction(&[0], &c.body, &pressure, &minimum, form, corrected).0[0];
        let r1 = ops.pressure_reaction(&[0], &c.body, &raised, &minimum, form, corrected).0[0];
        let change: DVec2 = g0.iter().zip(&g1).map(|(a, b)| l0 * l0 * (*b - *a)).sum();
        assert!(change.length() > 1.0);
        assert!(
            (r1 - r0 - change).length() < 1e-9 * change.length(),
            "{corrected}: {:?} {change:?}",
            r1 - r0
        );
    }
}

/// The body sums skip the particles the mask leaves out, and must lose nothing by it: built with a skin,
/// then evaluated after the particles moved within it, the masked and the full sums agree to the bit, and
/// the mask does leave particles out (the channel's middle rows are beyond the Laplacian radius of both
/// walls), so the test compares two different walks.
#[test]
fn the_body_neighbourhood_mask_changes_no_body_sum() {
    let l0 = 0.1;
    let mut c = channel(l0);
    let constants = ReferenceConstants::from_lattice(l0, KernelRadii::default());
    let mut list = NeighbourList::new(c.domain, constants.max_radius(), 0.4 * l0).unwrap();
    list.build(&c.x).unwrap();
    let ops = Operators::new(&c.x, &c.kind, &list, &constants);
    let mut near = vec![false; c.x.len()];
    ops.body_neighbourhood(&c.body, &mut near);
    let marked = near.iter().filter(|&&m| m).count();
    let fluid = c.kind.iter().filter(|&&k| k == ParticleKind::Fluid).count();
    assert!(marked > 0 && marked < fluid, "{marked} of {fluid} fluid particles marked");
    // Move the fluid by less than half the skin each, as a valid list allows.
    for (k, (x, kind)) in c.x.iter_mut().zip(&c.kind).enumerate() {
        if *kind == ParticleKind::Fluid {
            *x += 0.12 * l0 * DVec2::new((k as f64).sin(), (2.3 * k as f64).cos());
        }
    }
    assert!(list.is_valid_for(&c.x));
    let (pressure, velocity) = pressure_and_velocity(&c);
    let models = [WallModel::NoSlipMirror { beta_max: 6.0, height: MirrorHeight::PairPlane }; 2];
    let boundary = Boundary { body: &c.body, normal: &c.normal, depth: &c.depth, models: &models };
    let full = Operators::new(&c.x, &c.kind, &list, &constants).with_dummy_pressure(true);
    let masked = full.with_body_neighbourhood(&near);
    let minimum: Vec<f64> = pressure.iter().map(|p| p - 5.0).collect();
    for body in [0, 1] {
        assert_eq!(
            full.viscous_body_force(body, &velocity, &boundary, 1000.0, 0.01),
            masked.viscous_body_force(body, &velocity, &boundary, 1000.0, 0.01),
        );
    }
    let bodies = [0, 1];
    assert_eq!(
        full.viscous_reaction(&bodies, &velocity, &boundary, None, 1000.0, 0.01),
        masked.viscous_reaction(&bodies, &velocity, &boundary, None, 1000.0, 0.01),
    );
    let form = GradientForm::MinimumPressure;
    assert_eq!(
        full.pressure_reaction(&bodies, &c.body, &pressure, &minimum, form, true),
        masked.pressure_reaction(&bodies, &c.body, &pressure, &minimum, form, true),
    );
    assert_ne!(full.viscous_body_force(0, &velocity, &boundary, 1000.0, 0.01), DVec2::ZERO);
}
