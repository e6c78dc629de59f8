//! The engine interface (docs/physics.md section 2): what differs between contact models.
//!
//! A run is a sequence of phases — apart ([`Mode::Free`]), in contact with the force acting
//! ([`Mode::Active`]), in contact with a clamped force at 0 ([`Mode::Clamped`]) — each
//! ended by an event (contact start, contact end, clamp, unclamp), the horizon, or the
//! motion coming to rest. One run driver ([`crate::simulation`]) owns that loop for
//! every engine: the phase sequence, the contact records, the stop reasons and the
//! stroke. An engine ([`Engine`]) propagates one phase and locates its events; it also
//! builds a trace of a finished run. Engines:
//!
//! - [`exact`]: the linear contact of Eq. (3), each phase solved in closed form;
//! - [`runge_kutta`]: a non-linear [`crate::contact_law::ContactLaw`], integrated in
//!   contact by Dormand–Prince 8(5,3) with dense output, apart in closed form;
//! - [`sampled`]: the realized hand of a sampled controller (docs/physics.md section 11)
//!   against the linear contact, exact between samples;
//! - [`sampled_law`]: the realized hand through a contact law, integrated in contact by
//!   the same Dormand–Prince pair, apart as [`sampled`].
//!
//! Adding an engine is one new module here that implements [`Engine`], plus its
//! `EngineKind` variant and its arm in the driver's dispatch (`simulate_with` and
//! `first_contact_with` in `crate::simulation`). This module uses neither engine: they
//! use it.
//!
//! Every engine works in the equilibrium point's frame with the relative state
//! [`Y`] `= [x_h, δ, ẋ_h, δ̇]` (docs/physics.md section 1).

pub mod exact;
pub mod runge_kutta;
pub mod sampled;
pub mod sampled_law;

use crate::model::{Impedance, State};
use serde::Serialize;

pub use crate::limits::MAX_HORIZON;
/// The automatic horizon is this many times the scenario's slowest time scale.
pub const AUTO_HORIZON_FACTOR: f64 = 200.0;

/// Relative state `[x_h, δ, ẋ_h, δ̇]` in the equilibrium point's frame: hand deflection
/// (m), penetration `δ = x_t − x_h` (m), and their rates (m/s).
pub type Y = [f64; 4];

/// The approach-frame-free [`State`] `[x_h, x_t, ẋ_h, ẋ_t]` of a relative state.
pub fn to_state(y: &Y) -> State {
    State::new(y[0], y[0] + y[1], y[2], y[2] + y[3])
}

/// What acts between the bodies in a phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Apart: no force.
    Free,
    /// In contact, the contact force acting.
    Active,
    /// In contact (`δ > 0`, `penetration` rule) with a clamped force at 0.
    Clamped,
}

impl Mode {
    /// Whether the bodies are in contact.
    pub fn in_contact(&self) -> bool {
        !matches!(self, Mode::Free)
    }
}

/// Running extremes of the open contact, which the driver keeps across its phases (and
/// the stroke across the run) and an engine updates as it propagates a phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Watch {
    /// Largest contact force so far in the contact, N.
    pub peak_force: f64,
    /// Largest penetration so far in the contact, m.
    pub max_penetration: f64,
    /// Largest `|x_h|` so far, m.
    pub stroke: f64,
    /// The hand has moved forward (`ẋ_h − u > 0`) in this contact.
    pub hand_pushed: bool,
    /// The hand then reversed while still in contact (docs/physics.md section 2).
    pub sticky: bool,
}

/// How an engine's phase ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PhaseEnd {
    /// An event at phase time `tau` (s) with state `y`: the next phase is `next`.
    Event {
        /// Phase time of the event, s.
        tau: f64,
        /// State there.
        y: Y,
        /// The mode of the phase that follows.
        next: Mode,
    },
    /// The window ended with state `y`, no event in it.
    Window {
        /// State at the window's end.
        y: Y,
    },
    /// Apart, the gap `−δ` reached the capture depth asked for (docs/physics.md
    /// section 10: the capture window's end) at phase time `tau` with state `y`; the
    /// bodies are still apart.
    Gap {
        /// Phase time, s.
        tau: f64,
        /// State there.
        y: Y,
    },
    /// In contact, the motion decayed to rest at phase time `tau` with state `y`.
    AtRest {
        /// Phase time, s.
        tau: f64,
        /// State there.
        y: Y,
    },
}

/// What differs between engines. The driver ([`crate::simulation`]) calls
/// [`Engine::phase`] for each phase of a run, from the first contact's start
/// (`[0, 0, 0, v0]`, [`Mode::Active`]) on.
pub trait Engine {
    /// Whether a contact's duration is read on the run's clock, `t_e − t0`, rather than
    /// summed from its phases' own durations (exact for a one-phase contact, free of the
    /// clock's rounding). The Runge–Kutta engine's reports have always used the clock,
    /// and keep it so that they stay byte-identical.
    const DURATION_FROM_CLOCK: bool = false;

    /// Whether the driver keeps the run's segments ([`Segment`]) for the traces and the
    /// first-contact states of the engine's closed forms; an engine without them (the
    /// realized hand's, a phase per control period) saves their memory.
    const SEGMENTS: bool = true;

    /// The hand's impedance (for the driver's reach and stroke bounds apart).
    fn hand(&self) -> Impedance;

    /// The run's horizon, s: the one given, or the automatic one
    /// ([`AUTO_HORIZON_FACTOR`] times the engine's slowest time scale).
    fn horizon(&self) -> f64;

    /// Propagates a phase in `mode` from state `y` at run time `t` for at most `window`
    /// seconds, updating `watch` with the phase's extremes, and says how it ended.
    /// `first_contact`: whether this phase belongs to the run's first contact. `gap`:
    /// apart, a capture depth `D` (m) whose reaching by the gap `−δ` (falling `δ + D`)
    /// ends the phase too, in [`PhaseEnd::Gap`].
    #[allow(clippy::too_many_arguments)]
    fn phase(
        &mut self,
        mode: Mode,
        t: f64,
        y: &Y,
        window: f64,
        first_contact: bool,
        gap: Option<f64>,
        watch: &mut Watch,
    ) -> crate::Result<PhaseEnd>;

    /// A closed contact's peak force (N) and largest penetration (m), from its watch and
    /// its start state `y0`.
    fn contact_extremes(&self, y0: &Y, watch: &Watch) -> (f64, f64);

    /// [`Engine::phase`] as a side propagation of the driver (the capture sequence's
    /// events, docs/physics.md section 10): the same phase, outside the run's first
    /// contact, whose work must not count against the run's own limits (a side
    /// propagation cannot make the run fail).
    fn side_phase(
        &mut self,
        mode: Mode,
        t: f64,
        y: &Y,
        window: f64,
        gap: Option<f64>,
        watch: &mut Watch,
    ) -> crate::Result<PhaseEnd> {
        self.phase(mode, t, y, window, false, gap, watch)
    }

    /// The run time of the next sample of a sampled controller (docs/physics.md section
    /// 11), s: an event of the driver, which ends the phase there and calls
    /// [`Engine::sample`]; `None` for the ideal impedance hand, which has no samples.
    fn next_sample(&self) -> Option<f64> {
        None
    }

    /// The controller's sample at [`Engine::next_sample`] with state `y` (in contact or
    /// not): reads, updates the command, and returns the state after it (the ideal
    /// servo's hand velocity jumps with the command).
    fn sample(&mut self, y: &Y, _in_contact: bool) -> Y {
        *y
    }

    /// Longest time after state `y` (apart) within which the bodies can still meet again,
    /// s ([`reach_time`] of the impedance hand).
    fn reach_time(&self, y: &Y) -> f64 {
        reach_time(&self.hand(), &to_state(y))
    }

    /// Largest `|x_h|` the hand reaches from state `y` (apart for good) on, m; `None` if
    /// unbounded ([`free_hand_sup`] of the impedance hand).
    fn free_sup(&self, y: &Y) -> Option<f64> {
        free_hand_sup(&self.hand(), &to_state(y))
    }

    /// A time after state `y` (apart, the run over) by which the gap `−δ` has certainly
    /// exceeded `depth` (m), s; `None` when it may never ([`gap_time`] of the impedance
    /// hand; docs/physics.md sections 10 and 11).
    fn gap_time(&self, y: &Y, depth: f64) -> Option<f64> {
        gap_time(&self.hand(), &to_state(y), depth)
    }

    /// The sampled controller's state now (docs/physics.md section 11), for the realized
    /// capture sequence's held phase; `None` for the ideal impedance hand.
    fn controller_state(&self) -> Option<crate::capture::ControllerState> {
        None
    }
}

/// One phase of a run, enough to evaluate the exact state at any time in it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start time, s.
    pub start: f64,
    /// End time, s.
    pub end: f64,
    /// State at the start, in the equilibrium point's frame.
    pub state: State,
    /// Whether the bodies are in contact in this phase.
    pub in_contact: bool,
}

/// One row of a trace, in the approach frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TraceRow {
    /// Time, s.
    pub t: f64,
    /// Hand surface position, m.
    pub x_h: f64,
    /// Target surface position, m.
    pub x_t: f64,
    /// Hand velocity, m/s.
    pub v_h: f64,
    /// Target velocity, m/s.
    pub v_t: f64,
    /// Contact force, N (0 apart).
    pub force: f64,
    /// Whether in contact.
    pub in_contact: bool,
    /// The commanded hand velocity `v_c` of a realized run (docs/physics.md section 11),
    /// m/s; `None` for the ideal impedance hand, which has no command.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v_c: Option<f64>,
}

impl TraceRow {
    /// The row at time `t` (s) of state `x` (equilibrium point's frame), the equilibrium
    /// point moving at `u` (m/s), with contact force `force` (N).
    pub(crate) fn at(t: f64, x: &State, u: f64, force: f64, in_contact: bool) -> Self {
        TraceRow {
            t,
            x_h: x[0] + u * t,
            x_t: x[1] + u * t,
            v_h: x[2] + u,
            v_t: x[3] + u,
            force,
            in_contact,
            v_c: None,
        }
    }
}

/// Largest number of trace rows [`crate::Simulation::trace`] produces.
pub const MAX_TRACE_ROWS: usize = 10_000_000;

/// Longest time after state `x` (apart) within which the bodies can still meet again, s
/// (the driver's search window apart); infinite when no bound is known (the target is
/// not moving away).
///
/// The hand's position is bounded for all later times: by `±sqrt(2E/k_i)` when
/// `k_i > 0` (its energy `E` does not grow), between `x_h` and `x_h + ẋ_h·m_i/d_i`
/// when `k_i = 0 < d_i`, and it moves uniformly when `k_i = d_i = 0`. A target moving
/// away uniformly passes below that bound in finite time.
pub fn reach_time(hand: &Impedance, x: &State) -> f64 {
    let (m, d, k) = (hand.mass, hand.damping, hand.stiffness);
    let (xh, xt, vh, vt) = (x[0], x[1], x[2], x[3]);
    if k > 0.0 {
        if vt >= 0.0 {
            return f64::INFINITY;
        }
        let bound = ((m * vh * vh + k * xh * xh) / k).sqrt();
        ((xt + bound) / -vt).max(0.0) * (1.0 + 1e-9) + f64::MIN_POSITIVE
    } else if d > 0.0 {
        if vt >= 0.0 {
            return f64::INFINITY;
        }
        let lowest = xh.min(xh + vh * m / d);
        ((xt - lowest) / -vt).max(0.0) * (1.0 + 1e-9) + f64::MIN_POSITIVE
    } else {
        // Uniform motion of both: they meet again only if the target is faster.
        if vt > vh { f64::INFINITY } else { 0.0 }
    }
}

/// A time after state `x` (apart, the run over) by which the gap `−δ` has certainly
/// exceeded `depth` (m), s; `None` when it may never (the target not moving away). The
/// hand's position is bounded as in [`reach_time`], and the target moves uniformly.
pub fn gap_time(hand: &Impedance, x: &State, depth: f64) -> Option<f64> {
    let (m, d, k) = (hand.mass, hand.damping, hand.stiffness);
    let (xh, xt, vh, vt) = (x[0], x[1], x[2], x[3]);
    let slack = |s: f64| Some(s.max(0.0) * (1.0 + 1e-9) + f64::MIN_POSITIVE);
    if k == 0.0 && d == 0.0 {
        // Both uniform: the gap x_h − x_t grows at ẋ_h − ẋ_t.
        return if vh > vt {
            slack((depth - (xh - xt)) / (vh - vt))
        } else {
            None
        };
    }
    if vt >= 0.0 {
        return None;
    }
    // The hand stays above `lowest`: the gap exceeds `depth` once x_t < lowest − depth.
    let lowest = if k > 0.0 {
        -((m * vh * vh + k * xh * xh) / k).sqrt()
    } else {
        xh.min(xh + vh * m / d)
    };
    slack((xt - lowest + depth) / -vt)
}

/// Largest `|x_h|` the free hand reaches from state `x` on, m; `None` if unbounded
/// ([`crate::numerics::oscillator_sup`]).
pub fn free_hand_sup(hand: &Impedance, x: &State) -> Option<f64> {
    crate::numerics::oscillator_sup(hand.mass, hand.damping, hand.stiffness, x[0], x[2])
}
