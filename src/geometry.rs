//! A rigid target reduced to its effective mass along the contact normal.
//!
//! A free rigid body of mass `m` and inertia tensor `J` (about its centre of mass),
//! touched at the point `r` (relative to the centre of mass) along the unit normal `n`,
//! answers a normal impulse `P` (N·s, acting on the target as `P·n` at `r`) with
//!
//! ```text
//! Δv_cm = P·n/m,    Δω = J⁻¹·(r × n)·P,
//! Δ(v_contact·n) = P·(1/m + (r × n)ᵀ·J⁻¹·(r × n)) = P/m_eff,
//! m_eff = 1 / (1/m + (r × n)ᵀ·J⁻¹·(r × n)),
//! ```
//!
//! so along the normal (frictionless contact) it is a point mass `m_eff ≤ m`, equal to `m`
//! when the normal passes through the centre of mass. `J`, `r` and `n` are given in one
//! frame (any: `m_eff` is invariant, `Δω` is returned in that frame).
//!
//! `n` is the direction of the impulse the hand applies to the target (from the hand into
//! the target, against the approach). In the report, the first contact imparts
//! `P = m_t·(v_t − v_t')` (its target velocities before and after, approach frame).
//!
//! Problem-file form (`target.geometry`, with `target.mass` the body's mass `m`):
//!
//! ```json
//! {"inertia": [[40, 0, 0], [0, 50, 0], [0, 0, 30]],
//!  "contact_point": [0.5, 0.2, 0.0], "normal": [-1, 0, 0]}
//! ```

use crate::error::{Error, Result, check_range, limit, number};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Relative asymmetry `|J_ij − J_ji| / max|J|` tolerated in an inertia tensor.
pub const SYMMETRY_TOLERANCE: f64 = 1e-9;
/// Relative slack allowed in the triangle inequality of the principal moments.
pub const TRIANGLE_TOLERANCE: f64 = 1e-9;
/// Largest absolute entry of an inertia tensor accepted, kg·m².
pub const MAX_INERTIA: f64 = 1e12;
/// Largest absolute coordinate of a contact point accepted, m.
pub const MAX_LENGTH: f64 = 1e4;

/// The `target.geometry` section: inertia tensor, contact point and normal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetGeometry {
    /// Inertia tensor `J` about the centre of mass, kg·m², rows: symmetric positive
    /// definite, principal moments obeying the triangle inequality.
    pub inertia: [[f64; 3]; 3],
    /// Contact point `r` relative to the centre of mass, m.
    pub contact_point: [f64; 3],
    /// Contact normal `n` (any nonzero length; normalised before use): the direction of
    /// the impulse on the target.
    pub normal: [f64; 3],
}

const FIELD: &str = "target.geometry";

impl TargetGeometry {
    /// A geometry; call [`TargetGeometry::validate`] before use.
    pub fn new(inertia: [[f64; 3]; 3], contact_point: [f64; 3], normal: [f64; 3]) -> Self {
        TargetGeometry {
            inertia,
            contact_point,
            normal,
        }
    }

    /// `J` as a matrix.
    pub fn inertia_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.inertia[i][j])
    }

    /// `r` as a vector, m.
    pub fn contact_point_vector(&self) -> Vector3<f64> {
        Vector3::from(self.contact_point)
    }

    /// The unit normal `n` (validated nonzero first). The vector is divided by its
    /// largest absolute component before it is normalised, so that any finite nonzero
    /// length is accepted: `[1e308, 1e308, 0]` (whose norm overflows) and `[1e-320, 0, 0]`
    /// (whose square underflows) are directions like any other.
    pub fn unit_normal(&self) -> Result<Vector3<f64>> {
        let v = Vector3::from(self.normal);
        let scale = v.amax();
        if !(scale.is_finite() && scale > 0.0) || v.iter().any(|x| !x.is_finite()) {
            return Err(Error::invalid(
                format!("{FIELD}.normal"),
                format!("{:?}", self.normal),
                "three finite numbers, not all zero",
            ));
        }
        let v = v / scale;
        Ok(v / v.norm())
    }

    /// Checks `J` (finite, symmetric to [`SYMMETRY_TOLERANCE`], positive definite,
    /// principal moments with `λ_i ≤ λ_j + λ_k`), `r` (finite) and `n` (finite, nonzero).
    pub fn validate(&self) -> Result<()> {
        let j = self.inertia_matrix();
        let shown = format!("{:?}", self.inertia);
        let bad = |expected: &str| Error::invalid(format!("{FIELD}.inertia"), &shown, expected);
        if j.iter().any(|x| !x.is_finite() || x.abs() > MAX_INERTIA) {
            return Err(bad(&format!(
                "a 3×3 array of finite numbers of magnitude at most {} kg·m²",
                limit(MAX_INERTIA)
            )));
        }
        let scale = j.amax();
        if (j - j.transpose()).amax() > SYMMETRY_TOLERANCE * scale {
            return Err(bad("a symmetric matrix (J[i][j] = J[j][i])"));
        }
        let sym = 0.5 * (j + j.transpose());
        let eig = sym.symmetric_eigenvalues();
        let min = eig.min();
        if min.is_nan() || min <= 1e-14 * scale || sym.cholesky().is_none() {
            return Err(bad(&format!(
                "a positive definite matrix (its principal moments are {:?} kg·m²)",
                eig.as_slice()
            )));
        }
        let sum = eig.sum();
        for &l in eig.iter() {
            if l > (sum - l) * (1.0 + TRIANGLE_TOLERANCE) {
                return Err(bad(&format!(
                    "the inertia of a rigid body: each principal moment at most the sum of \
                     the other two (they are {:?} kg·m²)",
                    eig.as_slice()
                )));
            }
        }
        for (i, &x) in self.contact_point.iter().enumerate() {
            check_range(
                &format!("{FIELD}.contact_point[{i}]"),
                x,
                -MAX_LENGTH,
                false,
                MAX_LENGTH,
                "m",
            )?;
        }
        self.unit_normal().map(|_| ())
    }

    /// The lever `r × n` (m) of a unit normal impulse about the centre of mass.
    pub fn lever(&self) -> Result<Vector3<f64>> {
        Ok(self.contact_point_vector().cross(&self.unit_normal()?))
    }

    /// `J⁻¹·(r × n)`, rad/s per N·s: the spin a unit normal impulse imparts.
    fn spin_per_impulse(&self) -> Result<Vector3<f64>> {
        self.validate()?;
        let j = self.inertia_matrix();
        let sym = 0.5 * (j + j.transpose());
        let chol = sym
            .cholesky()
            .ok_or_else(|| Error::invalid(format!("{FIELD}.inertia"), "", "positive definite"))?;
        Ok(chol.solve(&self.lever()?))
    }

    /// The effective mass along the normal of a body of mass `m` (kg):
    /// `m_eff = 1 / (1/m + (r×n)ᵀ·J⁻¹·(r×n))`, kg.
    pub fn effective_mass(&self, mass: f64) -> Result<f64> {
        check_range(
            "target.mass",
            mass,
            crate::model::MIN_MASS,
            false,
            crate::model::MAX_MASS,
            "kg",
        )?;
        let w = self.spin_per_impulse()?;
        let lever = self.lever()?;
        let m_eff = 1.0 / (1.0 / mass + lever.dot(&w));
        if !(m_eff.is_finite() && m_eff >= crate::model::MIN_MASS) {
            // Principal moments tiny for the lever of the contact point: the inertia is
            // at fault, not the target's mass.
            let j = self.inertia_matrix();
            let eig = (0.5 * (j + j.transpose())).symmetric_eigenvalues();
            let outcome = if m_eff.is_finite() {
                format!("leave {} kg", number(m_eff))
            } else {
                "are too small to invert".to_string()
            };
            return Err(Error::invalid(
                format!("{FIELD}.inertia"),
                format!("{:?}", self.inertia),
                format!(
                    "principal moments that leave the body of {} kg an effective mass of at \
                     least {} kg along the normal at the contact point {:?} m (its principal \
                     moments {:?} kg·m² {outcome})",
                    number(mass),
                    limit(crate::model::MIN_MASS),
                    self.contact_point,
                    eig.as_slice(),
                ),
            ));
        }
        Ok(m_eff)
    }

    /// The angular velocity change `Δω = J⁻¹·(r × n)·P` (rad/s, in the frame of `J`) that a
    /// normal impulse `P` (N·s, on the target along `n`) imparts.
    pub fn spin_imparted(&self, impulse: f64) -> Result<Vector3<f64>> {
        if !impulse.is_finite() {
            return Err(Error::invalid("impulse", impulse, "a finite number (N·s)"));
        }
        Ok(self.spin_per_impulse()? * impulse)
    }
}

/// A rigid target: its mass and geometry.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RigidTarget {
    /// Mass `m`, kg.
    pub mass: f64,
    /// Inertia, contact point and normal.
    pub geometry: TargetGeometry,
}

/// What the report shows of a rigid target's first contact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ImpartedMotion {
    /// Normal impulse on the target `P = m_eff·(v_t − v_t')`, N·s.
    pub impulse: f64,
    /// Change of the centre of mass velocity `P·n/m`, m/s.
    pub velocity_change: [f64; 3],
    /// Change of the angular velocity `J⁻¹·(r×n)·P`, rad/s.
    pub spin: [f64; 3],
    /// `|Δω|`, rad/s.
    pub spin_rate: f64,
}

impl RigidTarget {
    /// A rigid target, validated.
    pub fn new(mass: f64, geometry: TargetGeometry) -> Result<Self> {
        let t = RigidTarget { mass, geometry };
        t.effective_mass()?;
        Ok(t)
    }

    /// The effective mass along the normal, kg (the scenario's `m_t`).
    pub fn effective_mass(&self) -> Result<f64> {
        self.geometry.effective_mass(self.mass)
    }

    /// The motion a contact imparts whose target velocities (approach frame, along the
    /// normal) are `before` and `after`, m/s: `P = m_eff·(before − after)`.
    pub fn imparted(&self, before: f64, after: f64) -> Result<ImpartedMotion> {
        let m_eff = self.effective_mass()?;
        let impulse = m_eff * (before - after);
        let spin = self.geometry.spin_imparted(impulse)?;
        let n = self.geometry.unit_normal()?;
        Ok(ImpartedMotion {
            impulse,
            velocity_change: (n * (impulse / self.mass)).into(),
            spin: spin.into(),
            spin_rate: spin.norm(),
        })
    }
}
