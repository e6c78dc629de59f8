//! Scalar numerical building blocks: bracketed root-finding, bracketed minimisation,
//! Gauss–Legendre quadrature and the exact damped-oscillator propagator.
//!
//! Everything here is deterministic and allocation-free except the quadrature tables.

/// Brent's method (Brent 1973, "zeroin") for a root of `f` in `[a, b]`, where
/// `f(a)` and `f(b)` have opposite signs (or one is zero). Stops when the bracket is
/// below `xtol + 4·ε·|x|`. Returns `None` if the values do not bracket a root.
pub fn brent_root(
    mut f: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    xtol: f64,
) -> Option<f64> {
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() || !fa.is_finite() || !fb.is_finite() {
        return None;
    }
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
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
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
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
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
    }
    Some(b)
}

/// Safeguarded Newton's method for a root of `f` in `[a, b]`, where `f` returns the value
/// and the derivative and `fa`, `fb` have opposite signs (or one is zero). A Newton step
/// that leaves the bracket, or does not halve the residual after a bisection would have,
/// is replaced by bisection, so it converges like bisection at worst and quadratically
/// near a simple root. Stops when the step is below `xtol + 2ε·|x|`. Returns `None` if
/// the values do not bracket a root.
// The plain safeguarded Newton iteration the Halley one is built from and tested against.
#[cfg_attr(not(test), allow(dead_code))]
pub fn newton_root(
    mut f: impl FnMut(f64) -> (f64, f64),
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    xtol: f64,
) -> Option<f64> {
    let jet = |x: f64| {
        let (v, d) = f(x);
        [v, d, 0.0]
    };
    halley_root(jet, a, b, fa, fb, xtol, None)
}

/// Halley's method, safeguarded as [`newton_root`] is, for a root of `f` in `[a, b]`,
/// where `f` returns the value and its first two derivatives: the step
/// `−2·f·f′/(2·f′² − f·f″)` converges cubically near a simple root (with `f″ = 0` it is
/// Newton's step). The search starts at `start` where it lies strictly inside the
/// bracket, else at the secant point of the ends: a good start only saves evaluations,
/// the bracket, the safeguards and the stopping rule being the same. Returns `None` if
/// the values do not bracket a root.
pub fn halley_root(
    mut f: impl FnMut(f64) -> [f64; 3],
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    xtol: f64,
    start: Option<f64>,
) -> Option<f64> {
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() || !fa.is_finite() || !fb.is_finite() {
        return None;
    }
    // Orient so that f(lo) < 0 < f(hi).
    let (mut lo, mut hi) = if fa < 0.0 { (a, b) } else { (b, a) };
    let (left, right) = (a.min(b), a.max(b));
    // Start from the given point, else the secant point (exact for a linear f).
    let mut x = match start {
        Some(x) if x > left && x < right => x,
        _ => a - fa * (b - a) / (fb - fa),
    };
    if !(x > left && x < right) {
        x = 0.5 * (a + b);
    }
    let mut last_step = (b - a).abs();
    for _ in 0..100 {
        let [fx, dfx, ddfx] = f(x);
        if fx == 0.0 {
            return Some(x);
        }
        if fx < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let tol = xtol + 2.0 * f64::EPSILON * x.abs();
        // Halley's step, or Newton's where Halley's denominator would turn it around.
        let den = 2.0 * dfx * dfx - fx * ddfx;
        let next = if den > 0.0 {
            x - 2.0 * fx * dfx / den
        } else {
            x - fx / dfx
        };
        // Converged: the correction is below the tolerance. (Testing this before the
        // bracket test matters: at a root computed to full precision the correction may
        // be exactly 0, `next == x` sits on the bracket's end, and a bisection of the
        // whole bracket would follow.)
        if next.is_finite() && (next - x).abs() <= tol {
            // The last point evaluated, within `tol` of the root (callers may reuse what
            // they computed there).
            return Some(x);
        }
        let inside = next.is_finite() && (next - lo) * (next - hi) < 0.0;
        let step = if inside && (next - x).abs() < 0.5 * last_step {
            next - x
        } else {
            0.5 * (lo + hi) - x
        };
        last_step = step.abs();
        x += step;
        if step.abs() <= tol || (hi - lo).abs() <= tol {
            return Some(x);
        }
    }
    Some(x)
}

/// Whether the error a root-finding step of size `step` leaves, close in (where the
/// step's own size is the error it corrects), is at most `tol`, from the function's first
/// three derivatives at the point it was taken from: the error is
/// `|f″²/(4f′²) − f‴/(6f′)|·step³` after Halley's step and `|f″/(2f′)|·step²` after
/// Newton's (`halley` false). Tested with the powers of `f′` multiplied over, without a
/// division: it runs once per iteration, on the critical path of every event search.
pub(crate) fn error_after_step_within(
    halley: bool,
    [d1, d2, d3]: [f64; 3],
    step: f64,
    tol: f64,
) -> bool {
    let s = step.abs();
    if halley {
        (0.25 * d2 * d2 - d1 * d3 * (1.0 / 6.0)).abs() * (s * s * s) <= tol * (d1 * d1)
    } else {
        (0.5 * d2).abs() * (s * s) <= tol * d1.abs()
    }
}

/// The root in `(0, 1)` of the cubic Hermite interpolant of a function from its values
/// `ga`, `gb` and derivatives `da`, `db` (with respect to the interval's own variable) at
/// the ends of `[0, 1]`, by Halley's method from the secant point: within about
/// `max|g⁗|/384` of the function's root, a start for [`halley_root`]. `None` if the ends
/// do not bracket a root or the iterates leave the interval.
pub fn cubic_hermite_root(ga: f64, da: f64, gb: f64, db: f64) -> Option<f64> {
    if ga.signum() == gb.signum() || ga == 0.0 || gb == 0.0 {
        return None;
    }
    // p(u) = ga + da·u + c2·u² + c3·u³.
    let c2 = 3.0 * (gb - ga) - 2.0 * da - db;
    let c3 = 2.0 * (ga - gb) + da + db;
    let mut u = ga / (ga - gb);
    for _ in 0..8 {
        let p = ga + u * (da + u * (c2 + u * c3));
        let dp = da + u * (2.0 * c2 + u * 3.0 * c3);
        let ddp = 2.0 * c2 + 6.0 * c3 * u;
        let den = 2.0 * dp * dp - p * ddp;
        let halley = den > 0.0;
        let step = if halley { 2.0 * p * dp / den } else { p / dp };
        u -= step;
        if !(u > 0.0 && u < 1.0) {
            return None;
        }
        // The interpolant is only a few 1e-3 of the interval off the function: its own
        // root need not be found more closely than 1e-3.
        if step.abs() <= 1e-3 || error_after_step_within(halley, [dp, ddp, 6.0 * c3], step, 1e-4) {
            break;
        }
    }
    Some(u)
}

/// Golden-section search with parabolic steps (Brent's `fmin`) for the minimum of `f`
/// on `[a, b]`. Returns `(x_min, f(x_min))`, to `xtol + ε·|x|`.
pub fn brent_min(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, xtol: f64) -> (f64, f64) {
    const GOLD: f64 = 0.381_966_011_250_105_1;
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x = a + GOLD * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0_f64, 0.0_f64);
    for _ in 0..200 {
        let xm = 0.5 * (a + b);
        let tol1 = f64::EPSILON.sqrt() * x.abs() * 1e-4 + xtol / 3.0;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = d;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = GOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || v == x || v == w {
                v = u;
                fv = fu;
            }
        }
    }
    (x, fx)
}

/// Nodes and weights of the `n`-point Gauss–Legendre rule on `[-1, 1]`, computed by
/// Newton's method on the Legendre polynomial to machine precision.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let nf = n as f64;
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 {
                1.0
            } else if n == 1 {
                z
            } else {
                p1
            };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = nf * (z * pn - pm) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (x, w)
}

/// The exact propagator of the damped oscillator `m·ẍ + d·ẋ + k·x = 0` over time `t`:
/// returns the 2×2 matrix `exp(M·t)` with `M = [[0, 1], [−k/m, −d/m]]`, for every damping
/// regime (under-, critically and over-damped) without cancellation.
///
/// With `σ = −d/(2m)` and `Δ² = σ² − k/m`, `exp(M·t) = e^{σt}·(C·I + S·N)` where
/// `N = M − σI`, `C = cosh(Δt)` and `S = sinh(Δt)/Δ` (both even in `Δ`, hence real:
/// `cos(ω_d t)` and `sin(ω_d t)/ω_d` when `Δ² < 0`, `1` and `t` when `Δ = 0`).
pub fn oscillator_propagator(m: f64, d: f64, k: f64, t: f64) -> [[f64; 2]; 2] {
    Oscillator::new(m, d, k).propagator(t)
}

/// The damped oscillator `m·ẍ + d·ẋ + k·x = 0` with what its propagator
/// ([`oscillator_propagator`]) takes from `m, d, k` alone computed once: `σ`, `k/m`,
/// `Δ²` and `sqrt|Δ²|`, for many times `t` (the same numbers as
/// [`oscillator_propagator`] at each).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillator {
    sigma: f64,
    w2: f64,
    delta2: f64,
    /// `Δ` when over-damped, `ω_d` when under-damped, 0 when critical.
    rate: f64,
}

impl Oscillator {
    /// The oscillator of mass `m`, damping `d` and stiffness `k`.
    pub fn new(m: f64, d: f64, k: f64) -> Self {
        let sigma = -0.5 * d / m;
        let w2 = k / m;
        let delta2 = sigma * sigma - w2;
        let rate = if delta2 > 0.0 {
            delta2.sqrt()
        } else if delta2 < 0.0 {
            (-delta2).sqrt()
        } else {
            0.0
        };
        Oscillator {
            sigma,
            w2,
            delta2,
            rate,
        }
    }

    /// `σ = −d/(2m)`, 1/s.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// `k/m`, 1/s².
    pub fn k_over_m(&self) -> f64 {
        self.w2
    }

    /// `Δ² = σ² − k/m`, 1/s²: positive when over-damped, negative when under-damped.
    pub fn delta2(&self) -> f64 {
        self.delta2
    }

    /// `sqrt|Δ²|`, 1/s: `Δ` when over-damped, `ω_d` when under-damped, 0 when critical.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// `exp(M·t)`, [`oscillator_propagator`].
    #[inline]
    pub fn propagator(&self, t: f64) -> [[f64; 2]; 2] {
        let Oscillator {
            sigma,
            w2,
            delta2,
            rate,
        } = *self;
        // ec = e^{σt}·C, es = e^{σt}·S.
        let (ec, es) = if delta2 > 0.0 {
            let delta = rate;
            let lo = ((sigma - delta) * t).exp();
            let hi = ((sigma + delta) * t).exp();
            // (hi − lo)/(2Δ), without cancellation for small Δt and without 0·∞ for large Δt.
            let es = if delta * t < 0.5 {
                lo * (2.0 * delta * t).exp_m1() / (2.0 * delta)
            } else {
                (hi - lo) / (2.0 * delta)
            };
            (0.5 * (hi + lo), es)
        } else if delta2 < 0.0 {
            let wd = rate;
            let env = (sigma * t).exp();
            let (sin, cos) = libm::sincos(wd * t);
            (env * cos, env * sin / wd)
        } else {
            let env = (sigma * t).exp();
            (env, env * t)
        };
        // N = [[−σ, 1], [−k/m, σ]].
        [[ec - sigma * es, es], [-w2 * es, ec + sigma * es]]
    }
}

/// The first time `t > 0` at which the velocity of the damped oscillator
/// `m·ẍ + d·ẋ + k·x = 0` (`k > 0`) started at `(x0, v0)` vanishes, in closed form; `None`
/// if it never does (an over-damped oscillator heading back without overshoot).
///
/// With the notation of [`oscillator_propagator`], `ẋ(t) = e^{σt}·(v0·C + β·S)` with
/// `β = σ·v0 − (k/m)·x0`, so the zero solves `tan(ω_d t) = −v0·ω_d/β` (under-damped: the
/// first positive branch), `tanh(Δt) = −v0·Δ/β` (over-damped: one zero at most) or
/// `t = −v0/β` (critical), each the limit of the others as `Δ → 0`.
pub fn oscillator_velocity_zero(m: f64, d: f64, k: f64, x0: f64, v0: f64) -> Option<f64> {
    let sigma = -0.5 * d / m;
    let w2 = k / m;
    let delta2 = sigma * sigma - w2;
    let beta = sigma * v0 - w2 * x0;
    let t = if delta2 < 0.0 {
        // v0·cos(ωt) + (β/ω)·sin(ωt) = R·sin(ωt + φ): zero where ωt + φ is a multiple of π.
        let w = (-delta2).sqrt();
        let phi = v0.atan2(beta / w);
        let theta = (std::f64::consts::PI - phi).rem_euclid(std::f64::consts::PI);
        let theta = if theta > 0.0 {
            theta
        } else {
            std::f64::consts::PI
        };
        theta / w
    } else {
        let delta = delta2.sqrt();
        let z = -v0 * delta / beta;
        if delta == 0.0 {
            -v0 / beta
        } else if z > 0.0 && z < 1.0 {
            z.atanh() / delta
        } else {
            return None;
        }
    };
    (t.is_finite() && t > 0.0).then_some(t)
}

/// The largest `|x(t)|`, `t ≥ 0`, of the damped oscillator `m·ẍ + d·ẋ + k·x = 0` started
/// at `(x0, v0)`; `None` if unbounded (`k = d = 0` and `v0 ≠ 0`).
pub fn oscillator_sup(m: f64, d: f64, k: f64, x0: f64, v0: f64) -> Option<f64> {
    let (xh, vh) = (x0, v0);
    if k == 0.0 {
        return if d > 0.0 {
            Some(xh.abs().max((xh + vh * m / d).abs()))
        } else if vh == 0.0 {
            Some(xh.abs())
        } else {
            None
        };
    }
    // With k > 0 the later extremes shrink (the energy at an extreme is k·x²/2 and
    // does not grow), so the sup is at the start or at the first zero of ẋ.
    let mut best = xh.abs();
    if vh == 0.0 {
        return Some(best);
    }
    if let Some(t) = oscillator_velocity_zero(m, d, k, xh, vh) {
        let q = oscillator_propagator(m, d, k, t);
        best = best.max((q[0][0] * xh + q[0][1] * vh).abs());
    }
    Some(best)
}

/// Whether the processor runs code compiled for 256-bit vectors (AVX2 and FMA): the
/// averages' quadrature loops over blocks of four nodes then take one instruction a block
/// instead of two, with the same numbers. Rust neither fuses a product and a sum into an FMA nor
/// reorders a sum unless told to (`mul_add` rounds once on every path), so each lane
/// does the IEEE operations of the baseline build, in the same order. A function that
/// uses it has a twin with `#[target_feature(enable = "avx2,fma")]`, and both call one
/// `#[inline(always)]` body, so that all of the body is compiled for each.
/// (Only on x86-64: elsewhere there is no twin.)
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn has_wide_vectors() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_cos_root() {
        let r = brent_root(f64::cos, 1.0, 2.0, 1f64.cos(), 2f64.cos(), 1e-15).unwrap();
        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 1e-14);
        assert!(brent_root(f64::cos, 0.0, 1.0, 1.0, 1f64.cos(), 1e-15).is_none());
    }

    #[test]
    fn newton_finds_roots_and_survives_bad_derivatives() {
        let f = |x: f64| (x.cos(), -x.sin());
        let r = newton_root(f, 1.0, 2.0, 1f64.cos(), 2f64.cos(), 1e-15).unwrap();
        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 1e-14);
        // A cube root's derivative vanishes at the root: bisection takes over.
        let g = |x: f64| (x.cbrt(), 1.0 / (3.0 * x.cbrt().powi(2)));
        let r = newton_root(g, -1.0, 2.0, -1.0, 2f64.cbrt(), 1e-12).unwrap();
        assert!(r.abs() < 1e-11, "{r}");
        assert!(newton_root(f, 0.0, 1.0, 1.0, 1f64.cos(), 1e-15).is_none());
    }

    #[test]
    fn halley_converges_cubically_from_a_hermite_start() {
        // cos on [1, 2]: from the cubic Hermite start (within 1e-2 of π/2) Halley needs
        // three evaluations to 1e-15.
        let (a, b) = (1.0_f64, 2.0_f64);
        let u = cubic_hermite_root(a.cos(), -a.sin(), b.cos(), -b.sin()).unwrap();
        assert!((a + u - std::f64::consts::FRAC_PI_2).abs() < 1e-2, "{u}");
        let mut evals = 0;
        let f = |x: f64| {
            evals += 1;
            [x.cos(), -x.sin(), -x.cos()]
        };
        let r = halley_root(f, a, b, a.cos(), b.cos(), 1e-15, Some(a + u)).unwrap();
        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 1e-15, "{r}");
        assert!(evals <= 3, "{evals} evaluations");
        assert!(cubic_hermite_root(1.0, 0.0, 2.0, 0.0).is_none());
    }

    #[test]
    fn oscillator_velocity_zero_is_where_the_propagated_velocity_changes_sign() {
        // Under-, nearly critically, critically and over-damped hands, both directions.
        for (m, d, k) in [
            (10.0, 30.0, 50.0),
            (10.0, 2.0 * (500.0_f64).sqrt() * (1.0 - 1e-9), 50.0),
            (10.0, 2.0 * (500.0_f64).sqrt(), 50.0),
            (10.0, 300.0, 50.0),
        ] {
            for (x0, v0) in [(0.01, 0.2), (-0.02, 0.1), (0.03, -0.01), (0.0, 0.05)] {
                let v = |t: f64| {
                    let p = oscillator_propagator(m, d, k, t);
                    p[1][0] * x0 + p[1][1] * v0
                };
                // Dense sampling up to a few slow time constants.
                let horizon = 20.0 * (d / k).max(m / d).max((m / k).sqrt());
                let n = 200_000;
                let first = (1..=n)
                    .map(|i| horizon * i as f64 / n as f64)
                    .find(|&t| v(t).signum() != v0.signum());
                // A nearly critical hand's next zero may come ages later, when nothing is
                // left of the motion: beyond the sampled horizon it counts as none.
                let zero = oscillator_velocity_zero(m, d, k, x0, v0).filter(|&t| t <= horizon);
                match (zero, first) {
                    (Some(t), Some(s)) => {
                        assert!(
                            (t - s).abs() <= 2.0 * horizon / n as f64,
                            "{m} {d} {k}: {t} vs {s}"
                        );
                        assert!(v(t).abs() <= 1e-12 * v0.abs().max(1e-3), "{}", v(t));
                    }
                    (None, None) => {}
                    (a, b) => panic!("{m} {d} {k} {x0} {v0}: {a:?} vs sampled {b:?}"),
                }
            }
        }
    }

    #[test]
    fn newton_stops_when_its_correction_vanishes_at_a_bracket_end() {
        // At the root the value is a hair positive and the correction rounds to 0, so
        // the Newton point equals the new upper end of the bracket: that is convergence,
        // not a reason to bisect the whole bracket (which once cost 28 evaluations).
        let mut evals = 0;
        let f = |x: f64| {
            evals += 1;
            let v = if (x - 0.3).abs() < 1e-15 {
                1e-30
            } else {
                x - 0.3
            };
            (v, 1.0)
        };
        let r = newton_root(f, 0.0, 1.0, -0.3, 0.7, 1e-15).unwrap();
        assert!((r - 0.3).abs() < 1e-15, "{r}");
        assert!(evals <= 3, "{evals} evaluations");
    }

    #[test]
    fn brent_min_finds_parabola_minimum() {
        let (x, fx) = brent_min(|x| (x - 0.3).powi(2) + 1.0, 0.0, 1.0, 1e-12);
        assert!((x - 0.3).abs() < 1e-7, "{x}");
        assert!((fx - 1.0).abs() < 1e-13);
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in [1, 2, 5, 8, 10] {
            let (x, w) = gauss_legendre(n);
            for p in 0..(2 * n) {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(p as i32)).sum();
                let exact = if p % 2 == 1 {
                    0.0
                } else {
                    2.0 / (p as f64 + 1.0)
                };
                assert!((q - exact).abs() < 1e-14, "n={n} p={p} q={q}");
            }
        }
    }

    #[test]
    fn oscillator_stays_finite_long_after_a_strongly_overdamped_start() {
        // (d/m)·t ≫ 745: e^{(σ−Δ)t} underflows while e^{2Δt} overflows.
        let p = oscillator_propagator(0.01, 1e4, 1.0, 10.0);
        assert!(p.iter().flatten().all(|v| v.is_finite()), "{p:?}");
        // The slow mode e^{−(k/d)t}: x(t) ≈ x0·e^{−1e-3}.
        assert!((p[0][0] - (-1e-3f64).exp()).abs() < 1e-6, "{p:?}");
    }

    #[test]
    fn oscillator_matches_matrix_exponential_in_every_regime() {
        for &(m, d, k) in &[
            (2.0, 0.3, 5.0),
            (2.0, 2.0 * (10.0f64).sqrt(), 5.0),
            (2.0, 40.0, 5.0),
            (1.0, 3.0, 0.0),
            (1.0, 0.0, 0.0),
        ] {
            let t = 0.7;
            let mm = nalgebra::Matrix2::new(0.0, 1.0, -k / m, -d / m);
            let e = (mm * t).exp();
            let p = oscillator_propagator(m, d, k, t);
            for i in 0..2 {
                for j in 0..2 {
                    assert!(
                        (p[i][j] - e[(i, j)]).abs() < 1e-13 * (1.0 + e[(i, j)].abs()),
                        "{m} {d} {k}: {p:?} vs {e}"
                    );
                }
            }
        }
    }
}
