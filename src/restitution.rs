//! Restitution of the contact surface and the impedance-matching boundary
//! (docs/physics.md sections 3, 4 and 6).

use crate::model::{Contact, SeparationRule};
use crate::numerics::brent_root;
use serde::Serialize;

/// Conventional restitution coefficient `e` of a free two-body collision of reduced mass
/// `m̃` (kg) through the linear contact alone, under the contact's end-of-contact rule.
///
/// With `β = d_c/(2m̃)`, `ω0² = k_c/m̃`, `ω² = ω0² − β²`:
/// - `penetration`: `e = exp(−π·β/ω)` for `β < ω0` (i.e. `exp(−πζ/sqrt(1−ζ²))`), else 0;
/// - `force` (Schwager & Pöschel, Granular Matter 9:465, 2007):
///   `e = exp(−(β/ω)·atan2(2βω, β² − ω²))` for `β < ω0` (the two printed branches
///   `β ≶ ω0/√2` in one expression), `e = exp(−2)` at `β = ω0`, and
///   `e = exp(−(β/Ω)·ln((β+Ω)/(β−Ω)))`, `Ω = sqrt(β² − ω0²)`, for `β > ω0`.
///
/// With `d_c = 0`, `e = 1` under both rules.
pub fn contact_restitution(contact: &Contact, reduced_mass: f64) -> f64 {
    let beta = contact.damping / (2.0 * reduced_mass);
    let w0sq = contact.stiffness / reduced_mass;
    if beta == 0.0 {
        return 1.0;
    }
    let wsq = w0sq - beta * beta;
    match contact.separation {
        SeparationRule::Penetration => {
            if wsq > 0.0 {
                (-std::f64::consts::PI * beta / wsq.sqrt()).exp()
            } else {
                0.0
            }
        }
        SeparationRule::Force => {
            if wsq > 0.0 {
                let w = wsq.sqrt();
                (-(beta / w) * (2.0 * beta * w).atan2(beta * beta - w * w)).exp()
            } else if wsq == 0.0 {
                (-2.0f64).exp()
            } else {
                // ln((β+Ω)/(β−Ω)) = 2·atanh(Ω/β), without cancellation as Ω → 0.
                let big = (-wsq).sqrt();
                (-(beta / big) * 2.0 * (big / beta).atanh()).exp()
            }
        }
    }
}

/// Where the boundary's restitution comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RestitutionSource {
    /// Closed form under the penetration rule, at the boundary's fixed point.
    Penetration,
    /// Closed form under the force rule, at the boundary's fixed point.
    Force,
    /// Given by the user (measured).
    Measured,
}

/// The impedance-matching boundary of docs/physics.md section 4.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Boundary {
    /// Restitution coefficient of the contact surface `e` at the boundary.
    pub restitution: f64,
    /// Where `e` comes from.
    pub source: RestitutionSource,
    /// Reduced mass of the boundary collision, `m̃ = m_t/(1 + e)`, kg.
    pub reduced_mass: f64,
    /// Matching boundary `m_v* = m_t/e`, kg; `None` (unbounded) when `e = 0`.
    pub virtual_mass_limit: Option<f64>,
}

/// The matching boundary `m_v* = m_t/e` of the linear contact `contact` for a target of
/// mass `m_t` (kg); a scenario's, whatever its contact model, is
/// [`crate::boundary_of`].
///
/// The boundary collision is between `m_v = m_t/e` and `m_t`, so `m̃ = m_t/(1 + e)`
/// and `e` solves the fixed point `e = contact_restitution(m_t/(1 + e))`. Its right side
/// decreases in `e` (more reduced mass, less damping ratio), so the fixed point is unique
/// in `[0, 1]`; it is found by bracketing (Brent) to machine precision. A measured `e`
/// (`Contact::restitution`) is used as given.
pub fn matching_boundary(contact: &Contact, target_mass: f64) -> Boundary {
    let (e, source) = match contact.restitution {
        Some(e) => (e, RestitutionSource::Measured),
        None => {
            let rule = |e: f64| contact_restitution(contact, target_mass / (1.0 + e));
            let g = |e: f64| e - rule(e);
            let (g0, g1) = (g(0.0), g(1.0));
            let e = brent_root(g, 0.0, 1.0, g0, g1, 1e-16).unwrap_or_else(|| rule(1.0));
            let source = match contact.separation {
                SeparationRule::Penetration => RestitutionSource::Penetration,
                SeparationRule::Force => RestitutionSource::Force,
            };
            (e, source)
        }
    };
    Boundary {
        restitution: e,
        source,
        reduced_mass: target_mass / (1.0 + e),
        virtual_mass_limit: (e > 0.0).then(|| target_mass / e),
    }
}

impl Boundary {
    /// The largest virtual mass allowed with margin `γ` (docs/physics.md section 6):
    /// `(1 − γ)·m_t/e`, kg; `None` when unbounded (`e = 0`).
    pub fn virtual_mass_target(&self, margin: f64) -> Option<f64> {
        self.virtual_mass_limit.map(|m| (1.0 - margin) * m)
    }

    /// The largest first-contact `e_R` allowed with margin `γ`: `−γ·e/(1 − γ + e)`.
    /// Equivalent to `m_v ≤ (1 − γ)·m_t/e` for the simulated `m_v` with this boundary's `e`.
    pub fn e_r_limit(&self, margin: f64) -> f64 {
        let e = self.restitution;
        -margin * e / (1.0 - margin + e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_rule_branches_are_continuous() {
        let m: f64 = 2.0;
        let k: f64 = 800.0;
        let w0 = (k / m).sqrt();
        for beta in [w0 / 2f64.sqrt(), w0] {
            let lo = contact_restitution(
                &Contact::new(k, 2.0 * m * beta * (1.0 - 1e-9), SeparationRule::Force),
                m,
            );
            let hi = contact_restitution(
                &Contact::new(k, 2.0 * m * beta * (1.0 + 1e-9), SeparationRule::Force),
                m,
            );
            assert!((lo - hi).abs() < 1e-7, "beta={beta}: {lo} vs {hi}");
        }
        let at = contact_restitution(&Contact::new(k, 2.0 * m * w0, SeparationRule::Force), m);
        assert!((at - (-2.0f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn boundary_is_a_fixed_point() {
        let c = Contact::new(50_000.0, 30.0, SeparationRule::Penetration);
        let b = matching_boundary(&c, 50.0);
        let again = contact_restitution(&c, 50.0 / (1.0 + b.restitution));
        assert!((b.restitution - again).abs() < 1e-15);
        assert!((b.virtual_mass_limit.unwrap() - 50.0 / b.restitution).abs() < 1e-12);
        let undamped = matching_boundary(&Contact::new(5000.0, 0.0, SeparationRule::Force), 50.0);
        assert_eq!(undamped.restitution, 1.0);
    }
}
