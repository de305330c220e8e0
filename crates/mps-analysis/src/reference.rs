//! Analytic references of the verification setups: the transient Poiseuille and start-up Couette series
//! (velocity and wall shear stress) and the decay rate of a kinetic-energy history.

use std::f64::consts::PI;

/// Morris et al. (1997) transient series for body-force Poiseuille flow between plates at 0 and `width`
/// (m), started from rest: the velocity (m/s) at height `y` (m) and time `t` (s) for the force per unit
/// mass `force` (m/s^2) and kinematic viscosity `viscosity` (m^2/s). Up to 200 odd terms, stopping when a
/// term falls below `1e-16` of the steady parabola.
pub fn poiseuille_velocity(y: f64, t: f64, width: f64, force: f64, viscosity: f64) -> f64 {
    let steady = force / (2.0 * viscosity) * y * (width - y);
    let mut transient = 0.0;
    for n in 0..200 {
        let k = (2 * n + 1) as f64;
        let term = 4.0 * force * width * width / (viscosity * PI.powi(3) * k.powi(3))
            * (k * PI * y / width).sin()
            * (-(k * k) * PI * PI * viscosity * t / (width * width)).exp();
        transient += term;
        if term.abs() < 1e-16 * steady.abs().max(1e-300) {
            break;
        }
    }
    steady - transient
}

/// Wall shear stress (Pa) of [`poiseuille_velocity`] on either plate, `rho nu du/dy` at `y = 0`:
/// `rho F W / 2 - rho sum_{k odd} 4 F W / (pi^2 k^2) exp(-k^2 pi^2 nu t / W^2)` (the derivative of the same
/// series term by term). It rises from 0 to the steady `rho F W / 2`, half the driving force per unit
/// length. Up to 200 000 odd terms, stopping when a term falls below `1e-16` of the steady value.
pub fn poiseuille_wall_shear(t: f64, width: f64, force: f64, viscosity: f64, density: f64) -> f64 {
    let steady = 0.5 * density * force * width;
    let mut transient = 0.0;
    for n in 0..200_000 {
        let k = (2 * n + 1) as f64;
        let term = 4.0 * density * force * width / (PI * PI * k * k)
            * (-(k * k) * PI * PI * viscosity * t / (width * width)).exp();
        transient += term;
        if term < 1e-16 * steady.abs().max(1e-300) {
            break;
        }
    }
    steady - transient
}

/// Start-up plane Couette flow: fluid at rest between a plate at `y = 0` and one at `y = h` that moves
/// at `wall_speed` (m/s) from `t = 0`. The velocity (m/s) at height `y` (m) and time `t` (s) is the
/// separation-of-variables series (Schlichting & Gersten, Boundary-Layer Theory, the flow started by a
/// suddenly moved plate between two walls; also Pozrikidis, Introduction to Theoretical and Computational
/// Fluid Dynamics):
/// `u = U y / h + (2 U / pi) sum_{n >= 1} ((-1)^n / n) sin(n pi y / h) exp(-n^2 pi^2 nu t / h^2)`.
/// Up to 100 000 terms, stopping when the exponential falls below `1e-16`; at `t = 0` the sum is the
/// slowly converging sine series of `-U y / h` (Gibbs at `y = h`), so use it for `t > 0`.
pub fn couette_velocity(y: f64, t: f64, height: f64, wall_speed: f64, viscosity: f64) -> f64 {
    let eta = y / height;
    let mut transient = 0.0;
    for n in 1..=100_000 {
        let k = n as f64;
        let decay = (-(k * k) * PI * PI * viscosity * t / (height * height)).exp();
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        transient += sign / k * (k * PI * eta).sin() * decay;
        if decay < 1e-16 {
            break;
        }
    }
    wall_speed * (eta + 2.0 / PI * transient)
}

/// Wall shear stresses (Pa) of [`couette_velocity`], `rho nu du/dy`, on the fixed plate (`y = 0`) and on
/// the moving plate (`y = h`), both in the direction of the motion (the fluid drags the fixed plate
/// forward and holds the moving one back with these magnitudes):
/// `tau_0 = (rho nu U / h) (1 + 2 sum (-1)^n e_n)`, `tau_h = (rho nu U / h) (1 + 2 sum e_n)`,
/// `e_n = exp(-n^2 pi^2 nu t / h^2)`. Both tend to the steady `rho nu U / h`; at small `t`, `tau_h`
/// follows Stokes's first problem `rho U sqrt(nu / (pi t))`. For `t > 0`.
pub fn couette_wall_shear(t: f64, height: f64, wall_speed: f64, viscosity: f64, density: f64) -> (f64, f64) {
    let (mut fixed, mut moving) = (0.0, 0.0);
    for n in 1..=100_000 {
        let k = n as f64;
        let decay = (-(k * k) * PI * PI * viscosity * t / (height * height)).exp();
        fixed += if n % 2 == 0 { decay } else { -decay };
        moving += decay;
        if decay < 1e-16 {
            break;
        }
    }
    let steady = density * viscosity * wall_speed / height;
    (steady * (1.0 + 2.0 * fixed), steady * (1.0 + 2.0 * moving))
}

/// Least-squares slope of `-ln KE` against time over the `(t, KE)` samples with a positive energy: the
/// exponential decay rate (1/s). NaN with fewer than two such samples.
pub fn decay_rate(history: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = history.iter().filter(|(_, e)| *e > 0.0).map(|&(t, e)| (t, e.ln())).collect();
    let n = pts.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let me = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let cov: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - me)).sum();
    let var: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    -cov / var
}

/// Kinetic-energy decay rate (1/s) of a sinusoidal shear wave `u = A sin(k y)` in a periodic box of side
/// `side` (m): `KE ~ exp(-2 nu k^2 t)` with `k = 2 pi / side`, i.e. `8 pi^2 nu / side^2`.
pub fn shear_wave_decay_rate(viscosity: f64, side: f64) -> f64 {
    8.0 * PI * PI * viscosity / (side * side)
}

/// Kinetic-energy decay rate (1/s) of the Taylor-Green vortex in a periodic box of side `side` (m):
/// `KE ~ exp(2 b t)`, `b = -8 pi^2 nu / side^2`, i.e. `16 pi^2 nu / side^2`.
pub fn taylor_green_decay_rate(viscosity: f64, side: f64) -> f64 {
    16.0 * PI * PI * viscosity / (side * side)
}

/// The time (s) at which the Taylor-Green amplitude has fallen by `e`, `side^2 / (8 pi^2 nu)`: the end of
/// the fit window (later the discrete vortex decays faster than the analytic one).
pub fn taylor_green_fit_window(viscosity: f64, side: f64) -> f64 {
    side * side / (8.0 * PI * PI * viscosity)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_solution_starts_at_rest_and_reaches_the_parabola() {
        // At t = 0 the series cancels the parabola (to its truncation); at large t only the parabola is left.
        let (w, f, nu) = (1.0, 0.02, 0.05);
        for y in [0.1, 0.5, 0.9] {
            // 200 terms leave a tail below 4/(pi^3 2 400^2) of F L^2/nu, i.e. 3e-6 of the peak velocity.
            assert!(poiseuille_velocity(y, 0.0, w, f, nu).abs() < 1e-5 * f * w * w / (8.0 * nu));
            let steady = f / (2.0 * nu) * y * (w - y);
            assert!((poiseuille_velocity(y, 1e4, w, f, nu) - steady).abs() < 1e-12);
        }
    }

    #[test]
    fn couette_series_starts_at_rest_reaches_the_linear_profile_and_its_shear_is_its_slope() {
        let (h, u, nu, rho) = (1.0, 0.05, 0.05, 1000.0);
        // Early on the fluid in the lower half has not moved; the moving wall's shear is Stokes's.
        let t = 1e-3 * h * h / nu;
        for y in [0.1, 0.5] {
            assert!(couette_velocity(y, t, h, u, nu).abs() < 1e-9 * u, "{y}");
        }
        let (fixed, moving) = couette_wall_shear(t, h, u, nu, rho);
        assert!(fixed.abs() < 1e-9 * moving);
        let stokes = rho * u * (nu / (PI * t)).sqrt();
        assert!((moving / stokes - 1.0).abs() < 1e-9, "{moving} {stokes}");
        // Late: the linear profile and the uniform shear rho nu U / h on both plates.
        let late = 5.0 * h * h / nu;
        assert!((couette_velocity(0.3, late, h, u, nu) - 0.3 * u).abs() < 1e-12);
        let (fixed, moving) = couette_wall_shear(late, h, u, nu, rho);
        for tau in [fixed, moving] {
            assert!((tau - rho * nu * u / h).abs() < 1e-12 * tau);
        }
        // In between, the shear is rho nu du/dy of the velocity series (one-sided differences at the walls).
        let (t, dy) = (0.05 * h * h / nu, 1e-6 * h);
        let (fixed, moving) = couette_wall_shear(t, h, u, nu, rho);
        let slope_0 = (couette_velocity(dy, t, h, u, nu) - couette_velocity(0.0, t, h, u, nu)) / dy;
        let slope_h = (couette_velocity(h, t, h, u, nu) - couette_velocity(h - dy, t, h, u, nu)) / dy;
        assert!((rho * nu * slope_0 / fixed - 1.0).abs() < 1e-4, "{} {fixed}", rho * nu * slope_0);
        assert!((rho * nu * slope_h / moving - 1.0).abs() < 1e-4, "{} {moving}", rho * nu * slope_h);
    }

    #[test]
    fn poiseuille_wall_shear_is_the_slope_of_the_series_and_balances_the_force_when_steady() {
        let (w, f, nu, rho) = (1.0, 0.02, 0.05, 1000.0);
        assert!((poiseuille_wall_shear(1e4, w, f, nu, rho) - 0.5 * rho * f * w).abs() < 1e-12);
        assert!(poiseuille_wall_shear(0.0, w, f, nu, rho).abs() < 1e-5 * rho * f * w);
        let (t, dy) = (1.0, 1e-6);
        let slope = poiseuille_velocity(dy, t, w, f, nu) / dy;
        let tau = poiseuille_wall_shear(t, w, f, nu, rho);
        assert!((rho * nu * slope / tau - 1.0).abs() < 1e-4, "{} {tau}", rho * nu * slope);
    }

    #[test]
    fn decay_rate_of_an_exponential_is_its_rate() {
        let history: Vec<(f64, f64)> =
            (0..20).map(|k| (0.1 * k as f64, 3.0 * (-0.7 * 0.1 * k as f64).exp())).collect();
        assert!((decay_rate(&history) - 0.7).abs() < 1e-12);
        assert!(decay_rate(&history[..1]).is_nan());
    }
}
