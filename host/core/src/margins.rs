//! Stability margins of the loop with the plant frozen at one gear-spring slope, with SPEC §9's
//! conventions exactly.
//!
//! # The loop
//!
//! The loop is broken at the torque: `L(z) = Gain · K(z) · Dly(z) · G(z)`, with
//! - `G` the plant from the held motor torque to the sampled motor angle (zero-order hold,
//!   [`DiscretePlant`]),
//! - `Dly(z) = (1 − r) z^−i + r z^−(i+1)` for `Td / Ts = i + r`: the interpolating measurement
//!   delay of SPEC §3, with `MeasurementDelay`'s rounding (a delay within 1e-9 samples of a
//!   whole number is that whole number, so 2 ms is exactly 4 samples),
//! - `K = −C` the controller from `e = −y` to `u`, where `C` is the identified (or given) system
//!   from y to u, and negative feedback: the closed loop's characteristic equation is
//!   `1 + L = 0`.
//!
//! # The figures
//!
//! - **Closed-loop stability** from the eigenvalues of the closed loop's state matrix (plant
//!   states, one state per sample of delay, controller states), not from the Nyquist plot:
//!   stable iff the spectral radius is below `1 − STABILITY_TOLERANCE` (1e-9). The plant's
//!   rigid-body mode is at exactly z = 1 open loop and its eigenvalue comes out of the QR
//!   iteration within ~1e-15 of it; 1e-9 is far above that rounding and below any decay that
//!   matters (a pole at 1 − 1e-9 takes 5·10⁵ s to decay by e). So a loop that leaves a mode on
//!   the unit circle (a controller that returns 0 always leaves the rigid body free) is **not
//!   stable**: the benchmark asks for asymptotic stability (SPEC §6).
//! - **Gain margin**: the smallest factor above 1 that brings L to −1 at a crossing of the
//!   negative real axis (phase −180°), `1 / |L|` there; `None` when there is no such crossing
//!   (an infinite gain margin). The Nyquist frequency counts as a crossing when `L(−1) < 0`:
//!   L is real there, and the full Nyquist contour crosses the axis at that point.
//! - **Phase margin**: `180° + arg L` (in (−180°, 180°]) at each gain crossing `|L| = 1`, the
//!   one smallest in magnitude, i.e. the crossing nearest −1; `None` when |L| never crosses 1.
//!   "Smallest in magnitude" is what reproduces SPEC §9: the example PID's loop crosses |L| = 1
//!   three to five times on M_nom, twice around the plant's antiresonance–resonance pair (3–16
//!   Hz) where L is on the right of the plane (`180° + arg L` ≈ −130°: 130° away from −1 the
//!   other way round), and SPEC's 53.6° and 60.1° are the crossings nearest −1.
//! - **Delay margin**: the extra delay the loop tolerates, `φ / ω` at each gain crossing (`φ` the
//!   phase margin there in rad, taken in [0, 2π): a delay only ever adds lag; `ω` the crossing's
//!   angular frequency in rad/s), the smallest. It need not come from the phase margin's
//!   crossing: for the example PID it comes from the crossing at ~38.5 Hz (PM 69°), not from
//!   the one at ~2.2 Hz (PM 54°).
//! - **Sensitivity peak**: `max |1 / (1 + L)|` over the frequencies searched.
//!
//! For an **unstable closed loop** only `closed_loop_stable = false` is reported and every
//! margin (and crossover and the sensitivity peak) is `None`: a margin is the distance to
//! instability of a stable loop, and for an unstable one none of these numbers measures that.
//!
//! # The search
//!
//! The frequencies searched run from [`LOWEST_FREQUENCY_HZ`] (0.1 mHz, a period of almost three
//! hours: nothing below matters in a 55 s run) to the Nyquist frequency (1 kHz) on a log grid
//! of 16 points per decade. An interval is split (geometric midpoint, recursively, down to
//! 2⁻²⁰ of its width) while L's phase changes by more than 0.2 rad across it, and, where |L| is
//! within a factor e^1.5 of 1 (where the crossings and the sensitivity peak are), while its
//! magnitude changes by more than a factor e^0.5 or L moves by more than a quarter of its
//! distance from −1: so a lightly damped resonance or a near pass by −1 between two grid points
//! is not missed. (A test checks the result against a dense scan of 400 000 frequencies.)
//! Each sign change of `ln |L|` (gain crossing) or of `Im L` with `Re L < 0` (phase crossing)
//! is then refined by the Illinois method (regula falsi) to a relative width of 1e-12 in
//! frequency, and the sensitivity peak by golden-section search between the best grid point's
//! neighbours.
//!
//! # Cost
//!
//! [`analyse`] identifies the controller once, prepares it once ([`PreparedController`]: its
//! Hessenberg form and its response on the grid) and then, per (model, slope), discretises the
//! plant (one 11 × 11 matrix exponential), finds the closed loop's eigenvalues and evaluates L
//! at some 250–300 frequencies, O(8²) each for the plant. For the example PID over
//! [`ModelId::all`] (115 loops) that is about 10 ms on one core, most of it in
//! [`HessenbergForm::at_with`]. A controller of order n costs O(n²) more per frequency off the
//! grid and O((8 + n)³) more for the eigenvalues.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, RowDVector};

use crate::controller::ControllerFactory;
use crate::identification::{DiscreteStateSpace, Identification, identify};
use crate::linearisation::{DiscretePlant, HessenbergForm, LinearPlant};
use crate::model::ModelId;
use crate::scenario::SAMPLE_TIME_S;

/// The closed loop is stable iff its spectral radius is below `1 −` this.
pub const STABILITY_TOLERANCE: f64 = 1e-9;
/// The lowest frequency the margin search looks at, Hz.
pub const LOWEST_FREQUENCY_HZ: f64 = 1e-4;
/// The Nyquist frequency, Hz: the highest a sampled loop has.
pub const NYQUIST_HZ: f64 = 0.5 / SAMPLE_TIME_S;
/// Grid points per decade before adaptive refinement.
const POINTS_PER_DECADE: f64 = 16.0;
/// Depth of the recursive splitting of one grid interval.
const MAX_SPLITS: u32 = 20;

/// The margins of one loop (see the module documentation for the conventions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopMargins {
    /// The gear-spring slope the plant was frozen at, Nm/rad.
    pub spring_slope_nm_per_rad: f64,
    /// Every closed-loop eigenvalue is inside `|z| < 1 − STABILITY_TOLERANCE`.
    pub closed_loop_stable: bool,
    /// `None`: no phase crossing needs a gain increase (infinite), or the loop is unstable.
    pub gain_margin: Option<f64>,
    /// `None`: no gain crossing, or the loop is unstable.
    pub phase_margin_deg: Option<f64>,
    /// `None`: no gain crossing, or the loop is unstable.
    pub delay_margin_s: Option<f64>,
    /// `max |1 / (1 + L)|`; `None` when the loop is unstable.
    pub sensitivity_peak: Option<f64>,
    /// The gain crossing at which the phase margin is attained, Hz.
    pub gain_crossover_hz: Option<f64>,
    /// The phase crossing at which the gain margin is attained, Hz.
    pub phase_crossover_hz: Option<f64>,
}

impl LoopMargins {
    fn unstable(spring_slope_nm_per_rad: f64) -> Self {
        LoopMargins {
            spring_slope_nm_per_rad,
            closed_loop_stable: false,
            gain_margin: None,
            phase_margin_deg: None,
            delay_margin_s: None,
            sensitivity_peak: None,
            gain_crossover_hz: None,
            phase_crossover_hz: None,
        }
    }
}

/// The margins of `controller` (from y to u) on `plant`.
pub fn loop_margins(plant: &LinearPlant, controller: &DiscreteStateSpace) -> LoopMargins {
    PreparedController::new(controller).margins(plant)
}

/// `L(e^{j 2π f Ts})` of `controller` (from y to u) on `plant` (one evaluation; use
/// [`LoopResponse`] for many).
pub fn loop_frequency_response(plant: &LinearPlant, controller: &DiscreteStateSpace, f_hz: f64) -> Complex<f64> {
    LoopResponse::new(plant, controller).at_hz(f_hz)
}

/// The loop `L(z) = Gain · K(z) · Dly(z) · G(z)` prepared for evaluation at many frequencies
/// (Bode and Nyquist plots).
#[derive(Debug, Clone)]
pub struct LoopResponse {
    plant: HessenbergForm,
    controller: HessenbergForm,
    delay: Delay,
    gain: f64,
    scratch: Vec<f64>,
}

impl LoopResponse {
    pub fn new(plant: &LinearPlant, controller: &DiscreteStateSpace) -> Self {
        let discrete = plant.discretise();
        LoopResponse {
            plant: discrete.torque_to_motor_angle(),
            controller: controller.hessenberg(),
            delay: Delay::new(plant.measurement_delay_s),
            gain: plant.loop_gain,
            scratch: Vec::new(),
        }
    }

    /// `L(e^{j 2π f Ts})`.
    pub fn at_hz(&mut self, f_hz: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, 2.0 * PI * f_hz * SAMPLE_TIME_S);
        let c = self.controller.at_with(z, &mut self.scratch);
        loop_value(&self.plant, c, self.delay, self.gain, z, &mut self.scratch)
    }
}

/// `Gain · (−C) · Dly · G` at `z`, given the controller's response `c` there.
#[inline]
fn loop_value(plant: &HessenbergForm, c: Complex<f64>, delay: Delay, gain: f64, z: Complex<f64>, scratch: &mut Vec<f64>) -> Complex<f64> {
    let g = plant.at_with(z, scratch);
    -c * delay.at(z) * g * gain
}

/// One row of an analysis: a model, frozen at one slope.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginRow {
    pub model: ModelId,
    pub margins: LoopMargins,
}

/// A controller probed and, if linear, its margins on every (model, slope).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerAnalysis {
    pub identification: Identification,
    /// One row per model and slope, in the order of the models given, slopes least stiff
    /// first; empty when the controller is not linear or not identified.
    pub margins: Vec<MarginRow>,
}

/// Identifies `factory`'s controller (on fresh instances) and computes its margins on every
/// slope of every model in `models`.
pub fn analyse(factory: &dyn ControllerFactory, models: &[ModelId]) -> ControllerAnalysis {
    let identification = identify(factory);
    let margins = match identification.model() {
        Some(model) => {
            let prepared = PreparedController::new(model);
            models
                .iter()
                .flat_map(|&model| {
                    let prepared = &prepared;
                    LinearPlant::at_every_slope(&model.parameters())
                        .into_iter()
                        .map(move |plant| MarginRow { model, margins: prepared.margins(&plant) })
                })
                .collect()
        }
        None => Vec::new(),
    };
    ControllerAnalysis { identification, margins }
}

/// A controller prepared once for the margins on many plants: its Hessenberg form and its
/// response on the search grid.
#[derive(Debug, Clone)]
pub struct PreparedController {
    model: DiscreteStateSpace,
    form: HessenbergForm,
    /// The grid's angles `ω Ts`, rad.
    grid: Vec<f64>,
    /// `C(e^{jθ})` on the grid.
    on_grid: Vec<Complex<f64>>,
}

impl PreparedController {
    pub fn new(controller: &DiscreteStateSpace) -> Self {
        let form = controller.hessenberg();
        let grid = base_grid();
        let mut scratch = Vec::new();
        let on_grid = grid.iter().map(|&t| form.at_with(Complex::from_polar(1.0, t), &mut scratch)).collect();
        PreparedController { model: controller.clone(), form, grid, on_grid }
    }

    /// The margins on `plant`.
    pub fn margins(&self, plant: &LinearPlant) -> LoopMargins {
        let slope = plant.spring_slope_nm_per_rad;
        let discrete = plant.discretise();
        let delay = Delay::new(plant.measurement_delay_s);
        let cl = closed_loop_matrix(&discrete, &self.model, delay);
        if spectral_radius(cl) >= 1.0 - STABILITY_TOLERANCE {
            return LoopMargins::unstable(slope);
        }
        let mut lp = Loop::from_discrete(&discrete, self, delay);
        lp.margins(slope)
    }
}

/// The log grid of angles `θ = 2π f Ts` from [`LOWEST_FREQUENCY_HZ`] to exactly π.
fn base_grid() -> Vec<f64> {
    let lo = 2.0 * PI * LOWEST_FREQUENCY_HZ * SAMPLE_TIME_S;
    let decades = (PI / lo).log10();
    let n = (decades * POINTS_PER_DECADE).ceil() as usize;
    let mut g: Vec<f64> = (0..n).map(|k| lo * (PI / lo).powf(k as f64 / n as f64)).collect();
    g.push(PI);
    g
}

/// The interpolating delay of SPEC §3, `(1 − r) z^−i + r z^−(i+1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Delay {
    whole: usize,
    fraction: f64,
}

impl Delay {
    /// The delay the loop simulates, rounded as it rounds it.
    fn new(delay_s: f64) -> Self {
        let simulated = crate::closed_loop::MeasurementDelay::new(delay_s);
        Delay { whole: simulated.whole_samples(), fraction: simulated.fraction() }
    }

    /// How many past motor angles the delay line holds.
    fn states(self) -> usize {
        self.whole + usize::from(self.fraction > 0.0)
    }

    /// At `z` on the unit circle (`z⁻¹ = z̄`).
    fn at(self, z: Complex<f64>) -> Complex<f64> {
        let back = z.conj();
        let mut newer = Complex::new(1.0, 0.0);
        for _ in 0..self.whole {
            newer *= back;
        }
        if self.fraction == 0.0 { newer } else { newer * ((1.0 - self.fraction) + self.fraction * back) }
    }
}

/// The closed loop's state matrix: `[plant x (8), qm[k−1..k−m] (m), controller states]`.
fn closed_loop_matrix(plant: &DiscretePlant, controller: &DiscreteStateSpace, delay: Delay) -> DMatrix<f64> {
    let m = delay.states();
    let nk = controller.order();
    let n = 8 + m + nk;
    // y[k] = (1 - r) qm[k - i] + r qm[k - i - 1] as a row over the state.
    let mut y = RowDVector::zeros(n);
    let mut read = |back: usize, weight: f64| {
        if back == 0 {
            for j in 0..8 {
                y[j] += weight * plant.c_motor_angle[j];
            }
        } else {
            y[8 + back - 1] += weight;
        }
    };
    read(delay.whole, 1.0 - delay.fraction);
    if delay.fraction > 0.0 {
        read(delay.whole + 1, delay.fraction);
    }
    // u[k] = Cc xc + Dc y[k].
    let mut u = &y * controller.d;
    for j in 0..nk {
        u[8 + m + j] += controller.c[j];
    }
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (8, 8)).copy_from(&plant.phi);
    for i in 0..8 {
        let g = plant.loop_gain * plant.gamma_torque[i];
        for j in 0..n {
            a[(i, j)] += g * u[j];
        }
    }
    if m > 0 {
        for j in 0..8 {
            a[(8, j)] = plant.c_motor_angle[j];
        }
        for j in 1..m {
            a[(8 + j, 8 + j - 1)] = 1.0;
        }
    }
    if nk > 0 {
        a.view_mut((8 + m, 8 + m), (nk, nk)).copy_from(&controller.a);
        for i in 0..nk {
            for j in 0..n {
                a[(8 + m + i, j)] += controller.b[i] * y[j];
            }
        }
    }
    a
}

/// The largest eigenvalue modulus: balanced, then the real Schur form. Should the QR iteration
/// not converge, the radius comes from `‖M^(2^40)‖^(2^-40)` by repeated squaring instead.
fn spectral_radius(mut m: DMatrix<f64>) -> f64 {
    if m.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    // nalgebra's balancing squares row and column norms: past 2^500 an entry (an absurd
    // controller gain) makes a norm infinite, and its scaling loop then never ends. Such a
    // matrix is balanced here on the largest entries instead (no squares), then brought to
    // entries of at most 1 by a power of two, exactly; the radius scales back with it. A matrix
    // of sensible entries takes nalgebra's path as before, so its radius keeps its bits.
    let mut exponent = 0;
    if m.amax() > 2f64.powi(500) {
        balance_by_largest_entries(&mut m);
        exponent = m.amax().log2().ceil() as i32;
        m *= 2f64.powi(-exponent);
    }
    let unscale = |r: f64| if exponent == 0 { r } else { r * 2f64.powi(exponent) };
    let _ = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut m);
    let n = m.nrows();
    match nalgebra::Schur::try_new(m.clone(), f64::EPSILON, 1000 * n.max(1)) {
        // A NaN eigenvalue is no evidence of stability: `max` would skip it.
        Some(schur) => unscale(
            schur
                .complex_eigenvalues()
                .iter()
                .fold(0.0, |r: f64, e| if e.norm().is_nan() { f64::INFINITY } else { r.max(e.norm()) }),
        ),
        None => {
            let mut log_norm = 0.0;
            for _ in 0..40 {
                m = &m * &m;
                let norm = m.norm();
                if norm == 0.0 {
                    return 0.0;
                }
                m /= norm;
                log_norm = 2.0 * log_norm + norm.ln();
            }
            unscale((log_norm / 2f64.powi(40)).exp())
        }
    }
}

/// A diagonal similarity `D⁻¹ M D` by powers of two (exact, eigenvalues unchanged) that brings
/// each state's largest off-diagonal row and column entries to about the same size: Parlett
/// and Reinsch's balancing on the max norm, which squares nothing and so cannot overflow.
fn balance_by_largest_entries(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for _ in 0..64 {
        let mut changed = false;
        for i in 0..n {
            let largest_off_diagonal = |values: Vec<f64>| {
                values.iter().enumerate().filter(|&(j, _)| j != i).fold(0.0f64, |a, (_, x)| a.max(x.abs()))
            };
            let column = largest_off_diagonal(m.column(i).iter().copied().collect());
            let row = largest_off_diagonal(m.row(i).iter().copied().collect());
            if column == 0.0 || row == 0.0 {
                continue;
            }
            // Column times 2^e and row times 2^−e meet at about sqrt(column · row).
            let e = (((row.log2() - column.log2()) / 2.0).round() as i32).clamp(-1000, 1000);
            if e != 0 {
                m.column_mut(i).scale_mut(2f64.powi(e));
                m.row_mut(i).scale_mut(2f64.powi(-e));
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
}

/// The loop's frequency response, with the plant's Hessenberg form and scratch space.
struct Loop<'a> {
    plant: HessenbergForm,
    controller: &'a PreparedController,
    delay: Delay,
    gain: f64,
    scratch: Vec<f64>,
}

impl<'a> Loop<'a> {
    fn from_discrete(plant: &DiscretePlant, controller: &'a PreparedController, delay: Delay) -> Self {
        Loop { plant: plant.torque_to_motor_angle(), controller, delay, gain: plant.loop_gain, scratch: Vec::new() }
    }

    /// `L(e^{jθ})` with the controller's response `c` there.
    fn with_controller(&mut self, z: Complex<f64>, c: Complex<f64>) -> Complex<f64> {
        loop_value(&self.plant, c, self.delay, self.gain, z, &mut self.scratch)
    }

    fn at(&mut self, theta: f64) -> Complex<f64> {
        let z = Complex::from_polar(1.0, theta);
        let c = self.controller.form.at_with(z, &mut self.scratch);
        self.with_controller(z, c)
    }

    /// The grid, refined where L changes fast, with L at each point.
    fn sweep(&mut self) -> Vec<(f64, Complex<f64>)> {
        let grid = &self.controller.grid;
        let on_grid = &self.controller.on_grid;
        let mut points = Vec::with_capacity(2 * grid.len());
        let mut previous = (grid[0], self.with_controller(Complex::from_polar(1.0, grid[0]), on_grid[0]));
        points.push(previous);
        for k in 1..grid.len() {
            let next = (grid[k], self.with_controller(Complex::from_polar(1.0, grid[k]), on_grid[k]));
            self.refine_interval(previous, next, 0, &mut points);
            points.push(next);
            previous = next;
        }
        points
    }

    /// Pushes the points strictly between `a` and `b` that the splitting rule asks for.
    fn refine_interval(&mut self, a: (f64, Complex<f64>), b: (f64, Complex<f64>), depth: u32, out: &mut Vec<(f64, Complex<f64>)>) {
        if depth >= MAX_SPLITS || !needs_split(a.1, b.1) {
            return;
        }
        let mid_theta = (a.0 * b.0).sqrt();
        let mid = (mid_theta, self.at(mid_theta));
        self.refine_interval(a, mid, depth + 1, out);
        out.push(mid);
        self.refine_interval(mid, b, depth + 1, out);
    }

    fn margins(&mut self, spring_slope_nm_per_rad: f64) -> LoopMargins {
        let points = self.sweep();
        let omega = |theta: f64| theta / SAMPLE_TIME_S;
        let hz = |theta: f64| theta / (2.0 * PI * SAMPLE_TIME_S);

        // Gain crossings: sign changes of ln |L|.
        let log_magnitude = |l: Complex<f64>| 0.5 * l.norm_sqr().ln();
        let mut phase_margin: Option<(f64, f64)> = None; // (deg, theta)
        let mut delay_margin: Option<f64> = None;
        for w in points.windows(2) {
            let ((ta, la), (tb, lb)) = (w[0], w[1]);
            let (na2, nb2) = (la.norm_sqr(), lb.norm_sqr());
            if !(na2.is_finite() && nb2.is_finite()) || (na2 < 1.0) == (nb2 < 1.0) {
                continue;
            }
            let (theta, l) = illinois(|t| self.at(t), log_magnitude, (ta, la), (tb, lb));
            let pm = wrap_pi(l.arg() + PI);
            let pm_deg = pm.to_degrees();
            if phase_margin.is_none_or(|(best, _)| pm_deg.abs() < best.abs()) {
                phase_margin = Some((pm_deg, theta));
            }
            let dm = pm.rem_euclid(2.0 * PI) / omega(theta);
            delay_margin = Some(delay_margin.map_or(dm, |best: f64| best.min(dm)));
        }

        // Phase crossings: Im L changes sign where Re L < 0.
        let mut gain_margin: Option<(f64, f64)> = None; // (factor, theta)
        let mut consider = |theta: f64, l: Complex<f64>| {
            let magnitude = l.norm_sqr().sqrt();
            if l.re < 0.0 && magnitude.is_finite() {
                let factor = 1.0 / magnitude;
                if factor > 1.0 && gain_margin.is_none_or(|(best, _)| factor < best) {
                    gain_margin = Some((factor, theta));
                }
            }
        };
        let sine = |l: Complex<f64>| l.im / l.norm_sqr().sqrt();
        for w in points.windows(2) {
            let ((ta, la), (tb, lb)) = (w[0], w[1]);
            if !(la.im.is_finite() && lb.im.is_finite()) || (la.im < 0.0) == (lb.im < 0.0) {
                continue;
            }
            if la.re >= 0.0 && lb.re >= 0.0 {
                continue; // a crossing of the positive real axis
            }
            let (theta, l) = illinois(|t| self.at(t), sine, (ta, la), (tb, lb));
            consider(theta, l);
        }
        // At the Nyquist frequency L is real: a crossing of the axis of the full contour.
        let last = *points.last().expect("the grid is not empty");
        consider(last.0, last.1);

        // Sensitivity peak: the best grid point, then golden section between its neighbours.
        let s = |l: Complex<f64>| 1.0 / (Complex::new(1.0, 0.0) + l).norm_sqr().sqrt();
        let best = (0..points.len()).max_by(|&i, &j| s(points[i].1).total_cmp(&s(points[j].1))).expect("not empty");
        let lo = points[best.saturating_sub(1)].0;
        let hi = points[(best + 1).min(points.len() - 1)].0;
        let refined = golden_max(|t| s(self.at(t)), lo, hi);
        let sensitivity_peak = refined.max(s(points[best].1));

        LoopMargins {
            spring_slope_nm_per_rad,
            closed_loop_stable: true,
            gain_margin: gain_margin.map(|g| g.0),
            phase_margin_deg: phase_margin.map(|p| p.0),
            delay_margin_s: delay_margin,
            sensitivity_peak: Some(sensitivity_peak),
            gain_crossover_hz: phase_margin.map(|p| hz(p.1)),
            phase_crossover_hz: gain_margin.map(|g| hz(g.1)),
        }
    }
}

/// Whether L changes too fast between two neighbouring points to trust the pair: its phase by
/// more than 0.2 rad anywhere; and where |L| is within e^±1.5 of 1 (where crossings and the
/// sensitivity peak live), its magnitude by more than a factor e^0.5 or its value by more than a
/// quarter of its distance from −1. (Far from |L| = 1 the magnitude may change as fast as it
/// likes: near the Nyquist frequency a sampling zero close to z = −1 sends |L| to 0.)
fn needs_split(a: Complex<f64>, b: Complex<f64>) -> bool {
    // In squared magnitudes and a dot product: no atan2, hypot or log in the inner loop.
    let (na2, nb2) = (a.norm_sqr(), b.norm_sqr());
    if !(na2.is_finite() && nb2.is_finite()) || na2 == 0.0 || nb2 == 0.0 {
        return na2 != nb2;
    }
    let norms = (na2 * nb2).sqrt();
    // The angle between a and b exceeds 0.2 rad.
    if (b * a.conj()).re < COS_MAX_PHASE_STEP * norms {
        return true;
    }
    let e3 = (2.0 * MAX_LN_DISTANCE_FROM_ONE).exp();
    if na2.min(nb2) > e3 || na2.max(nb2) < 1.0 / e3 {
        return false;
    }
    let ratio = nb2 / na2;
    let e = (2.0 * MAX_LN_MAGNITUDE_STEP).exp();
    let one = Complex::new(1.0, 0.0);
    let distance2 = (one + a).norm_sqr().min((one + b).norm_sqr());
    ratio > e || ratio < 1.0 / e || (b - a).norm_sqr() > MAX_STEP_TO_DISTANCE * MAX_STEP_TO_DISTANCE * distance2
}

/// The splitting rule's thresholds (see [`needs_split`]).
const COS_MAX_PHASE_STEP: f64 = 0.980_066_577_841_241_6; // cos 0.2
const MAX_LN_DISTANCE_FROM_ONE: f64 = 1.5;
const MAX_LN_MAGNITUDE_STEP: f64 = 0.5;
const MAX_STEP_TO_DISTANCE: f64 = 0.25;

/// An angle in (−π, π].
fn wrap_pi(x: f64) -> f64 {
    let y = x.rem_euclid(2.0 * PI);
    if y > PI { y - 2.0 * PI } else { y }
}

/// A root of `g(L(θ))` between `a` and `b` (where `g` has opposite signs) by the Illinois
/// variant of regula falsi, to a relative width of 1e-12: the root's angle and L there.
fn illinois(
    mut loop_at: impl FnMut(f64) -> Complex<f64>,
    g: impl Fn(Complex<f64>) -> f64,
    a: (f64, Complex<f64>),
    b: (f64, Complex<f64>),
) -> (f64, Complex<f64>) {
    #[derive(PartialEq)]
    enum Side {
        None,
        A,
        B,
    }
    let (mut a, mut b) = (a, b);
    let (mut fa, mut fb) = (g(a.1), g(b.1));
    let mut side = Side::None;
    for _ in 0..200 {
        if (b.0 - a.0).abs() <= 1e-12 * a.0.abs().max(b.0.abs()) {
            break;
        }
        let mut t = b.0 - fb * (b.0 - a.0) / (fb - fa);
        if !(t.is_finite() && t > a.0.min(b.0) && t < a.0.max(b.0)) {
            t = 0.5 * (a.0 + b.0);
        }
        let l = loop_at(t);
        let ft = g(l);
        if ft == 0.0 || !ft.is_finite() {
            return (t, l);
        }
        if (ft < 0.0) == (fa < 0.0) {
            a = (t, l);
            fa = ft;
            if side == Side::A {
                fb *= 0.5;
            }
            side = Side::A;
        } else {
            b = (t, l);
            fb = ft;
            if side == Side::B {
                fa *= 0.5;
            }
            side = Side::B;
        }
    }
    // The halved values only steer the iteration; the end nearer the root is where g is smaller.
    if g(a.1).abs() < g(b.1).abs() { a } else { b }
}

/// The maximum of `f` on `[a, b]` by golden-section search (to a relative width of 1e-9).
fn golden_max(mut f: impl FnMut(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - r * (b - a);
    let mut x2 = a + r * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    let mut best = f1.max(f2);
    while (b - a) > 1e-6 * b.abs() {
        if f1 >= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - r * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + r * (b - a);
            f2 = f(x2);
        }
        best = best.max(f1).max(f2);
    }
    best.max(f(a)).max(f(b))
}
