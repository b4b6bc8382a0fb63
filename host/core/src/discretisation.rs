//! The judge's default integrator: the plant's exact discretisation per gear-spring segment,
//! stepped in the segment's modal coordinates.
//!
//! **Why it is exact.** The gear spring is piecewise linear (SPEC §1), so while the deflection
//! `delta = qm - qa1` stays in one segment the plant is affine, `dx/dt = A x + b_u U + b_v V +
//! b_c c`, with `A` the segment's Jacobian ([`LinearPlant::a`]), `U` the motor torque after the
//! loop gain plus the motor disturbance w, `V` the tool disturbance v, and `c` the segment's
//! torque offset (`tau1 = slope * delta ± c`, the sign of delta's side). Over one sample `U` and
//! `V` are straight lines (the controller torque is held; the pulses are constant within a
//! sample because their edges fall on sample instants; the chirps enter as the line with their
//! integral and first moment, [`HeldDisturbance`]), so one 0.5 ms step is
//!
//! ```text
//! x(t_k+1) = Φ x(t_k) + Γ0 (b_u U0 + b_v V0 + b_c c) + Γ1 (b_u U1 + b_v V1)
//! ```
//!
//! with `Φ = e^{A Ts}`, `Γ0 = ∫ e^{A (Ts - s)} ds` and `Γ1 = ∫ e^{A (Ts - s)} s / Ts ds`, taken
//! once per model and segment from the exponential of the augmented matrix
//! `[[A Ts, B Ts, 0], [0, 0, I], [0, 0, 0]]` (nalgebra's Padé exponential, as
//! [`LinearPlant::discretise`] does for the zero-order hold).
//!
//! **Modal coordinates.** The state is carried as `ξ = T⁻¹ x` in the segment's modal basis
//! ([`crate::modal_form`]), where `Φ` is block diagonal with four 2×2 blocks: a step is then
//! 16 products for the state and 32 for the inputs, instead of 64 and 40, and the three
//! signals the loop reads every sample (qm, the deflection and z) are three dot products with
//! the rows of `T`. Only when the segment changes does the state go back to physical
//! coordinates (and into the next segment's basis).
//!
//! **Segment crossings.** When the step ends in another segment than it began (about 0.4 % of
//! the steps of a typical run), that step is redone: the affine flow of the starting segment is
//! expanded in a Taylor series about the step's start (its terms fall off like `(ρ Ts)^n / n!`
//! with the spectral radius `ρ Ts ≤ 0.34` for every model and segment, so [`TAYLOR_TERMS`]
//! terms are exact to rounding: the 14th is below 1e-17 of the first), the
//! instant at which `delta` reaches the boundary is found by safeguarded Newton iteration on
//! that series, and the rest of the step continues from there in the next segment, as often as
//! it crosses. A deflection that leaves a segment and comes back within one step is not seen;
//! the time it spends outside is a fraction of 0.5 ms, and RK4 does not see it either.
//!
//! **Arithmetic.** Every sum is written out in a fixed order with no fused multiply-add, so the
//! result is the same bits whether the compiler uses scalar or vector instructions (the closed
//! loop runs a copy compiled for AVX2 where the processor has it, whose step is written with
//! AVX2 intrinsics doing the same operations four coordinates at a time; a test checks the
//! two copies agree to the bit).

use std::sync::{Arc, Mutex, PoisonError};

use nalgebra::SMatrix;

use crate::linearisation::{LinearPlant, PlantColumn, PlantMatrix};
use crate::modal_form::{ModalBasis, off_block_size};
use crate::model::PlantParameters;
use crate::plant::{Plant, PlantInputs, PlantState};
use crate::scenario::{HeldDisturbance, SAMPLE_TIME_S};

/// Segments of the spring on each side of zero; the last extends to infinity.
const SEGMENTS: usize = 5;
/// Signed segments `-4 ..= 4` (segment 0 spans both sides of zero).
const REGIONS: usize = 2 * SEGMENTS - 1;
/// Terms of the Taylor series of a crossing step (the constant one included).
pub const TAYLOR_TERMS: usize = 14;
/// A step that crosses more boundaries than this finishes in the segment it reached.
const MAX_CROSSINGS_PER_STEP: usize = 8;

/// How much of `Φ` in modal coordinates may lie off its 2×2 blocks, relative to its largest
/// entry. The basis block-diagonalises `A` to 1e-11 of its scaled size ([`ModalBasis`]), and
/// the exponential and the change of basis add their own rounding: the benchmark's models leave
/// at most 1.2e-12. Off-block entries are dropped by the step, so this bounds its error per
/// step relative to the state.
const PHI_BLOCK_TOLERANCE: f64 = 1e-10;

/// The largest entry of `phi` off its diagonal blocks, relative to its largest entry.
fn phi_off_block_residual(phi: &PlantMatrix) -> f64 {
    off_block_size(phi) / phi.abs().max()
}

/// Eight numbers, aligned for two 4-wide loads.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(32))]
struct Octet([f64; 8]);

/// One segment's exact step over a sample in its modal coordinates: every vector by modal
/// coordinate, `i ^ 1` being `i`'s partner in its 2×2 block.
#[derive(Debug, Clone, PartialEq)]
struct ModalStep {
    /// The diagonal of the blocks of `T⁻¹ Φ T`.
    diagonal: Octet,
    /// The other entry of each row of a block: row `i`'s coefficient of coordinate `i ^ 1`.
    across: Octet,
    /// `T⁻¹ Γ0 b_u`: per Nm of motor torque (and w) held over the sample.
    held_motor: Octet,
    /// `T⁻¹ Γ0 b_v`: per Nm of tool torque held over the sample.
    held_tool: Octet,
    /// `T⁻¹ Γ1 b_u`: per Nm that the motor torque rises by over the sample.
    ramp_motor: Octet,
    /// `T⁻¹ Γ1 b_v`.
    ramp_tool: Octet,
    /// The rows of `T` that give qm, the deflection `qm - qa1` and z (mm), and a zero row.
    outputs: [Octet; 4],
    basis: ModalBasis,
    /// `T⁻¹ Γ0 b_c`: per Nm of the spring's torque offset, in these coordinates.
    held_offset: [f64; 8],
}

/// One segment's discretisation before it is cut into a step's coefficients: the exponential of
/// the augmented matrix (`Φ`, `Γ0` and `Γ1` in its first eight rows), the segment's modal basis
/// and `Φ` in that basis.
struct SegmentExponential {
    e: SMatrix<f64, 14, 14>,
    basis: ModalBasis,
    phi: PlantMatrix,
}

impl SegmentExponential {
    fn new(p: &PlantParameters, slope_nm_per_rad: f64) -> Self {
        let lp = LinearPlant::new(p, slope_nm_per_rad);
        let h = SAMPLE_TIME_S;
        let mut offset = PlantColumn::zeros();
        offset[4] = -1.0 / p.motor_inertia_kg_m2;
        offset[5] = 1.0 / p.arm_inertia_kg_m2[0];
        let mut m = SMatrix::<f64, 14, 14>::zeros();
        m.fixed_view_mut::<8, 8>(0, 0).copy_from(&(lp.a * h));
        m.fixed_view_mut::<8, 1>(0, 8).copy_from(&(lp.b_torque * h));
        m.fixed_view_mut::<8, 1>(0, 9).copy_from(&(lp.b_tool_disturbance * h));
        m.fixed_view_mut::<8, 1>(0, 10).copy_from(&(offset * h));
        for i in 0..3 {
            m[(8 + i, 11 + i)] = 1.0;
        }
        let e = m.exp();
        let basis = ModalBasis::new(&lp.a, h).unwrap_or_else(|error| {
            panic!("the plant at gear slope {slope_nm_per_rad} Nm/rad has no modal form: {error}")
        });
        let phi = basis.to_modal(&PlantMatrix::from_fn(|i, j| e[(i, j)]));
        SegmentExponential { e, basis, phi }
    }
}

impl ModalStep {
    fn new(p: &PlantParameters, slope_nm_per_rad: f64) -> Self {
        let SegmentExponential { e, basis, phi } = SegmentExponential::new(p, slope_nm_per_rad);
        // The step multiplies by the blocks only, so what lies off them is an error made every
        // step; it must be rounding (some 1e-12 of Φ for the benchmark's models, `tests`).
        let residual = phi_off_block_residual(&phi);
        assert!(
            residual <= PHI_BLOCK_TOLERANCE,
            "the plant at gear slope {slope_nm_per_rad} Nm/rad leaves {residual:e} of Φ off its modal blocks"
        );
        let column = |j: usize| -> [f64; 8] {
            let physical = PlantColumn::from_fn(|i, _| e[(i, j)]);
            (basis.from_physical * physical).into()
        };
        let row = |c: &[f64; 8]| -> Octet {
            let r = nalgebra::RowSVector::<f64, 8>::from_row_slice(c) * basis.to_physical;
            Octet(std::array::from_fn(|j| r[j]))
        };
        let mut tool = [0.0; 8];
        for (i, l) in p.arm_lengths_mm.iter().enumerate() {
            tool[1 + i] = l / p.gear_ratio;
        }
        let outputs = [
            row(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            row(&[1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            row(&tool),
            Octet::default(),
        ];
        // A non-finite coordinate must show in qm within a step (the loop checks qm and z only):
        // each block reaches qm through a non-zero entry of the row, directly or across.
        for i in 0..8 {
            let reaches = outputs[0].0[i] != 0.0 || (outputs[0].0[i ^ 1] != 0.0 && phi[(i ^ 1, i)] != 0.0);
            assert!(reaches, "modal coordinate {i} of the plant at gear slope {slope_nm_per_rad} does not reach qm");
        }
        ModalStep {
            diagonal: Octet(std::array::from_fn(|i| phi[(i, i)])),
            across: Octet(std::array::from_fn(|i| phi[(i, i ^ 1)])),
            held_motor: Octet(column(8)),
            held_tool: Octet(column(9)),
            ramp_motor: Octet(column(11)),
            ramp_tool: Octet(column(12)),
            held_offset: column(10),
            outputs,
            basis,
        }
    }

    /// `Φ ξ + Γ0 (b_u u + b_v v) + Γ1 (b_u u_ramp + b_v v_ramp) + offset` in modal
    /// coordinates, each coordinate in a fixed order ([`apply_avx2`](Self::apply_avx2) does the
    /// same operations four coordinates at once).
    #[inline(always)]
    fn apply(&self, xi: &[f64; 8], u: f64, v: f64, u_ramp: f64, v_ramp: f64, offset: &[f64; 8]) -> [f64; 8] {
        let mut out = [0.0; 8];
        for i in 0..8 {
            let homogeneous = self.diagonal.0[i] * xi[i] + self.across.0[i] * xi[i ^ 1];
            let held = self.held_motor.0[i] * u + self.held_tool.0[i] * v;
            let ramps = self.ramp_motor.0[i] * u_ramp + self.ramp_tool.0[i] * v_ramp;
            // The inputs' share does not depend on ξ: summed first, it is off the chain from
            // one sample's state to the next.
            out[i] = homogeneous + ((held + ramps) + offset[i]);
        }
        out
    }

    /// qm, the deflection and z of `xi` (and a zero): each row's products summed as
    /// `((p0 + p4) + (p1 + p5)) + ((p2 + p6) + (p3 + p7))`, the order of
    /// [`apply_avx2`](Self::apply_avx2).
    #[inline(always)]
    fn observe(&self, xi: &[f64; 8]) -> [f64; 4] {
        self.outputs.map(|row| {
            let p: [f64; 8] = std::array::from_fn(|j| row.0[j] * xi[j]);
            ((p[0] + p[4]) + (p[1] + p[5])) + ((p[2] + p[6]) + (p[3] + p[7]))
        })
    }

    /// [`apply`](Self::apply) and [`observe`](Self::observe) with AVX2: the same
    /// multiplications and the same additions in the same grouping (IEEE operations are exact
    /// per lane and commutative, so the bits are the same; no fused multiply-add). The results
    /// stay in registers: the next state's two halves and (qm, deflection, z, 0), which the
    /// step stores into the state once it knows the step stays in its segment, rather than
    /// into a temporary first.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn apply_avx2(
        &self,
        xi: &[f64; 8],
        u: f64,
        v: f64,
        u_ramp: f64,
        v_ramp: f64,
        offset: &[f64; 8],
    ) -> (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) {
        use std::arch::x86_64::*;
        // SAFETY (every load and store): each array has 8 elements and `4 * half + 4 <= 8`.
        let load = |a: &[f64; 8], half: usize| unsafe { _mm256_loadu_pd(a.as_ptr().add(4 * half)) };
        let (u, v, u_ramp, v_ramp) = (_mm256_set1_pd(u), _mm256_set1_pd(v), _mm256_set1_pd(u_ramp), _mm256_set1_pd(v_ramp));
        let next = |half: usize| -> __m256d {
            let x = load(xi, half);
            // Each coordinate's partner: (x1, x0, x3, x2).
            let partner = _mm256_permute_pd::<0b0101>(x);
            let homogeneous = _mm256_add_pd(
                _mm256_mul_pd(load(&self.diagonal.0, half), x),
                _mm256_mul_pd(load(&self.across.0, half), partner),
            );
            let held = _mm256_add_pd(_mm256_mul_pd(load(&self.held_motor.0, half), u), _mm256_mul_pd(load(&self.held_tool.0, half), v));
            let ramps =
                _mm256_add_pd(_mm256_mul_pd(load(&self.ramp_motor.0, half), u_ramp), _mm256_mul_pd(load(&self.ramp_tool.0, half), v_ramp));
            _mm256_add_pd(homogeneous, _mm256_add_pd(_mm256_add_pd(held, ramps), load(offset, half)))
        };
        let (low, high) = (next(0), next(1));
        // Per row: (p0 + p4, p1 + p5, p2 + p6, p3 + p7).
        let folded = |row: &Octet| _mm256_add_pd(_mm256_mul_pd(load(&row.0, 0), low), _mm256_mul_pd(load(&row.0, 1), high));
        let [qm, deflection, tool, zero] = &self.outputs;
        // (a0 + a1, b0 + b1, a2 + a3, b2 + b3) for rows a, b; then the two halves added.
        let first = _mm256_hadd_pd(folded(qm), folded(deflection));
        let second = _mm256_hadd_pd(folded(tool), folded(zero));
        let outputs = _mm256_add_pd(_mm256_permute2f128_pd::<0x20>(first, second), _mm256_permute2f128_pd::<0x31>(first, second));
        (low, high, outputs)
    }
}

/// Eight numbers from two 4-wide halves.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn octet_of(low: std::arch::x86_64::__m256d, high: std::arch::x86_64::__m256d) -> Octet {
    use std::arch::x86_64::*;
    let mut octet = Octet::default();
    // SAFETY: `octet` has 8 elements.
    unsafe {
        _mm256_storeu_pd(octet.0.as_mut_ptr(), low);
        _mm256_storeu_pd(octet.0.as_mut_ptr().add(4), high);
    }
    octet
}

/// Four numbers from one 4-wide register.
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx2")]
#[inline]
fn quartet_of(x: std::arch::x86_64::__m256d) -> [f64; 4] {
    let mut quartet = [0.0; 4];
    // SAFETY: `quartet` has 4 elements.
    unsafe { std::arch::x86_64::_mm256_storeu_pd(quartet.as_mut_ptr(), x) };
    quartet
}

/// One model's plant, discretised exactly per spring segment (see the module's doc).
#[derive(Debug, Clone)]
pub struct ExactPlant {
    plant: Plant,
    spacing_rad: f64,
    inverse_spacing_per_rad: f64,
    /// Per segment from zero outwards: the slope and the offset `c` (`tau1 = slope delta + c`
    /// for positive delta), Nm/rad and Nm.
    slopes_nm_per_rad: [f64; SEGMENTS],
    offsets_nm: [f64; SEGMENTS],
    segments: [ModalStep; SEGMENTS],
    /// Per signed segment `r` (index `r + 4`): `sign(r) c T⁻¹ Γ0 b_c`, the offset's share of a
    /// step in that segment's modal coordinates.
    region_offsets: [[f64; 8]; REGIONS],
    /// Per signed segment: the deflections strictly between which a step's end stays in it
    /// (a state exactly on a boundary takes the crossing path, which decides by [`Self::region`]).
    interiors_rad: [(f64, f64); REGIONS],
}

/// A signed segment, `-4 ..= 4`.
type Region = i32;

/// The plant's state as the exact step carries it: modal coordinates in the basis of its spring
/// segment, that segment, and the signals the loop reads, computed with the step.
///
/// The segment is carried from one step to the next, so the next step's matrices are known
/// before its state is and the processor need not wait for the state to find them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModalState {
    xi: Octet,
    region: Region,
    /// qm (rad), the deflection (rad), z (mm), 0.
    observed: [f64; 4],
}

impl ModalState {
    /// The motor angle qm, rad.
    #[inline(always)]
    pub fn motor_angle_rad(&self) -> f64 {
        self.observed[0]
    }

    /// The gear's deflection `qm - qa1`, rad.
    #[inline(always)]
    pub fn gear_deflection_rad(&self) -> f64 {
        self.observed[1]
    }

    /// The tool position z, mm.
    #[inline(always)]
    pub fn tool_position_mm(&self) -> f64 {
        self.observed[2]
    }
}

/// Models whose exact plants a process keeps ([`ExactPlant::shared`]): the benchmark's 23 and
/// room for a few more; past that a plant is built for its run and dropped.
const SHARED_PLANTS: usize = 64;

impl ExactPlant {
    /// The exact plant of `p`, built once per process and model. Building it (five augmented
    /// exponentials, Schur forms and null spaces) costs some 1.2 M instructions, as much as
    /// 6 000 samples, and an audit runs each model some 20 times. It depends on nothing but
    /// the parameters' bits, so the shared plant is the one [`new`](Self::new) would build.
    pub fn shared(p: &PlantParameters) -> Arc<ExactPlant> {
        static BUILT: Mutex<Vec<([u64; 22], Arc<ExactPlant>)>> = Mutex::new(Vec::new());
        // A panic elsewhere with the lock held leaves the list whole (a push is all or nothing).
        let built = || BUILT.lock().unwrap_or_else(PoisonError::into_inner);
        let key = p.bits();
        if let Some((_, plant)) = built().iter().find(|(k, _)| *k == key) {
            return plant.clone();
        }
        // Built outside the lock, so threads on other models do not wait; two threads building
        // the same model at once build the same plant, and the first one kept is used.
        let plant = Arc::new(ExactPlant::new(p));
        let mut built = built();
        if let Some((_, kept)) = built.iter().find(|(k, _)| *k == key) {
            return kept.clone();
        }
        if built.len() < SHARED_PLANTS {
            built.push((key, plant.clone()));
        }
        plant
    }

    pub fn new(p: &PlantParameters) -> Self {
        let plant = Plant::new(p);
        let spring = *plant.gear_spring();
        let spacing_rad = spring.last_breakpoint_rad() / 4.0;
        let slopes_nm_per_rad = spring.slopes_nm_per_rad();
        let offsets_nm: [f64; SEGMENTS] = std::array::from_fn(|i| {
            let start = i as f64 * spacing_rad;
            spring.torque_nm(start) - slopes_nm_per_rad[i] * start
        });
        let segments: [ModalStep; SEGMENTS] = std::array::from_fn(|i| ModalStep::new(p, slopes_nm_per_rad[i]));
        let region_offsets = std::array::from_fn(|index| {
            let r = index as Region - (SEGMENTS as Region - 1);
            let segment = r.unsigned_abs() as usize;
            let c = if r < 0 { -offsets_nm[segment] } else { offsets_nm[segment] };
            segments[segment].held_offset.map(|g| g * c)
        });
        let interiors_rad = std::array::from_fn(|index| {
            let r = index as Region - (SEGMENTS as Region - 1);
            let edge = |n: Region| if n.unsigned_abs() as usize >= SEGMENTS { f64::INFINITY.copysign(n as f64) } else { n as f64 * spacing_rad };
            match r {
                0 => (-spacing_rad, spacing_rad),
                r if r > 0 => (edge(r), edge(r + 1)),
                r => (edge(r - 1), edge(r)),
            }
        });
        ExactPlant {
            plant,
            spacing_rad,
            inverse_spacing_per_rad: 1.0 / spacing_rad,
            slopes_nm_per_rad,
            offsets_nm,
            segments,
            region_offsets,
            interiors_rad,
        }
    }

    /// The continuous-time plant (outputs, the RK4 cross-check).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The signed segment of a deflection.
    #[inline(always)]
    fn region(&self, deflection_rad: f64) -> Region {
        // `as usize` saturates (and sends NaN to 0), so any deflection has a segment.
        let segment = ((deflection_rad.abs() * self.inverse_spacing_per_rad) as usize).min(SEGMENTS - 1) as Region;
        if deflection_rad < 0.0 { -segment } else { segment }
    }

    /// The plant at rest (segment 0).
    pub fn at_rest(&self) -> ModalState {
        ModalState::default()
    }

    /// A physical state as the step carries it, in the basis of its deflection's segment.
    pub fn modal_state(&self, x: &PlantState) -> ModalState {
        self.enter(&x.data.0[0])
    }

    /// The physical state of `s`.
    pub fn physical_state(&self, s: &ModalState) -> PlantState {
        PlantState::from(self.physical(&s.xi.0, s.region))
    }

    fn physical(&self, xi: &[f64; 8], r: Region) -> [f64; 8] {
        let basis = &self.segments[r.unsigned_abs() as usize].basis;
        (basis.to_physical * PlantColumn::from(*xi)).into()
    }

    /// `x` in the modal coordinates of the segment its deflection is in.
    fn enter(&self, x: &[f64; 8]) -> ModalState {
        let region = self.region(x[0] - x[1]);
        let step = &self.segments[region.unsigned_abs() as usize];
        let xi: [f64; 8] = (step.basis.from_physical * PlantColumn::from(*x)).into();
        ModalState { xi: Octet(xi), region, observed: step.observe(&xi) }
    }

    /// One sample: the state at `t_k+1` from the state at `t_k`, with the motor torque held
    /// over the sample (after the loop gain) and the disturbances over it.
    #[inline(always)]
    pub fn step(&self, s: &mut ModalState, motor_torque_nm: f64, d: &HeldDisturbance) {
        self.step_on::<false>(s, motor_torque_nm, d)
    }

    /// [`step`](Self::step) with the AVX2 arithmetic when `AVX2` (bit-identical results).
    ///
    /// # Safety
    /// With `AVX2` true, the processor must have AVX2.
    #[inline(always)]
    pub unsafe fn step_avx2<const AVX2: bool>(&self, s: &mut ModalState, motor_torque_nm: f64, d: &HeldDisturbance) {
        self.step_on::<AVX2>(s, motor_torque_nm, d)
    }

    #[inline(always)]
    fn step_on<const AVX2: bool>(&self, s: &mut ModalState, motor_torque_nm: f64, d: &HeldDisturbance) {
        let r = s.region;
        // Every state is made by `at_rest` or `enter`, whose segment comes from `region`.
        debug_assert!(r.unsigned_abs() < SEGMENTS as u32, "segment {r}");
        let index = (r + SEGMENTS as Region - 1) as usize;
        // SAFETY: `|r| < SEGMENTS` (`region` clamps), so `|r| < segments.len()` and
        // `index < REGIONS`, the length of `region_offsets` and `interiors_rad`.
        let (step, offset, (below, above)) = unsafe {
            (
                self.segments.get_unchecked(r.unsigned_abs() as usize),
                self.region_offsets.get_unchecked(index),
                *self.interiors_rad.get_unchecked(index),
            )
        };
        let u = motor_torque_nm + d.motor_nm;
        #[cfg(target_arch = "x86_64")]
        if AVX2 {
            use std::arch::x86_64::*;
            // SAFETY: the caller of `step_avx2::<true>` vouches for AVX2.
            unsafe {
                let (low, high, outputs) =
                    step.apply_avx2(&s.xi.0, u, d.tool_nm, d.motor_ramp_nm, d.tool_ramp_nm, offset);
                let deflection = _mm_cvtsd_f64(_mm_permute_pd::<0b01>(_mm256_castpd256_pd128(outputs)));
                if deflection > below && deflection < above {
                    // SAFETY: `xi` has 8 elements, `observed` 4.
                    _mm256_storeu_pd(s.xi.0.as_mut_ptr(), low);
                    _mm256_storeu_pd(s.xi.0.as_mut_ptr().add(4), high);
                    _mm256_storeu_pd(s.observed.as_mut_ptr(), outputs);
                } else {
                    self.cross(s, &octet_of(low, high).0, motor_torque_nm, d);
                }
            }
            return;
        }
        let next = step.apply(&s.xi.0, u, d.tool_nm, d.motor_ramp_nm, d.tool_ramp_nm, offset);
        let observed = step.observe(&next);
        if observed[1] > below && observed[1] < above {
            *s = ModalState { xi: Octet(next), region: r, observed };
        } else {
            self.cross(s, &next, motor_torque_nm, d);
        }
    }

    /// A sample whose fast step ended at `fast_end` in another segment than `s`'s: redone in
    /// physical coordinates, and the result taken into the basis of the segment it ends in.
    #[cold]
    #[inline(never)]
    fn cross(&self, s: &mut ModalState, fast_end: &[f64; 8], motor_torque_nm: f64, d: &HeldDisturbance) {
        let start = self.physical(&s.xi.0, s.region);
        let fast_end = self.physical(fast_end, s.region);
        let end = self.step_across(&start, s.region, &fast_end, motor_torque_nm, d);
        *s = self.enter(&end);
    }
    /// A sample in which the deflection leaves its segment: piece by piece, each piece ending
    /// where the deflection reaches the next boundary.
    #[cold]
    #[inline(never)]
    fn step_across(&self, x0: &[f64; 8], r0: Region, fast_end: &[f64; 8], motor_torque_nm: f64, d: &HeldDisturbance) -> [f64; 8] {
        let (mut x, mut r, mut elapsed_s) = (*x0, r0, 0.0);
        for piece in 0..MAX_CROSSINGS_PER_STEP {
            let series = self.series(&x, r, elapsed_s, motor_torque_nm, d);
            let remaining_s = SAMPLE_TIME_S - elapsed_s;
            // The first piece's end in its own segment is the fast step's (to rounding).
            let end = if piece == 0 { *fast_end } else { series.state_at(remaining_s) };
            let r_end = self.region(end[0] - end[1]);
            if r_end == r {
                return end;
            }
            let up = r_end > r;
            let boundary = self.boundary_rad(r, up);
            let end_deflection = end[0] - end[1];
            if (up && end_deflection < boundary) || (!up && end_deflection > boundary) {
                // Only the segment lookup's rounding said it left: it ends on the boundary.
                return end;
            }
            let crossing_s = series.crossing(boundary, remaining_s, end_deflection, up);
            x = series.state_at(crossing_s);
            elapsed_s += crossing_s;
            r += if up { 1 } else { -1 };
            if elapsed_s >= SAMPLE_TIME_S {
                return x;
            }
        }
        self.series(&x, r, elapsed_s, motor_torque_nm, d).state_at(SAMPLE_TIME_S - elapsed_s)
    }

    /// The boundary of signed segment `r` on its upper (`up`) or lower side, rad.
    fn boundary_rad(&self, r: Region, up: bool) -> f64 {
        let n = match (up, r >= 0, r > 0) {
            (true, true, _) => r + 1,
            (true, false, _) => r,
            (false, _, true) => r,
            (false, _, false) => r - 1,
        };
        n as f64 * self.spacing_rad
    }

    /// The Taylor series of the affine flow of segment `r` from state `x` at `elapsed_s` into
    /// the sample.
    fn series(&self, x: &[f64; 8], r: Region, elapsed_s: f64, motor_torque_nm: f64, d: &HeldDisturbance) -> Series {
        let segment = r.unsigned_abs() as usize;
        let slope = self.slopes_nm_per_rad[segment];
        let offset = if r < 0 { -self.offsets_nm[segment] } else { self.offsets_nm[segment] };
        let tau = elapsed_s / SAMPLE_TIME_S;
        let now = PlantInputs {
            motor_torque_nm,
            motor_disturbance_nm: d.motor_nm + d.motor_ramp_nm * tau,
            tool_disturbance_nm: d.tool_nm + d.tool_ramp_nm * tau,
        };
        let rate = PlantInputs {
            motor_torque_nm: 0.0,
            motor_disturbance_nm: d.motor_ramp_nm / SAMPLE_TIME_S,
            tool_disturbance_nm: d.tool_ramp_nm / SAMPLE_TIME_S,
        };
        let none = PlantInputs::default();
        let mut terms = [[0.0; 8]; TAYLOR_TERMS];
        terms[0] = *x;
        terms[1] = self.plant.affine_derivative(x, &now, slope, offset);
        for n in 1..TAYLOR_TERMS - 1 {
            let inputs = if n == 1 { &rate } else { &none };
            let derivative = self.plant.affine_derivative(&terms[n], inputs, slope, 0.0);
            let scale = 1.0 / (n + 1) as f64;
            terms[n + 1] = derivative.map(|v| v * scale);
        }
        Series { terms }
    }
}


/// `x(s + σ) = Σ terms[n] σ^n`.
struct Series {
    terms: [[f64; 8]; TAYLOR_TERMS],
}

impl Series {
    fn state_at(&self, sigma_s: f64) -> [f64; 8] {
        let mut x = self.terms[TAYLOR_TERMS - 1];
        for term in self.terms[..TAYLOR_TERMS - 1].iter().rev() {
            for i in 0..8 {
                x[i] = x[i] * sigma_s + term[i];
            }
        }
        x
    }

    /// The deflection and its rate at `σ`.
    fn deflection_at(&self, sigma_s: f64) -> (f64, f64) {
        let coefficient = |n: usize| self.terms[n][0] - self.terms[n][1];
        let mut value = coefficient(TAYLOR_TERMS - 1);
        let mut rate = 0.0;
        for n in (0..TAYLOR_TERMS - 1).rev() {
            rate = rate * sigma_s + value;
            value = value * sigma_s + coefficient(n);
        }
        (value, rate)
    }

    /// The instant in `(0, remaining_s]` at which the deflection, inside at 0 and beyond the
    /// boundary at `remaining_s`, reaches it: Newton's iteration kept inside the bracket.
    fn crossing(&self, boundary_rad: f64, remaining_s: f64, end_deflection_rad: f64, up: bool) -> f64 {
        let sign = if up { 1.0 } else { -1.0 };
        // g < 0 inside, g ≥ 0 beyond.
        let g = |s: f64| {
            let (value, rate) = self.deflection_at(s);
            (sign * (value - boundary_rad), sign * rate)
        };
        let (mut lo, mut hi) = (0.0, remaining_s);
        // Start where the chord from the piece's start to its end meets the boundary.
        let g_lo = sign * (self.terms[0][0] - self.terms[0][1] - boundary_rad);
        let g_hi = sign * (end_deflection_rad - boundary_rad);
        let mut s = if g_lo < 0.0 && g_hi > g_lo { hi * (-g_lo / (g_hi - g_lo)) } else { 0.5 * hi };
        for _ in 0..64 {
            let (value, rate) = g(s);
            if value < 0.0 {
                lo = s;
            } else {
                hi = s;
            }
            let tolerance = 4.0 * f64::EPSILON * remaining_s;
            let newton = s - value / rate;
            // Converged: the step is below rounding (the point may sit on a bracket's end).
            if (newton - s).abs() <= tolerance || hi - lo <= tolerance {
                return newton.clamp(lo, hi);
            }
            s = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelId;

    fn state(seed: u64) -> [f64; 8] {
        let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        std::array::from_fn(|i| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            if i < 4 { 0.1 * u } else { 2.0 * u }
        })
    }

    /// The step drops what lies off Φ's blocks; for every model and segment of the benchmark
    /// that is rounding, with a wide margin to the tolerance [`ModalStep::new`] enforces.
    #[test]
    fn phi_is_block_diagonal_in_every_segments_modal_basis_for_every_model() {
        let mut worst = 0.0f64;
        for model in ModelId::all() {
            let p = model.parameters();
            for slope in crate::gear_spring::GearSpring::new(&p).slopes_nm_per_rad() {
                let residual = phi_off_block_residual(&SegmentExponential::new(&p, slope).phi);
                assert!(residual <= 1e-11, "{model:?} at {slope} Nm/rad: {residual:e} of Φ off the blocks");
                worst = worst.max(residual);
            }
        }
        assert!(worst > 0.0, "the residual is measured, not assumed");
    }

    #[test]
    fn a_deflection_strictly_inside_a_segments_interior_is_in_that_segment() {
        let exact = ExactPlant::new(&PlantParameters::nominal());
        let dx = exact.spacing_rad;
        for (index, &(below, above)) in exact.interiors_rad.iter().enumerate() {
            let r = index as Region - 4;
            let inside = [below.max(-6.0 * dx), above.min(6.0 * dx)];
            for t in [1e-9, 0.25, 0.5, 0.75, 1.0 - 1e-9] {
                let d = inside[0] + t * (inside[1] - inside[0]);
                assert_eq!(exact.region(d), r, "deflection {d} in {r}'s interior ({below}, {above})");
            }
            for outside in [below - 1e-9 * dx, above + 1e-9 * dx].into_iter().filter(|d| d.is_finite()) {
                assert_ne!(exact.region(outside), r, "{outside}");
            }
        }
    }

    #[test]
    fn the_series_over_a_whole_sample_is_the_exact_step_in_every_segment_of_every_model() {
        let d = HeldDisturbance { motor_nm: 3.5, motor_ramp_nm: 0.02, tool_nm: -7.0, tool_ramp_nm: -0.01 };
        for model in ModelId::all() {
            let exact = ExactPlant::new(&model.parameters());
            for r in -4..=4 {
                let mut x = state((r + 17) as u64);
                // Put the deflection in the middle of segment r.
                let middle = (r as f64 + if r < 0 { -0.5 } else { 0.5 }) * exact.spacing_rad;
                x[1] = x[0] - if r == 0 { 0.3 * exact.spacing_rad } else { middle };
                assert_eq!(exact.region(x[0] - x[1]), r);
                let segment = &exact.segments[r.unsigned_abs() as usize];
                let offset = &exact.region_offsets[(r + 4) as usize];
                let xi: [f64; 8] = (segment.basis.from_physical * PlantColumn::from(x)).into();
                let next = segment.apply(&xi, 1.5 + d.motor_nm, d.tool_nm, d.motor_ramp_nm, d.tool_ramp_nm, offset);
                let fast = exact.physical(&next, r);
                let observed = segment.observe(&next);
                assert!((observed[0] - fast[0]).abs() < 1e-14 && (observed[1] - (fast[0] - fast[1])).abs() < 1e-14);
                assert!((observed[2] - exact.plant.tool_position_mm(&PlantState::from(fast))).abs() < 1e-12);
                let series = exact.series(&x, r, 0.0, 1.5, &d).state_at(SAMPLE_TIME_S);
                // Rounding is relative to the whole state with time in samples (rates in rad
                // per sample): the modal coordinates mix positions and rates.
                let per_sample = |i: usize| if i < 4 { 1.0 } else { SAMPLE_TIME_S };
                let size = (0..8).fold(0.0f64, |m, i| m.max((series[i] * per_sample(i)).abs()));
                for i in 0..8 {
                    let error = (fast[i] - series[i]).abs() * per_sample(i);
                    assert!(error < 1e-13 * size, "{model} r {r} x{i}: {} vs {}", fast[i], series[i]);
                }
            }
        }
    }

    #[test]
    fn a_model_s_shared_plant_is_built_once_and_steps_as_a_new_one_does() {
        let nominal = ModelId::Nominal.parameters();
        let shared = ExactPlant::shared(&nominal);
        assert!(Arc::ptr_eq(&shared, &ExactPlant::shared(&nominal)), "one plant per model");
        assert!(!Arc::ptr_eq(&shared, &ExactPlant::shared(&ModelId::M2(3).parameters())), "another model, another plant");
        let mut zero_sign = nominal;
        zero_sign.measurement_delay_s = -0.0;
        let mut zero = nominal;
        zero.measurement_delay_s = 0.0;
        assert!(!Arc::ptr_eq(&ExactPlant::shared(&zero_sign), &ExactPlant::shared(&zero)), "models are told apart by their bits");
        let new = ExactPlant::new(&nominal);
        let d = HeldDisturbance { motor_nm: 3.5, motor_ramp_nm: 0.05, tool_nm: -1.0, tool_ramp_nm: 0.2 };
        let (mut a, mut b) = (shared.at_rest(), new.at_rest());
        for k in 0..2000 {
            let torque_nm = 8.0 * (k as f64 * 0.01).sin();
            shared.step(&mut a, torque_nm, &d);
            new.step(&mut b, torque_nm, &d);
            assert_eq!(shared.physical_state(&a).map(f64::to_bits), new.physical_state(&b).map(f64::to_bits), "sample {k}");
        }
    }

    #[test]
    fn a_step_across_a_boundary_agrees_with_many_small_rk4_steps() {
        let p = PlantParameters::nominal();
        let exact = ExactPlant::new(&p);
        let plant = Plant::new(&p);
        let dx = exact.spacing_rad;
        // Deflection just below 2 dx, rising fast: it crosses into segment 2 within the sample.
        let mut x = [0.0; 8];
        x[0] = 2.0 * dx - 2e-4;
        x[4] = 1.0;
        let d = HeldDisturbance { motor_nm: 3.5, motor_ramp_nm: 0.05, tool_nm: 0.0, tool_ramp_nm: 0.0 };
        let mut s = exact.modal_state(&PlantState::from(x));
        assert_eq!(s.region, 1);
        exact.step(&mut s, 8.0, &d);
        assert_eq!(s.region, 2);
        let stepped = exact.physical_state(&s);
        assert_eq!(exact.region(stepped[0] - stepped[1]), 2);
        // RK4's error at the kink falls slowly (the step that holds it is only second order).
        let n = 16_384;
        let h = SAMPLE_TIME_S / n as f64;
        let at = |t: f64| PlantInputs {
            motor_torque_nm: 8.0,
            motor_disturbance_nm: d.motor_nm + d.motor_ramp_nm * (t / SAMPLE_TIME_S),
            tool_disturbance_nm: 0.0,
        };
        let mut y = PlantState::from(x);
        for j in 0..n {
            let t = j as f64 * h;
            y = plant.rk4_step(&y, h, &at(t), &at(t + 0.5 * h), &at(t + h));
        }
        for i in 0..8 {
            let scale = if i < 4 { 0.1 } else { 2.0 };
            assert!((stepped[i] - y[i]).abs() < 1e-12 * scale, "x{i}: {} vs {}", stepped[i], y[i]);
        }
    }

    #[cfg(target_arch = "x86_64")]
    proptest::proptest! {
        #[test]
        fn the_avx2_step_is_the_portable_step_to_the_bit(
            x in proptest::array::uniform8(-0.2f64..0.2),
            inputs in proptest::array::uniform4(-25.0f64..25.0),
            segment in 0usize..SEGMENTS,
            model in 0usize..23,
        ) {
            if !std::arch::is_x86_feature_detected!("avx2") {
                return Ok(());
            }
            let model = ModelId::all().nth(model).expect("23 models");
            let exact = ExactPlant::new(&model.parameters());
            let step = &exact.segments[segment];
            let offset = &exact.region_offsets[segment + 4];
            let [u, v, u_ramp, v_ramp] = inputs;
            let portable = step.apply(&x, u, v, u_ramp, v_ramp, offset);
            // SAFETY: the processor has AVX2 (checked above).
            let (vector, observed) = unsafe {
                let (low, high, outputs) = step.apply_avx2(&x, u, v, u_ramp, v_ramp, offset);
                (octet_of(low, high).0, quartet_of(outputs))
            };
            proptest::prop_assert_eq!(portable.map(f64::to_bits), vector.map(f64::to_bits));
            proptest::prop_assert_eq!(step.observe(&portable).map(f64::to_bits), observed.map(f64::to_bits));
        }
    }
}
