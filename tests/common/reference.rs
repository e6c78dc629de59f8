//! Independent reference integrator for the first contact of the 1-D linear
//! impedance/contact model: adaptive Dormand-Prince 5(4) with dense output and a
//! Brent root-finder for the end-of-contact event and, as the exact engine reports them,
//! the largest penetration, the peak force and the sticky test. Std only; no closed
//! forms.
#![allow(dead_code)]

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefRule {
    Penetration,
    Force,
}

#[derive(Clone, Copy, Debug)]
pub struct RefScenario {
    pub mi: f64,
    pub di: f64,
    pub ki: f64,
    pub mt: f64,
    pub v0: f64,
    pub kc: f64,
    pub dc: f64,
    pub rule: RefRule,
}

#[derive(Clone, Copy, Debug)]
pub struct RefFirstContact {
    pub end: f64,
    pub state_at_end: [f64; 4],
    pub e_r: f64,
    pub steps: usize,
    /// Largest `δ` over the contact (its stationary points located on the dense output
    /// by Brent); `NaN` when not asked for.
    pub max_penetration: f64,
    /// Largest `F = k_c·δ + d_c·δ̇`, from its start, the step ends and the stationary
    /// points of `F`; `NaN` when not asked for.
    pub peak_force: f64,
    /// The hand moved into the target (`ẋ_h > 0`) and later back (`ẋ_h < 0`) at the
    /// step ends during the contact; false when not asked for.
    pub sticky: bool,
}

/// What the reference integrator locates besides the end of the contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefOutputs {
    /// The end and the state there only.
    End,
    /// Also the largest penetration, the peak force and the sticky test: what the exact
    /// engine's first-contact record holds.
    Record,
}

type V4 = [f64; 4];

// Dormand & Prince (1980) tableau, as in Hairer, Norsett & Wanner, Vol. I, Table 5.2.
// Nodes c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1) are not needed: the system is autonomous.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// 5th-order weights (= row 7, FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights b - b^ (b^ = embedded 4th-order weights).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense-output coefficients (Hairer's DOPRI5 continuous extension).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Right-hand side while in contact (the contact force law is applied unconditionally).
fn rhs(s: &RefScenario, x: &V4) -> V4 {
    let [xh, xt, vh, vt] = *x;
    let f = s.kc * (xt - xh) + s.dc * (vt - vh);
    [vh, vt, (f - s.di * vh - s.ki * xh) / s.mi, -f / s.mt]
}

/// lin(y, h, &[(a, k), ...]) = y + h * sum(a * k).
fn lin(y: &V4, h: f64, terms: &[(f64, &V4)]) -> V4 {
    let mut out = *y;
    for (i, o) in out.iter_mut().enumerate() {
        let acc: f64 = terms.iter().map(|(a, k)| a * k[i]).sum();
        *o += h * acc;
    }
    out
}

/// Event function: positive while in contact, crossing to <= 0 at the end.
fn event(s: &RefScenario, x: &V4) -> f64 {
    let delta = x[1] - x[0];
    match s.rule {
        RefRule::Penetration => delta,
        RefRule::Force => {
            let f = s.kc * delta + s.dc * (x[3] - x[2]);
            // F = 0 or delta = 0, whichever comes first.
            f.min(s.kc * delta)
        }
    }
}

/// Dense output of one step: y(theta) = r1 + th*(r2 + th1*(r3 + th*(r4 + th1*r5))).
struct Dense {
    t0: f64,
    h: f64,
    r: [V4; 5],
}

impl Dense {
    fn eval(&self, t: f64) -> V4 {
        let th = (t - self.t0) / self.h;
        let th1 = 1.0 - th;
        let r = &self.r;
        let mut y = [0.0; 4];
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
        }
        y
    }
}

/// Brent's method on [a, b] with g(a) > 0 >= g(b).
fn brent(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64, mut fb: f64) -> f64 {
    if fb == 0.0 {
        return b;
    }
    let (mut c, mut fc) = (a, fa);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5e-14 * b.abs();
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            break;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = d;
            }
        } else {
            d = m;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = g(b);
    }
    b
}

/// Integrate the first contact with adaptive DP5(4) (FSAL, PI step-size control).
/// Error test per component: |err_i| <= atol * scale_i + rtol * max(|y_i|, |y_new_i|),
/// scale = v0/omega for positions, v0 for velocities, omega = sqrt(kc*(1/mi+1/mt)).
/// The end-of-contact event is located on the 4th-order dense output with Brent's
/// method (~1e-14 relative in time), and so are the stationary points of `δ` and `F`.
/// Returns None if the contact has not ended by t_max.
pub fn reference_first_contact(
    s: &RefScenario,
    rtol: f64,
    atol: f64,
    t_max: f64,
) -> Option<RefFirstContact> {
    reference_first_contact_with(s, rtol, atol, t_max, RefOutputs::Record)
}

/// [`reference_first_contact`], locating only what `outputs` asks for.
pub fn reference_first_contact_with(
    s: &RefScenario,
    rtol: f64,
    atol: f64,
    t_max: f64,
    outputs: RefOutputs,
) -> Option<RefFirstContact> {
    let omega = (s.kc * (1.0 / s.mi + 1.0 / s.mt)).sqrt();
    let scale = [s.v0 / omega, s.v0 / omega, s.v0, s.v0];
    let (safe, facmin, facmax, beta): (f64, f64, f64, f64) = (0.9, 0.2, 10.0, 0.04);
    let expo1 = 0.2 - 0.75 * beta;

    let mut t = 0.0;
    let mut y: V4 = [0.0, 0.0, 0.0, s.v0];
    let mut k1 = rhs(s, &y);
    let mut h = 0.01 * rtol.max(1e-16).powf(0.2) / omega;
    let mut facold: f64 = 1e-4;
    let mut rejected = false;
    let mut steps = 0usize;
    // Last sampled point with event > 0 (t = 0 itself has event = 0 or is excluded).
    let mut last_pos: Option<(f64, f64)> = None;
    let mut watch = RefWatch::new(s, &y);

    while t < t_max {
        h = h.min(t_max - t);
        let k2 = rhs(s, &lin(&y, h, &[(A21, &k1)]));
        let k3 = rhs(s, &lin(&y, h, &[(A31, &k1), (A32, &k2)]));
        let k4 = rhs(s, &lin(&y, h, &[(A41, &k1), (A42, &k2), (A43, &k3)]));
        let y5 = lin(&y, h, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]);
        let k5 = rhs(s, &y5);
        let y6 = lin(
            &y,
            h,
            &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
        );
        let k6 = rhs(s, &y6);
        let yn = lin(
            &y,
            h,
            &[(B1, &k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)],
        );
        let k7 = rhs(s, &yn);
        let mut err2 = 0.0;
        for i in 0..4 {
            let ei =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = atol * scale[i] + rtol * y[i].abs().max(yn[i].abs());
            err2 += (ei / sc).powi(2);
        }
        let err = (err2 / 4.0).sqrt();

        if err > 1.0 {
            h *= facmin.max(safe * err.powf(-0.2));
            rejected = true;
            continue;
        }
        steps += 1;
        let mut r4 = [[0.0; 4]; 5];
        for i in 0..4 {
            let ydiff = yn[i] - y[i];
            let bspl = h * k1[i] - ydiff;
            r4[0][i] = y[i];
            r4[1][i] = ydiff;
            r4[2][i] = bspl;
            r4[3][i] = ydiff - h * k7[i] - bspl;
            r4[4][i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        let dense = Dense { t0: t, h, r: r4 };
        let tn = t + h;
        // Scan the step at 4 sub-points for the first downward crossing of the event.
        for j in 1..=4 {
            let (tj, xj) = if j == 4 {
                (tn, yn)
            } else {
                let tj = t + h * j as f64 / 4.0;
                (tj, dense.eval(tj))
            };
            let gj = event(s, &xj);
            if gj > 0.0 {
                last_pos = Some((tj, gj));
            } else if let Some((ta, ga)) = last_pos {
                let g = |tt: f64| event(s, &dense.eval(tt));
                let te = brent(g, ta, tj, ga, gj);
                let xe = dense.eval(te);
                if outputs == RefOutputs::Record {
                    watch.step(s, &dense, (t, y, k1), (te, xe, rhs(s, &xe)));
                }
                return Some(RefFirstContact {
                    end: te,
                    state_at_end: xe,
                    e_r: -xe[3] / s.v0,
                    steps,
                    max_penetration: watch.value(outputs, watch.max_penetration),
                    peak_force: watch.value(outputs, watch.peak_force),
                    sticky: outputs == RefOutputs::Record && watch.sticky,
                });
            }
        }
        if outputs == RefOutputs::Record {
            watch.step(s, &dense, (t, y, k1), (tn, yn, k7));
        }
        // PI step-size control (Hairer's DOPRI5).
        let fac = (err.max(1e-16).powf(expo1) / facold.powf(beta) / safe)
            .clamp(1.0 / facmax, 1.0 / facmin);
        let mut hnew = h / fac;
        if rejected {
            hnew = hnew.min(h);
        }
        facold = err.max(1e-4);
        rejected = false;
        t = tn;
        y = yn;
        k1 = k7;
        h = hnew;
    }
    None
}

/// The extremes of a contact, from the step ends and the stationary points between them.
struct RefWatch {
    max_penetration: f64,
    peak_force: f64,
    pushed: bool,
    sticky: bool,
}

fn force(s: &RefScenario, x: &V4) -> f64 {
    s.kc * (x[1] - x[0]) + s.dc * (x[3] - x[2])
}

/// dF/dt = k_c·δ̇ + d_c·δ̈ from a state and its derivative `k = rhs(x)`.
fn force_rate(s: &RefScenario, x: &V4, k: &V4) -> f64 {
    s.kc * (x[3] - x[2]) + s.dc * (k[3] - k[2])
}

impl RefWatch {
    fn new(s: &RefScenario, y0: &V4) -> Self {
        RefWatch {
            max_penetration: y0[1] - y0[0],
            peak_force: force(s, y0),
            pushed: false,
            sticky: false,
        }
    }

    fn value(&self, outputs: RefOutputs, v: f64) -> f64 {
        if outputs == RefOutputs::Record {
            v
        } else {
            f64::NAN
        }
    }

    /// Over one step (or its part up to the end of the contact), from `a` to `b`, each
    /// a time, the state and its derivative (the integrator's stages give them): a
    /// stationary maximum of δ or F in between (its rate falling through 0) is located
    /// by Brent on the dense output, as an integrator's event function would be.
    fn step(
        &mut self,
        s: &RefScenario,
        dense: &Dense,
        (ta, xa, ka): (f64, V4, V4),
        (tb, xb, kb): (f64, V4, V4),
    ) {
        let rate = |x: &V4| x[3] - x[2];
        let (ra, rb) = (rate(&xa), rate(&xb));
        if ra > 0.0 && rb <= 0.0 {
            let tm = brent(|t| rate(&dense.eval(t)), ta, tb, ra, rb);
            let xm = dense.eval(tm);
            self.max_penetration = self.max_penetration.max(xm[1] - xm[0]);
        }
        let (fa, fb) = (force_rate(s, &xa, &ka), force_rate(s, &xb, &kb));
        if fa > 0.0 && fb <= 0.0 {
            let f_rate = |t: f64| {
                let x = dense.eval(t);
                force_rate(s, &x, &rhs(s, &x))
            };
            let tm = brent(f_rate, ta, tb, fa, fb);
            self.peak_force = self.peak_force.max(force(s, &dense.eval(tm)));
        }
        self.max_penetration = self.max_penetration.max(xb[1] - xb[0]);
        self.peak_force = self.peak_force.max(force(s, &xb));
        if xb[2] > 0.0 {
            self.pushed = true;
        } else if xb[2] < 0.0 && self.pushed {
            self.sticky = true;
        }
    }
}

/// Mechanical energy, counting the impedance spring and (while delta > 0) the contact spring.
pub fn reference_energy(s: &RefScenario, x: &[f64; 4]) -> f64 {
    let [xh, xt, vh, vt] = *x;
    let delta = xt - xh;
    let contact = if delta > 0.0 {
        0.5 * s.kc * delta * delta
    } else {
        0.0
    };
    0.5 * s.mi * vh * vh + 0.5 * s.mt * vt * vt + 0.5 * s.ki * xh * xh + contact
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn mass(mi: f64, mt: f64, kc: f64, dc: f64, rule: RefRule) -> RefScenario {
        RefScenario {
            mi,
            di: 0.0,
            ki: 0.0,
            mt,
            v0: 0.3,
            kc,
            dc,
            rule,
        }
    }

    #[test]
    fn two_mass_elastic() {
        for (mi, mt) in [(10.0, 50.0), (50.0, 10.0), (7.0, 7.0)] {
            let s = mass(mi, mt, 5.0e4, 0.0, RefRule::Penetration);
            let dur = PI / (s.kc * (mi + mt) / (mi * mt)).sqrt();
            assert!(reference_first_contact(&s, 1e-12, 1e-12, 0.5 * dur).is_none());
            let r = reference_first_contact(&s, 1e-12, 1e-12, 10.0).unwrap();
            let (dev, ddur) = (r.e_r - (mi - mt) / (mi + mt), r.end - dur);
            println!("elastic {mi}/{mt}: e_r dev {dev:e}, duration dev {ddur:e}");
            assert!(dev.abs() < 1e-10, "{r:?}");
            assert!(ddur.abs() < 1e-10 * dur, "{} vs {dur}", r.end);
        }
    }

    fn damped(rule: RefRule) -> Vec<(RefScenario, f64)> {
        let mut out = Vec::new();
        for (mi, mt, dc) in [
            (10.0, 50.0, 30.0),
            (50.0, 10.0, 400.0),
            (5.0, 5.0, 200.0),
            (5.0, 5.0, 600.0),
        ] {
            let s = mass(mi, mt, 5.0e4, dc, rule);
            let mr = mi * mt / (mi + mt);
            let r = reference_first_contact(&s, 1e-12, 1e-12, 10.0).unwrap();
            let (beta, w0) = (dc / (2.0 * mr), (s.kc / mr).sqrt());
            let e = match rule {
                RefRule::Penetration => {
                    let z = beta / w0;
                    (-PI * z / (1.0 - z * z).sqrt()).exp()
                }
                RefRule::Force => {
                    let w = (w0 * w0 - beta * beta).sqrt();
                    (-(beta / w) * (2.0 * beta * w).atan2(beta * beta - w * w)).exp()
                }
            };
            out.push((s, r.e_r - (e * mi - mt) / (mi + mt)));
        }
        out
    }

    #[test]
    fn damped_mass_penetration() {
        for (s, d) in damped(RefRule::Penetration) {
            println!("penetration dc={}: dev {d:e}", s.dc);
            assert!(d.abs() < 1e-10, "{s:?}: {d}");
        }
    }

    #[test]
    fn damped_mass_force() {
        for (s, d) in damped(RefRule::Force) {
            println!("force dc={}: dev {d:e}", s.dc);
            assert!(d.abs() < 1e-9, "{s:?}: {d}");
        }
    }

    #[test]
    fn paper_case() {
        let s = RefScenario {
            mi: 10.0,
            di: 300.0,
            ki: 50.0,
            mt: 50.0,
            v0: 0.1,
            kc: 5.0e4,
            dc: 30.0,
            rule: RefRule::Penetration,
        };
        let a = reference_first_contact(&s, 1e-10, 1e-10, 10.0).unwrap();
        let b = reference_first_contact(&s, 1e-13, 1e-13, 10.0).unwrap();
        for (tol, r) in [(1e-10, &a), (1e-13, &b)] {
            let (e, t, n) = (r.e_r, r.end, r.steps);
            println!("rtol {tol:e}: e_r = {e:.14}, end = {t:.14}, steps = {n}");
        }
        assert!((a.e_r - b.e_r).abs() < 1e-10);
        assert!((b.e_r + 0.5677).abs() < 5e-4 && (b.end - 0.053).abs() < 2e-3);
    }

    #[test]
    fn energy_conserved() {
        let mut s = mass(10.0, 50.0, 5.0e4, 0.0, RefRule::Penetration);
        s.ki = 50.0;
        let r = reference_first_contact(&s, 1e-12, 1e-12, 10.0).unwrap();
        let e0 = 0.5 * s.mt * s.v0 * s.v0;
        let e1 = reference_energy(&s, &r.state_at_end);
        println!("energy rel dev {:e}", (e1 - e0) / e0);
        assert!(((e1 - e0) / e0).abs() < 1e-10, "{e0} {e1}");
    }
}
