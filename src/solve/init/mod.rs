//! Automatic pose initialisation: a sensor's pose from its bearings of surveyed points, with no
//! rough pose, robust to gross outliers (wrong point ids, reflections).
//!
//! The input is a list of [`BearingPair`]s: a point `qᵢ` (world) and the unit bearing `bᵢ`
//! (sensor frame) the sensor measured it in, `b = (cos el cos az, cos el sin az, sin el)`
//! (CONVENTIONS "Angle of arrival"). Bearings may lie anywhere on the sphere — behind the
//! sensor, beyond ±90° azimuth — since nothing here uses the image plane. A pose maps
//! `qᵢ = R λᵢ bᵢ + p` with depths `λᵢ > 0`.
//!
//! # P3P (three points, position unknown) — [`p3p`]
//! With the depths `Λ = (λ₀, λ₁, λ₂)` the law of cosines gives, for each pair `ij`,
//!
//! ```text
//! ‖λᵢ bᵢ − λⱼ bⱼ‖² = λᵢ² + λⱼ² − 2 cᵢⱼ λᵢ λⱼ = aᵢⱼ,    cᵢⱼ = bᵢ·bⱼ,  aᵢⱼ = ‖qᵢ − qⱼ‖²,
//! ```
//!
//! i.e. `Λᵀ Mᵢⱼ Λ = aᵢⱼ` with symmetric 3 × 3 forms `Mᵢⱼ`. As in Lambda Twist (Persson &
//! Nordberg, ECCV 2018) the scale is eliminated into two homogeneous conics
//!
//! ```text
//! D₁ = a₁₂ M₀₁ − a₀₁ M₁₂,    D₂ = a₁₂ M₀₂ − a₀₂ M₁₂,    Λᵀ D₁ Λ = Λᵀ D₂ Λ = 0,
//! ```
//!
//! whose (up to four) common rays are the solutions. Every member `D₀ = D₁ + γ D₂` of their
//! pencil holds those rays too, and it is *degenerate* (a pair of planes through the origin)
//! where
//!
//! ```text
//! det(D₁ + γ D₂) = det D₁ + γ tr(adj(D₁) D₂) + γ² tr(D₁ adj(D₂)) + γ³ det D₂ = 0,
//! ```
//!
//! a cubic in `γ`, solved in closed form (Cardano / Viète) and polished by Newton; the member
//! `D₂` itself is also tried when the cubic loses its leading term. The eigen-decomposition
//! `D₀ = σ₀ v₀v₀ᵀ + σₐ vₐvₐᵀ + σ_b v_bv_bᵀ` with `σ₀ ≈ 0` and `σₐ σ_b < 0` (an indefinite member
//! — a real pair of planes — exists whenever there is a real solution; of several the best
//! conditioned is used) factors `Λᵀ D₀ Λ = 0` into the planes `vₐᵀΛ = ±s v_bᵀΛ`,
//! `s = √(−σ_b/σₐ)`. Each plane is spanned by `v₀` and `m = s vₐ ± v_b`; putting
//! `Λ = α v₀ + β m` into `D₁` (or `D₂`, whichever is better conditioned on the plane) gives a
//! binary quadratic `q₀α² + 2q₁αβ + q₂β² = 0`, solved in the stable form. The ray is scaled by
//! the equation of the longest side, rays with a non-positive depth are dropped, and the
//! depths are polished by up to five Gauss-Newton steps on the three law-of-cosines equations
//! (3 × 3 Jacobian; a step is kept only if it lowers the residual). The pose then follows from
//! the points in the sensor frame `sᵢ = λᵢ bᵢ` and the world points by Kabsch (below), which
//! always returns a proper rotation. Collinear world points make the conics degenerate and
//! give no solution.
//!
//! # Rotation only (position known) — [`wahba`], [`rotation_from_known_position`]
//! With `p` known each point gives a direction `wᵢ = (qᵢ − p)/‖qᵢ − p‖`, and `R` minimises
//! `Σ ‖R bᵢ − wᵢ‖²` (Wahba's problem). With `H = Σ wᵢ bᵢᵀ = U Σ Vᵀ` the minimiser is
//! `R = U diag(1, 1, det(U Vᵀ)) Vᵀ` (Kabsch, with the determinant fix so that `R` is a rotation,
//! not a reflection); unique unless all directions are (anti)parallel (`σ₂ = 0`), which is
//! reported as [`InitError::Collinear`]. Two pairs suffice.
//!
//! # Scoring
//! A hypothesis `(R, p)` predicts `sᵢ = Rᵀ(qᵢ − p)`, and its error on point `i` is the angle
//! `θᵢ = atan2(‖sᵢ × bᵢ‖, sᵢ·bᵢ)` between predicted and measured bearing (a point behind the
//! predicted sensor simply has a large angle). Point `i` is an inlier when `θᵢ < T`; the cost
//! is the truncated (MSAC, Torr & Zisserman 2000) sum `Σ min(θᵢ², T²)` over **all** points,
//! which ranks poses by how well they fit their inliers as well as by how many they have. The
//! default `T = 3.035 σ` with `σ = 1°` per axis ([`InitSettings::for_noise`]): `θ²/σ²` of a
//! correct point is χ² with two degrees of freedom, whose 99 % quantile is 9.21. A random
//! (outlier) bearing falls within 3° of the prediction with probability
//! `(1 − cos 3°)/2 ≈ 7 · 10⁻⁴`, so chance agreement is rare.
//!
//! # Hypotheses
//! With at most [`InitSettings::exhaustive_max_points`] usable points (12: 220 triples) every
//! triple (pair, with a known position) is solved. Above it RANSAC (Fischler & Bolles 1981)
//! draws samples with the seeded [`crate::stats::Rng`] and stops after
//! `N = ln(1 − c) / ln(1 − wᵐ)` samples, `c` = 99.9 % confidence, `w` the inlier share of the
//! best hypothesis so far and `m` the sample size, recomputed whenever `w` grows (capped by
//! [`InitSettings::max_samples`]). Distinct hypotheses (more than 5 cm or 1° apart) with the
//! lowest costs are kept; each is refined on its inliers by a small damped Gauss-Newton on the
//! bearing errors (see `refine.rs`), which also makes up for the noise of the minimal sample
//! the standard stopping rule ignores, and the inliers are re-selected at the refined pose.
//! The caller refines the chosen candidate with [`crate::solve::solve_flexible`]; the
//! candidates need only be in its basin.
//!
//! # Ambiguity and consensus
//! The best candidate must explain [`InitSettings::needed_inliers`] points, otherwise
//! [`InitError::NoConsensus`]. Another distinct candidate with as many inliers and a cost
//! within [`InitSettings::ambiguity_cost_ratio`] (1.5) of the best, plus the floor
//! `inliers · σ²` (the scale of a correct fit's cost, so that exact fits of three points with
//! costs ≈ 0 compare), is reported as an [`Ambiguity`]: the data cannot tell them apart.

mod candidate;
mod error;
mod hypotheses;
mod initialisation;
mod p3p;
mod pair;
mod refine;
mod rotation;
mod score;
mod settings;

pub use candidate::Candidate;
pub use error::InitError;
pub use hypotheses::initialise;
pub use initialisation::{Ambiguity, Initialisation};
pub use p3p::{P3pSolution, p3p};
pub use pair::BearingPair;
pub use rotation::{rotation_from_known_position, wahba};
pub use settings::{DEFAULT_NOISE_RAD, INLIER_SIGMAS, InitSettings};
