//! The site adjustment as an [`lsq::Problem`](crate::lsq::Problem).
//!
//! Parameter blocks: one per sensor with anything free — its free position coordinates, its
//! rotation (three incremental body rotations `R ← R · Exp(δω)` when all angles are free, the
//! free Euler angles otherwise, nothing when the orientation is held) and its cable offset —
//! and one eliminable 3-D block per unknown or prior point. Residual blocks, in this order:
//! every AOA term (2 rows), every TDOA term (1 row), then the priors (3 rows each: sensor
//! position, sensor orientation `Log(R₀ᵀ R)` or the free angles' differences, point position).
//!
//! Jacobians, with `s = Rᵀ (q − p)`, `ρ = hypot(s_x, s_y)`, `r = ‖s‖`:
//! `∂az/∂s = (−s_y, s_x, 0)/ρ²`, `∂el/∂s = (−s_x s_z/ρ, −s_y s_z/ρ, ρ)/r²`,
//! `∂s/∂q = Rᵀ`, `∂s/∂p = −Rᵀ`, `∂s/∂δω = [s]×` (incremental), `[s]× E` (Euler, `E` the
//! body-rate matrix of [`Pose::body_rates_from_angle_rates`]).
//! TDOA `d = ‖p_s − q‖ + c_s − ‖p_r − q‖ − c_r`: `∂d/∂p_s = u_s`, `∂d/∂p_r = −u_r`,
//! `∂d/∂q = u_r − u_s` (`u = (p − q)/‖p − q‖`), `∂d/∂c_s = 1`, `∂d/∂c_r = −1`.

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector3};

use crate::geometry::{Pose, PoseParam, exp_so3, log_so3, wrap_angle_rad};
use crate::lsq::{ParamBlock, Problem, ResidualBlock};

use super::input::{PointKnowledge, SiteInput};

/// How a sensor's orientation is parametrised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RotationMode {
    /// Held: not a parameter.
    Held,
    /// `R ← R · Exp(δω)`, three body rotations.
    Incremental,
    /// The free Euler angles.
    Euler,
}

/// One sensor's columns: indices into `x, y, z, r₁, r₂, r₃, c` (r = body rotations or yaw,
/// pitch, roll).
#[derive(Debug, Clone)]
pub(crate) struct SensorLayout {
    pub block: Option<usize>,
    pub cols: Vec<usize>,
    pub mode: RotationMode,
}

/// The iterate of one sensor.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SensorState {
    pub position_m: Vector3<f64>,
    pub rotation: Matrix3<f64>,
    /// yaw, pitch, roll (rad): the parameters in Euler mode, the start in the others.
    pub angles: [f64; 3],
    pub offset_m: f64,
}

/// The whole iterate.
#[derive(Debug, Clone)]
pub(crate) struct SiteState {
    pub sensors: Vec<SensorState>,
    pub points: Vec<Vector3<f64>>,
}

/// One residual block.
#[derive(Debug, Clone, Copy)]
enum Term {
    Aoa(usize),
    Tdoa(usize),
    SensorPosition(usize),
    SensorOrientation(usize),
    Point(usize),
}

/// The site adjustment problem.
pub(crate) struct SiteProblem<'a> {
    pub input: &'a SiteInput,
    pub blocks: Vec<ParamBlock>,
    pub sensors: Vec<SensorLayout>,
    /// Per point, its block (None when surveyed).
    pub point_blocks: Vec<Option<usize>>,
    terms: Vec<Term>,
    /// Per block, whose it is.
    owner: Vec<Owner>,
    pub state: SiteState,
}

/// Whose a parameter block is.
#[derive(Debug, Clone, Copy)]
enum Owner {
    Sensor(usize),
    Point(usize),
}

impl<'a> SiteProblem<'a> {
    /// Builds the blocks and terms; the state is the input's start values.
    pub(crate) fn new(input: &'a SiteInput) -> Self {
        let mut blocks = Vec::new();
        let mut sensors = Vec::new();
        let axis = ["x", "y", "z"];
        for s in &input.sensors {
            let mut cols = Vec::new();
            let mut names = Vec::new();
            for (k, p) in [PoseParam::X, PoseParam::Y, PoseParam::Z]
                .iter()
                .enumerate()
            {
                if !s.fixed.contains(*p) {
                    cols.push(k);
                    names.push(format!("sensor {} {}", s.id, axis[k]));
                }
            }
            let mode = if !s.solve_orientation || s.fixed.free_count() == 0 {
                RotationMode::Held
            } else if s.fixed.all_angles_free() {
                RotationMode::Incremental
            } else if [PoseParam::Yaw, PoseParam::Pitch, PoseParam::Roll]
                .iter()
                .all(|p| s.fixed.contains(*p))
            {
                RotationMode::Held
            } else {
                RotationMode::Euler
            };
            match mode {
                RotationMode::Held => {}
                RotationMode::Incremental => {
                    for (k, a) in axis.iter().enumerate() {
                        cols.push(3 + k);
                        names.push(format!("sensor {} rotation about its {a}", s.id));
                    }
                }
                RotationMode::Euler => {
                    for (k, p) in [PoseParam::Yaw, PoseParam::Pitch, PoseParam::Roll]
                        .iter()
                        .enumerate()
                    {
                        if !s.fixed.contains(*p) {
                            cols.push(3 + k);
                            names.push(format!("sensor {} {}", s.id, p.name()));
                        }
                    }
                }
            }
            if s.solve_cable_offset {
                cols.push(6);
                names.push(format!("cable offset {}", s.id));
            }
            let block = (!cols.is_empty()).then(|| {
                blocks.push(ParamBlock {
                    param_names: names,
                    eliminable: false,
                });
                blocks.len() - 1
            });
            sensors.push(SensorLayout { block, cols, mode });
        }
        let point_blocks: Vec<Option<usize>> = input
            .points
            .iter()
            .map(|p| match p.knowledge {
                PointKnowledge::Surveyed => None,
                _ => {
                    blocks.push(ParamBlock {
                        param_names: axis.iter().map(|a| format!("point {} {a}", p.id)).collect(),
                        eliminable: true,
                    });
                    Some(blocks.len() - 1)
                }
            })
            .collect();
        let mut terms: Vec<Term> = (0..input.aoa.len()).map(Term::Aoa).collect();
        terms.extend((0..input.tdoa.len()).map(Term::Tdoa));
        for (i, s) in input.sensors.iter().enumerate() {
            if s.position_prior_sigma_m.is_some() && sensors[i].cols.iter().any(|&c| c < 3) {
                terms.push(Term::SensorPosition(i));
            }
            if s.orientation_prior_sigma_rad.is_some() && sensors[i].mode != RotationMode::Held {
                terms.push(Term::SensorOrientation(i));
            }
        }
        for (i, p) in input.points.iter().enumerate() {
            if matches!(p.knowledge, PointKnowledge::Prior { .. }) {
                terms.push(Term::Point(i));
            }
        }
        let state = SiteState {
            sensors: input
                .sensors
                .iter()
                .map(|s| SensorState {
                    position_m: s.pose.position_m,
                    rotation: s.pose.world_from_sensor_rotation(),
                    angles: [s.pose.yaw_rad, s.pose.pitch_rad, s.pose.roll_rad],
                    offset_m: s.cable_offset_m,
                })
                .collect(),
            points: input.points.iter().map(|p| p.position_m).collect(),
        };
        let mut owner = vec![Owner::Point(0); blocks.len()];
        for (i, s) in sensors.iter().enumerate() {
            if let Some(b) = s.block {
                owner[b] = Owner::Sensor(i);
            }
        }
        for (p, b) in point_blocks.iter().enumerate() {
            if let Some(b) = b {
                owner[*b] = Owner::Point(p);
            }
        }
        Self {
            input,
            blocks,
            sensors,
            point_blocks,
            terms,
            owner,
            state,
        }
    }

    /// The number of AOA + TDOA terms (the measurement blocks come first).
    pub(crate) fn measurement_count(&self) -> usize {
        self.input.aoa.len() + self.input.tdoa.len()
    }

    /// The pose of sensor `i` at the current state (Euler angles per CONVENTIONS).
    pub(crate) fn pose(&self, i: usize) -> Pose {
        let s = &self.state.sensors[i];
        match self.sensors[i].mode {
            RotationMode::Incremental => Pose::from_rotation(s.position_m, &s.rotation),
            _ => Pose::new(s.position_m, s.angles[0], s.angles[1], s.angles[2]),
        }
    }

    /// The 2 × 7 Jacobian of (azimuth, elevation) w.r.t. `x, y, z, r₁, r₂, r₃, c` of the
    /// sensor and the 2 × 3 w.r.t. the point, with the predicted angles.
    pub(crate) fn aoa_model(
        &self,
        sensor: usize,
        q: &Vector3<f64>,
    ) -> ([f64; 2], SMatrix<f64, 2, 7>, SMatrix<f64, 2, 3>) {
        let st = &self.state.sensors[sensor];
        let rt = st.rotation.transpose();
        let s = rt * (q - st.position_m);
        let rho2 = s.x * s.x + s.y * s.y;
        let rho = rho2.sqrt();
        let r2 = rho2 + s.z * s.z;
        let az = s.y.atan2(s.x);
        let el = s.z.atan2(rho);
        let d_s = SMatrix::<f64, 2, 3>::new(
            -s.y / rho2,
            s.x / rho2,
            0.0,
            -s.x * s.z / (rho * r2),
            -s.y * s.z / (rho * r2),
            rho / r2,
        );
        let dq = d_s * rt;
        let skew = s.cross_matrix();
        let drot = match self.sensors[sensor].mode {
            RotationMode::Euler => {
                let e = Pose::new(st.position_m, st.angles[0], st.angles[1], st.angles[2])
                    .body_rates_from_angle_rates();
                d_s * skew * e
            }
            _ => d_s * skew,
        };
        let mut j = SMatrix::<f64, 2, 7>::zeros();
        j.fixed_view_mut::<2, 3>(0, 0).copy_from(&(-dq));
        j.fixed_view_mut::<2, 3>(0, 3).copy_from(&drot);
        ([az, el], j, dq)
    }

    fn sensor_jacobian(&self, sensor: usize, full: &[f64], rows: usize) -> DMatrix<f64> {
        let cols = &self.sensors[sensor].cols;
        DMatrix::from_fn(rows, cols.len(), |r, c| full[r * 7 + cols[c]])
    }

    /// Predicted TDOA (m) and its unit vectors `u_s, u_r`.
    pub(crate) fn tdoa_model(&self, t: usize) -> (f64, Vector3<f64>, Vector3<f64>) {
        let term = &self.input.tdoa[t];
        let q = self.state.points[term.point];
        let (ss, sr) = (
            &self.state.sensors[term.sensor],
            &self.state.sensors[term.reference],
        );
        let ds = ss.position_m - q;
        let dr = sr.position_m - q;
        let (ns, nr) = (ds.norm(), dr.norm());
        (ns + ss.offset_m - nr - sr.offset_m, ds / ns, dr / nr)
    }
}

/// `J_r⁻¹(φ)`, the inverse right Jacobian of SO(3): `Log(R₀ᵀ R Exp(δ)) ≈ φ + J_r⁻¹(φ) δ`.
fn right_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let k = phi.cross_matrix();
    if theta < 1e-8 {
        return Matrix3::identity() + k * 0.5;
    }
    let coef = 1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin());
    Matrix3::identity() + k * 0.5 + k * k * coef
}

impl Problem for SiteProblem<'_> {
    type State = SiteState;

    fn blocks(&self) -> &[ParamBlock] {
        &self.blocks
    }

    fn residual_block_count(&self) -> usize {
        self.terms.len()
    }

    fn robust(&self, i: usize) -> bool {
        i < self.measurement_count()
    }

    fn residual_block(&self, i: usize, with_jacobians: bool) -> Option<ResidualBlock> {
        let mut jacobians = Vec::new();
        let residual = match self.terms[i] {
            Term::Aoa(t) => {
                let term = &self.input.aoa[t];
                let q = self.state.points[term.point];
                let (pred, js, jq) = self.aoa_model(term.sensor, &q);
                let inv = 1.0 / term.sigma_rad;
                if with_jacobians {
                    if let Some(b) = self.sensors[term.sensor].block {
                        let js = js * inv;
                        let full: Vec<f64> = (0..2)
                            .flat_map(|r| (0..7).map(move |c| js[(r, c)]))
                            .collect();
                        jacobians.push((b, self.sensor_jacobian(term.sensor, &full, 2)));
                    }
                    if let Some(b) = self.point_blocks[term.point] {
                        jacobians.push((b, DMatrix::from_fn(2, 3, |r, c| jq[(r, c)] * inv)));
                    }
                }
                DVector::from_vec(vec![
                    wrap_angle_rad(pred[0] - term.measured.azimuth_rad) * inv,
                    (pred[1] - term.measured.elevation_rad) * inv,
                ])
            }
            Term::Tdoa(t) => {
                let term = &self.input.tdoa[t];
                let (pred, us, ur) = self.tdoa_model(t);
                let inv = 1.0 / term.sigma_m;
                if with_jacobians {
                    for (sensor, u, sign) in [(term.sensor, us, 1.0), (term.reference, ur, -1.0)] {
                        if let Some(b) = self.sensors[sensor].block {
                            let mut full = [0.0; 7];
                            for k in 0..3 {
                                full[k] = sign * u[k] * inv;
                            }
                            full[6] = sign * inv;
                            jacobians.push((b, self.sensor_jacobian(sensor, &full, 1)));
                        }
                    }
                    if let Some(b) = self.point_blocks[term.point] {
                        let g = (ur - us) * inv;
                        jacobians.push((b, DMatrix::from_row_slice(1, 3, g.as_slice())));
                    }
                }
                DVector::from_element(1, (pred - term.tdoa_m) * inv)
            }
            Term::SensorPosition(s) => {
                let sigma = self.input.sensors[s].position_prior_sigma_m?;
                let st = &self.state.sensors[s];
                let r = (st.position_m - self.input.sensors[s].pose.position_m) / sigma;
                if with_jacobians && let Some(b) = self.sensors[s].block {
                    let mut full = vec![0.0; 21];
                    for k in 0..3 {
                        full[k * 7 + k] = 1.0 / sigma;
                    }
                    jacobians.push((b, self.sensor_jacobian(s, &full, 3)));
                }
                DVector::from_column_slice(r.as_slice())
            }
            Term::SensorOrientation(s) => {
                let sigma = self.input.sensors[s].orientation_prior_sigma_rad?;
                let st = &self.state.sensors[s];
                let start = &self.input.sensors[s].pose;
                let mut full = vec![0.0; 21];
                let r = match self.sensors[s].mode {
                    RotationMode::Incremental => {
                        let phi = log_so3(
                            &(start.world_from_sensor_rotation().transpose() * st.rotation),
                        );
                        let jr = right_jacobian_inverse(&phi);
                        for r in 0..3 {
                            for c in 0..3 {
                                full[r * 7 + 3 + c] = jr[(r, c)] / sigma;
                            }
                        }
                        phi / sigma
                    }
                    _ => {
                        for k in 0..3 {
                            full[k * 7 + 3 + k] = 1.0 / sigma;
                        }
                        Vector3::new(
                            wrap_angle_rad(st.angles[0] - start.yaw_rad),
                            st.angles[1] - start.pitch_rad,
                            wrap_angle_rad(st.angles[2] - start.roll_rad),
                        ) / sigma
                    }
                };
                if with_jacobians && let Some(b) = self.sensors[s].block {
                    jacobians.push((b, self.sensor_jacobian(s, &full, 3)));
                }
                DVector::from_column_slice(r.as_slice())
            }
            Term::Point(p) => {
                let PointKnowledge::Prior { sigma_m } = self.input.points[p].knowledge else {
                    return None;
                };
                let r = (self.state.points[p] - self.input.points[p].position_m) / sigma_m;
                if with_jacobians && let Some(b) = self.point_blocks[p] {
                    jacobians.push((b, DMatrix::identity(3, 3) / sigma_m));
                }
                DVector::from_column_slice(r.as_slice())
            }
        };
        residual
            .iter()
            .all(|v| v.is_finite())
            .then_some(ResidualBlock {
                residual,
                jacobians,
            })
    }

    fn retract(&mut self, block: usize, delta: &[f64]) {
        let Some(&owner) = self.owner.get(block) else {
            return;
        };
        if let Owner::Sensor(i) = owner {
            let layout = &self.sensors[i];
            let st = &mut self.state.sensors[i];
            let mut full = [0.0; 7];
            for (k, &c) in layout.cols.iter().enumerate() {
                full[c] = delta[k];
            }
            st.position_m += Vector3::new(full[0], full[1], full[2]);
            st.offset_m += full[6];
            match layout.mode {
                RotationMode::Held => {}
                RotationMode::Incremental => {
                    st.rotation *= exp_so3(&Vector3::new(full[3], full[4], full[5]));
                }
                RotationMode::Euler => {
                    let half_pi = std::f64::consts::FRAC_PI_2;
                    st.angles = [
                        wrap_angle_rad(st.angles[0] + full[3]),
                        (st.angles[1] + full[4]).clamp(-half_pi, half_pi),
                        wrap_angle_rad(st.angles[2] + full[5]),
                    ];
                    st.rotation =
                        Pose::new(st.position_m, st.angles[0], st.angles[1], st.angles[2])
                            .world_from_sensor_rotation();
                }
            }
        } else if let Owner::Point(p) = owner {
            self.state.points[p] += Vector3::new(delta[0], delta[1], delta[2]);
        }
    }

    fn state(&self) -> SiteState {
        self.state.clone()
    }

    fn set_state(&mut self, state: SiteState) {
        self.state = state;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adjust::{
        AdjustOptions, AdjustPoint, AdjustSensor, AoaTerm, PointKnowledge, TdoaTerm,
    };
    use crate::geometry::Aoa;
    use crate::model::FixedParams;

    /// Four ceiling sensors, two surveyed points and six tags, every sensor seeing every point
    /// by AOA and TDOA (against S1); the measurements are arbitrary (the test moves the state).
    fn site() -> SiteInput {
        let sensors = [
            (0.3, 0.3, 3.6),
            (9.7, 0.3, 3.9),
            (9.7, 7.7, 3.4),
            (0.3, 7.7, 3.8),
        ]
        .iter()
        .enumerate()
        .map(|(i, &(x, y, z))| AdjustSensor {
            id: format!("S{}", i + 1),
            pose: Pose::new(Vector3::new(x, y, z), 0.7 + 1.6 * i as f64, -0.4, 0.05),
            fixed: FixedParams::NONE,
            solve_orientation: true,
            cable_offset_m: 0.3 * i as f64,
            solve_cable_offset: i != 0,
            position_prior_sigma_m: None,
            orientation_prior_sigma_rad: None,
        })
        .collect();
        let points: Vec<AdjustPoint> = (0..8)
            .map(|j| AdjustPoint {
                id: format!("T{j}"),
                position_m: Vector3::new(
                    2.0 + 0.8 * j as f64,
                    1.5 + (j as f64 * 1.3) % 5.0,
                    0.3 + 0.2 * j as f64,
                ),
                knowledge: if j < 2 {
                    PointKnowledge::Surveyed
                } else {
                    PointKnowledge::Unknown
                },
            })
            .collect();
        let mut aoa = Vec::new();
        let mut tdoa = Vec::new();
        for point in 0..points.len() {
            for sensor in 0..4 {
                aoa.push(AoaTerm {
                    sensor,
                    point,
                    measured: Aoa::new(0.1 * sensor as f64, -0.3),
                    sigma_rad: 0.01,
                });
                if sensor > 0 {
                    tdoa.push(TdoaTerm {
                        sensor,
                        reference: 0,
                        point,
                        tdoa_m: 0.5,
                        sigma_m: 0.05,
                    });
                }
            }
        }
        SiteInput {
            sensors,
            points,
            aoa,
            tdoa,
            options: AdjustOptions::default(),
        }
    }

    /// Every analytic Jacobian (AOA w.r.t. pose and point in both rotation modes, TDOA w.r.t.
    /// positions, offsets and point, the priors) against central differences through
    /// `retract`, at a state away from the truth (non-zero residuals, rotated priors).
    #[test]
    fn jacobians_match_central_differences() {
        let mut input = site();
        // Sensor 2: Euler mode (roll held); sensor 3: priors; a prior point.
        input.sensors[1].fixed = FixedParams::NONE.with(PoseParam::Roll);
        input.sensors[2].position_prior_sigma_m = Some(0.1);
        input.sensors[2].orientation_prior_sigma_rad = Some(0.05);
        input.sensors[1].orientation_prior_sigma_rad = Some(0.05);
        input.points[1].knowledge = PointKnowledge::Prior { sigma_m: 0.02 };
        let mut problem = SiteProblem::new(&input);
        // Move away from the start so the priors' residuals are not zero.
        for b in 0..problem.blocks.len() {
            let d: Vec<f64> = (0..problem.blocks[b].dim())
                .map(|k| 0.03 * ((b * 7 + k) as f64).sin())
                .collect();
            problem.retract(b, &d);
        }
        assert!(problem.sensors[1].mode == RotationMode::Euler);
        assert!(problem.sensors[0].mode == RotationMode::Incremental);
        let h = 1e-6;
        let mut checked = 0;
        for i in 0..problem.residual_block_count() {
            let rb = problem.residual_block(i, true).unwrap();
            for (b, j) in &rb.jacobians {
                for k in 0..problem.blocks[*b].dim() {
                    let saved = problem.state();
                    let mut d = vec![0.0; problem.blocks[*b].dim()];
                    d[k] = h;
                    problem.retract(*b, &d);
                    let plus = problem.residual_block(i, false).unwrap().residual;
                    problem.set_state(saved.clone());
                    d[k] = -h;
                    problem.retract(*b, &d);
                    let minus = problem.residual_block(i, false).unwrap().residual;
                    problem.set_state(saved);
                    let num = (plus - minus) / (2.0 * h);
                    for r in 0..num.len() {
                        let scale = 1.0 + j[(r, k)].abs();
                        assert!(
                            (num[r] - j[(r, k)]).abs() < 1e-5 * scale,
                            "block {i} param {} row {r}: analytic {} numeric {}",
                            problem.blocks[*b].param_names[k],
                            j[(r, k)],
                            num[r]
                        );
                        checked += 1;
                    }
                }
            }
        }
        // AOA and TDOA terms of every kind were seen.
        assert!(checked > 500, "{checked}");
    }
}
