//! When a force-analysis run has its answer: a stopping rule on the running estimates of the Strouhal
//! number and the mean drag.
//!
//! A cylinder run reports St and the mean Cd over the whole analysis window. Once the window holds enough
//! shedding cycles those estimates change less and less as the run goes on; simulating further only buys
//! digits the resolution error swamps. The rule here looks at the estimates the run has produced so far
//! (one [`SettlingCheck`] every half reference period) and says whether the last ones have stayed within a
//! relative tolerance of the newest over a span of whole cycles. A body on springs has a third estimate,
//! its settled amplitude ([`crate::settled_amplitude`]): a response still building up moves the drag and
//! the frequency little near the edges of the lock-in range, so the amplitude is watched as well.

use serde::{Deserialize, Serialize};

use crate::cylinder::WakeKind;

/// The Strouhal number used to turn convective times into "cycles" before the shedding frequency is known,
/// and for a steady wake (a typical laminar-to-subcritical value; only spacing and spans depend on it).
pub const REFERENCE_STROUHAL: f64 = 0.2;

fn default_min_cycles() -> f64 {
    8.0
}
fn default_tolerance() -> f64 {
    0.005
}
fn default_settled_cycles() -> f64 {
    2.0
}

/// The stopping rule of a force-analysis run (scene field `setup.stop_when_converged`).
///
/// In a RON scene: `stop_when_converged: Some((min_cycles: 8.0, tolerance: 0.005, settled_cycles: 2.0))`,
/// every field optional (`Some(())` takes all defaults).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettlingRule {
    /// Fewest shedding cycles the analysis window must hold before the run may stop (for a steady wake:
    /// the window must last as many periods `D / (0.2 U)`). Default 8, at least 2.
    #[serde(default = "default_min_cycles")]
    pub min_cycles: f64,
    /// Largest relative change of each running estimate (St; the mean Cd; every elastic body's settled
    /// amplitude), between the newest estimate and every estimate of the last `settled_cycles` cycles, for
    /// the run to count as converged (dimensionless). Default 0.005, in (0, 1).
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// The span, in shedding cycles, over which the estimates must have stayed within `tolerance`.
    /// Default 2, at least 0.5.
    #[serde(default = "default_settled_cycles")]
    pub settled_cycles: f64,
}

impl Default for SettlingRule {
    fn default() -> Self {
        Self {
            min_cycles: default_min_cycles(),
            tolerance: default_tolerance(),
            settled_cycles: default_settled_cycles(),
        }
    }
}

impl SettlingRule {
    /// The first field out of range, as `(field, value, allowed)`, or `None` when the rule is usable.
    pub fn invalid_field(&self) -> Option<(&'static str, f64, &'static str)> {
        if !(self.min_cycles >= 2.0 && self.min_cycles <= 1e6) {
            return Some(("min_cycles", self.min_cycles, "between 2 and 1e6 cycles"));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Some(("tolerance", self.tolerance, "in (0, 1), e.g. 0.005"));
        }
        if !(self.settled_cycles >= 0.5 && self.settled_cycles <= 1e6) {
            return Some(("settled_cycles", self.settled_cycles, "between 0.5 and 1e6 cycles"));
        }
        None
    }

    /// Time between two checks (s): half the reference period `D / (0.2 U)`.
    pub fn check_interval(diameter: f64, velocity: f64) -> f64 {
        0.5 * diameter / (REFERENCE_STROUHAL * velocity)
    }

    /// Whether a check is due at the step that went from `previous_time` to `time` (s): the step crossed
    /// a multiple of [`SettlingRule::check_interval`]. Depends only on the two times, so a resumed run
    /// checks at the same steps as the original.
    pub fn check_due(previous_time: f64, time: f64, diameter: f64, velocity: f64) -> bool {
        let interval = Self::check_interval(diameter, velocity);
        (time / interval).floor() > (previous_time / interval).floor()
    }

    /// The verdict on the checks made so far (oldest first; the last is the newest).
    pub fn verdict(&self, checks: &[SettlingCheck], diameter: f64, velocity: f64) -> SettlingVerdict {
        let mut verdict = SettlingVerdict::default();
        let Some(newest) = checks.last() else { return verdict };
        verdict.checks = checks.len();
        let period = match (newest.wake, newest.strouhal) {
            (WakeKind::Periodic, Some(st)) if st > 0.0 => diameter / (st * velocity),
            (WakeKind::Steady, _) => diameter / (REFERENCE_STROUHAL * velocity),
            _ => return verdict,
        };
        verdict.cycles = match newest.wake {
            WakeKind::Periodic => newest.cycles,
            _ => newest.window / period,
        };
        let span_start = newest.time - self.settled_cycles * period;
        // The span must be covered: at least one check at or before its start.
        let Some(first) = checks.iter().rposition(|c| c.time <= span_start + 1e-9 * period) else {
            return verdict;
        };
        let relative = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
        let mut same_wake = true;
        let (mut st_change, mut cd_change) = (0.0f64, 0.0f64);
        let mut amplitude_change = (!newest.amplitudes.is_empty()).then_some(0.0f64);
        for c in &checks[first..] {
            same_wake &= c.wake == newest.wake;
            cd_change = cd_change.max(relative(c.cd_mean, newest.cd_mean));
            amplitude_change = amplitude_change.and_then(|change| amplitude_change_of(c, newest, change));
            if let (Some(a), Some(b)) = (c.strouhal, newest.strouhal) {
                st_change = st_change.max(relative(a, b));
            } else if newest.wake == WakeKind::Periodic {
                same_wake = false;
            }
        }
        verdict.cd_change = Some(cd_change);
        verdict.st_change = (newest.wake == WakeKind::Periodic).then_some(st_change);
        verdict.amplitude_change = amplitude_change;
        let amplitudes_settled =
            newest.amplitudes.is_empty() || amplitude_change.is_some_and(|a| a <= self.tolerance);
        verdict.settled = same_wake
            && verdict.cycles >= self.min_cycles
            && cd_change <= self.tolerance
            && st_change <= self.tolerance
            && amplitudes_settled;
        verdict
    }
}

/// `change` widened by check `c`'s largest relative amplitude change against `newest`, body by body; `None`
/// (not settled) when either has a body without an estimate yet or the two list different bodies.
fn amplitude_change_of(c: &SettlingCheck, newest: &SettlingCheck, change: f64) -> Option<f64> {
    if c.amplitudes.len() != newest.amplitudes.len() {
        return None;
    }
    c.amplitudes.iter().zip(&newest.amplitudes).try_fold(change, |change, (a, b)| {
        let (a, b) = (a.as_ref()?, b.as_ref()?);
        // The floor keeps two bodies at rest (amplitude 0) at no change.
        Some(change.max((a - b).abs() / b.abs().max(f64::MIN_POSITIVE)))
    })
}

/// One estimate of the running analysis, made at a check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SettlingCheck {
    /// Time of the check (s).
    pub time: f64,
    /// Length of the analysis window at the check (s).
    pub window: f64,
    /// The wake's classification over the window.
    pub wake: WakeKind,
    /// Strouhal number over the window (periodic wakes).
    pub strouhal: Option<f64>,
    /// Shedding cycles in the window (0 for a steady wake).
    pub cycles: f64,
    /// Mean drag coefficient over the window.
    pub cd_mean: f64,
    /// The settled amplitude ([`crate::settled_amplitude`], `A / L`) of every elastic body over the
    /// window, in scene order; `None` for a body whose late window half holds too few cycles yet. Empty
    /// without elastic bodies (and in checkpoints from before the amplitude was watched).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub amplitudes: Vec<Option<f64>>,
}

/// What [`SettlingRule::verdict`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SettlingVerdict {
    /// Whether the estimates have settled: the run may stop.
    pub settled: bool,
    /// Checks made so far.
    pub checks: usize,
    /// Cycles in the window at the newest check (for a steady wake, reference periods).
    pub cycles: f64,
    /// Largest relative change of St over the settled span (periodic wakes with a covered span).
    pub st_change: Option<f64>,
    /// Largest relative change of the mean Cd over the settled span (when the span is covered).
    pub cd_change: Option<f64>,
    /// Largest relative change of an elastic body's settled amplitude over the settled span (runs with
    /// elastic bodies, once every body has an estimate at every check of the span).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_change: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks every half reference period of a periodic wake whose estimates follow `st(t)`, `cd(t)`;
    /// the window starts at `start` and holds `st U / D` cycles per second.
    fn periodic(
        start: f64,
        end: f64,
        st: impl Fn(f64) -> f64,
        cd: impl Fn(f64) -> f64,
    ) -> Vec<SettlingCheck> {
        let interval = SettlingRule::check_interval(1.0, 1.0);
        let mut t = start + interval;
        let mut checks = Vec::new();
        while t <= end {
            checks.push(SettlingCheck {
                time: t,
                window: t - start,
                wake: WakeKind::Periodic,
                strouhal: Some(st(t)),
                cycles: (t - start) * st(t),
                cd_mean: cd(t),
                amplitudes: Vec::new(),
            });
            t += interval;
        }
        checks
    }

    /// The first check at which the rule says "settled", as a time.
    fn stop_time(rule: &SettlingRule, checks: &[SettlingCheck]) -> Option<f64> {
        (1..=checks.len()).find(|&k| rule.verdict(&checks[..k], 1.0, 1.0).settled).map(|k| checks[k - 1].time)
    }

    #[test]
    fn constant_estimates_stop_once_the_window_holds_the_minimum_cycles() {
        let rule = SettlingRule::default();
        let checks = periodic(10.0, 200.0, |_| 0.2, |_| 1.3);
        let t = stop_time(&rule, &checks).expect("settles");
        // 8 cycles at St 0.2 (D = U = 1) take 40 s after the window start; checks every 2.5 s.
        assert!((50.0..52.5).contains(&t), "stopped at {t}");
    }

    #[test]
    fn a_decaying_transient_stops_when_its_change_over_two_cycles_is_under_the_tolerance() {
        // Cd(t) = 1.3 (1 + 0.2 e^(-s/20)), s = t - 10: the newest estimate against the one a 2-cycle span
        // (10 s) earlier differs by 0.2 e^(-s/20) (e^0.5 - 1) / (1 + 0.2 e^(-s/20)), which falls under 0.005
        // at s = 64.96 s; the checks fall every 2.5 s, so the first settled one is at s = 65.
        let rule = SettlingRule::default();
        let cd = |t: f64| 1.3 * (1.0 + 0.2 * (-(t - 10.0) / 20.0).exp());
        let checks = periodic(10.0, 400.0, |_| 0.2, cd);
        let t = stop_time(&rule, &checks).expect("settles");
        assert!((t - 75.0).abs() < 1e-9, "stopped at {t}");
        let change = (cd(t - 10.0) - cd(t)) / cd(t);
        assert!(change <= rule.tolerance && (cd(t - 12.5) - cd(t - 2.5)) / cd(t - 2.5) > rule.tolerance);
    }

    #[test]
    fn a_drifting_strouhal_number_never_settles() {
        let rule = SettlingRule::default();
        // St changes by 2 % per 10 s: always more than 0.5 % over a 2-cycle span.
        let checks = periodic(10.0, 300.0, |t| 0.2 * (1.0 + 0.002 * t), |_| 1.3);
        assert_eq!(stop_time(&rule, &checks), None);
        let v = rule.verdict(&checks, 1.0, 1.0);
        assert!(v.st_change.expect("covered span") > rule.tolerance);
    }

    #[test]
    fn a_change_of_wake_kind_or_an_undetermined_wake_does_not_stop() {
        let rule = SettlingRule::default();
        let mut checks = periodic(10.0, 100.0, |_| 0.2, |_| 1.3);
        let k = checks.len() - 2;
        checks[k].wake = WakeKind::Steady;
        checks[k].strouhal = None;
        assert!(!rule.verdict(&checks, 1.0, 1.0).settled);
        let last = checks.len() - 1;
        checks[last].wake = WakeKind::Undetermined;
        assert_eq!(
            rule.verdict(&checks, 1.0, 1.0),
            SettlingVerdict { checks: checks.len(), ..Default::default() }
        );
    }

    #[test]
    fn a_steady_wake_settles_on_the_drag_alone_after_the_minimum_reference_periods() {
        let rule = SettlingRule::default();
        let interval = SettlingRule::check_interval(1.0, 1.0);
        let checks: Vec<SettlingCheck> = (1..100)
            .map(|k| SettlingCheck {
                time: 5.0 + k as f64 * interval,
                window: k as f64 * interval,
                wake: WakeKind::Steady,
                strouhal: None,
                cycles: 0.0,
                cd_mean: 1.5,
                amplitudes: Vec::new(),
            })
            .collect();
        let t = stop_time(&rule, &checks).expect("settles");
        assert!((t - 5.0 - 40.0).abs() < 1e-9, "stopped at {t}");
        assert_eq!(rule.verdict(&checks, 1.0, 1.0).st_change, None);
    }

    #[test]
    fn checks_fall_where_the_time_crosses_a_multiple_of_half_the_reference_period() {
        // D = 1, U = 3: interval 5/6 s.
        assert!(SettlingRule::check_due(0.83, 0.834, 1.0, 3.0));
        assert!(!SettlingRule::check_due(0.834, 0.838, 1.0, 3.0));
        assert!(SettlingRule::check_due(1.666, 1.667, 1.0, 3.0));
    }

    #[test]
    fn out_of_range_fields_are_named() {
        let bad = SettlingRule { tolerance: 0.0, ..SettlingRule::default() };
        assert_eq!(bad.invalid_field().map(|f| f.0), Some("tolerance"));
        let bad = SettlingRule { min_cycles: 1.0, ..SettlingRule::default() };
        assert_eq!(bad.invalid_field().map(|f| f.0), Some("min_cycles"));
        let bad = SettlingRule { settled_cycles: f64::NAN, ..SettlingRule::default() };
        assert_eq!(bad.invalid_field().map(|f| f.0), Some("settled_cycles"));
        assert_eq!(SettlingRule::default().invalid_field(), None);
    }

    #[test]
    fn a_growing_amplitude_keeps_a_run_going_whose_frequency_and_drag_have_settled() {
        // St and Cd constant; the second elastic body's settled amplitude grows by 0.6 mm per second
        // (A(t) = 0.3 (1 + 0.002 t)) until t = 120 s, then stays: over a 2-cycle span (10 s) the change is
        // 1.6 % > 0.5 % while it grows. At t = 125 the span reaches back to 115 s (A(115) against A(120): 0.81 %),
        // at 127.5 to 117.5 s (0.40 %): the first settled check.
        let rule = SettlingRule::default();
        let amplitude = |t: f64| 0.3 * (1.0 + 0.002 * t.min(120.0));
        let mut checks = periodic(10.0, 300.0, |_| 0.2, |_| 1.3);
        assert!((50.0..52.5).contains(&stop_time(&rule, &checks).unwrap()), "without the body: 8 cycles");
        checks.iter_mut().for_each(|c| c.amplitudes = vec![Some(0.43), Some(amplitude(c.time))]);
        let t = stop_time(&rule, &checks).expect("settles once the amplitude stops growing");
        assert!((t - 127.5).abs() < 1e-9, "stopped at {t}");
        let v = rule.verdict(&checks[..checks.iter().position(|c| c.time >= t).unwrap()], 1.0, 1.0);
        assert!(v.amplitude_change.expect("estimated") > rule.tolerance, "{v:?}");
    }

    #[test]
    fn a_body_without_an_amplitude_estimate_yet_does_not_stop_the_run() {
        let rule = SettlingRule::default();
        let mut checks = periodic(10.0, 200.0, |_| 0.2, |_| 1.3);
        checks.iter_mut().for_each(|c| c.amplitudes = vec![Some(0.4)]);
        let k = checks.len() - 2;
        checks[k].amplitudes = vec![None];
        let v = rule.verdict(&checks, 1.0, 1.0);
        assert!(!v.settled && v.amplitude_change.is_none(), "{v:?}");
        // Two bodies at rest (amplitude 0) have settled.
        checks.iter_mut().for_each(|c| c.amplitudes = vec![Some(0.0), Some(0.0)]);
        let v = rule.verdict(&checks, 1.0, 1.0);
        assert!(v.settled && v.amplitude_change == Some(0.0), "{v:?}");
    }
}
