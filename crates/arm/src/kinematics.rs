//! Serial-arm kinematics from Denavit–Hartenberg parameters: forward kinematics of every link
//! frame and their 6×n geometric Jacobians, for the 7-dof KUKA LWR 4+ and LBR iiwa 14 R820.

use nalgebra::{DMatrix, Isometry3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};

/// One revolute joint in classic (distal) DH convention:
/// T_i = Rot_z(θ_i + offset) · Trans_z(d) · Trans_x(a) · Rot_x(α).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhJoint {
    /// Link length a (m).
    pub a: f64,
    /// Link twist α (rad).
    pub alpha: f64,
    /// Link offset d (m).
    pub d: f64,
    /// Joint-angle offset (rad).
    pub theta_offset: f64,
    /// Joint limit: |q| <= limit (rad).
    pub limit: f64,
}

impl DhJoint {
    fn transform(&self, q: f64) -> Matrix4<f64> {
        let (st, ct) = (q + self.theta_offset).sin_cos();
        let (sa, ca) = self.alpha.sin_cos();
        Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            self.a * ct, //
            st,
            ct * ca,
            -ct * sa,
            self.a * st, //
            0.0,
            sa,
            ca,
            self.d, //
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }
}

/// A joint configuration outside the limits.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("joint {joint} at {value} rad is outside its limit ±{limit} rad")]
pub struct LimitError {
    /// Index of the joint.
    pub joint: usize,
    /// Its angle.
    pub value: f64,
    /// Its limit.
    pub limit: f64,
}

/// A serial arm of revolute joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    /// The joints, base to tip.
    pub joints: Vec<DhJoint>,
}

impl Arm {
    /// The KUKA LWR 4+ in classic DH parameters (the public values used across the LWR
    /// literature: d = 0.3105, 0, 0.4, 0, 0.39, 0, 0.078 m; α = ±π/2 alternating; a = 0) with its
    /// joint limits ±2.967 rad (170°) on joints 1, 3, 5, 7 and ±2.094 rad (120°) on 2, 4, 6.
    pub fn kuka_lwr() -> Self {
        use std::f64::consts::FRAC_PI_2;
        let d = [0.3105, 0.0, 0.4, 0.0, 0.39, 0.0, 0.078];
        let alpha = [
            FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, 0.0,
        ];
        Self::from_d_alpha(
            &d,
            &alpha,
            &[2.967, 2.094, 2.967, 2.094, 2.967, 2.094, 2.967],
        )
    }

    /// A chain with a = 0 and no angle offsets, from its d, α and limits.
    fn from_d_alpha(d: &[f64], alpha: &[f64], limit: &[f64]) -> Self {
        let joints = (0..d.len())
            .map(|i| DhJoint {
                a: 0.0,
                alpha: alpha[i],
                d: d[i],
                theta_offset: 0.0,
                limit: limit[i],
            })
            .collect();
        Self { joints }
    }

    /// The KUKA LBR iiwa 14 R820 in classic DH parameters, with KUKA's joint directions (A2 and
    /// A6 about +y, A4 about −y of the zero posture, where the arm points straight up): d = 0.36,
    /// 0, 0.42, 0, 0.40, 0, 0.126 m (KUKA's spec sheet: base to shoulder, shoulder to elbow, elbow
    /// to wrist, wrist to flange), α = −π/2, π/2, π/2, −π/2, −π/2, π/2, 0, a = 0; joint limits
    /// ±170°, ±120°, ±170°, ±120°, ±170°, ±120°, ±175° (spec sheet). Frame 7 is the flange, its z
    /// axis the tool axis. The same chain as `crates/env/robots/iiwa14.urdf` (tested).
    pub fn kuka_iiwa14() -> Self {
        use std::f64::consts::FRAC_PI_2;
        let d = [0.36, 0.0, 0.42, 0.0, 0.40, 0.0, 0.126];
        let alpha = [
            -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, 0.0,
        ];
        let limit = [170.0f64, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0].map(f64::to_radians);
        Self::from_d_alpha(&d, &alpha, &limit)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Checks every joint against its limit.
    pub fn check_limits(&self, q: &[f64]) -> Result<(), LimitError> {
        match self
            .joints
            .iter()
            .zip(q)
            .position(|(j, &v)| v.is_nan() || v.abs() > j.limit)
        {
            Some(joint) => Err(LimitError {
                joint,
                value: q[joint],
                limit: self.joints[joint].limit,
            }),
            None => Ok(()),
        }
    }

    /// `q` clamped into the limits.
    pub fn clamp_to_limits(&self, q: &[f64]) -> Vec<f64> {
        self.joints
            .iter()
            .zip(q)
            .map(|(j, &v)| v.clamp(-j.limit, j.limit))
            .collect()
    }

    /// The base frame followed by the frame of every link, base to tip (`dof() + 1` poses; the
    /// last is the end-effector flange).
    ///
    /// # Panics
    /// If `q.len() != dof()` (a programmer error).
    pub fn forward(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.dof(), "one angle per joint");
        let mut t = Matrix4::identity();
        let mut frames = vec![Isometry3::identity()];
        for (joint, &qi) in self.joints.iter().zip(q) {
            t *= joint.transform(qi);
            frames.push(to_isometry(&t));
        }
        frames
    }

    /// The 6 × dof geometric Jacobian of the origin of frame `frame` (0 = base, dof() = flange):
    /// rows 0–2 map q̇ to the origin's linear velocity, rows 3–5 to the frame's angular velocity,
    /// both in the base frame. Joints beyond `frame` do not move it (zero columns).
    pub fn jacobian(&self, q: &[f64], frame: usize) -> DMatrix<f64> {
        let frames = self.forward(q);
        self.point_jacobian(&frames, frame, &frames[frame].translation.vector)
    }

    /// The 6 × dof geometric Jacobian of a point `p` (world coordinates) rigidly attached to
    /// frame `frame`, from that configuration's [`Arm::forward`] `frames`: rows 0..3 the point's
    /// linear velocity, rows 3..6 the frame's angular velocity, both in the base frame. Joints
    /// after `frame` do not move it.
    pub fn point_jacobian(
        &self,
        frames: &[Isometry3<f64>],
        frame: usize,
        p: &Vector3<f64>,
    ) -> DMatrix<f64> {
        let mut j = DMatrix::zeros(6, self.dof());
        // Joint i turns about the z axis of frame i (the frame before it).
        for i in 0..frame.min(self.dof()) {
            let z: Vector3<f64> = frames[i].rotation * Vector3::z();
            let o = frames[i].translation.vector;
            let lin = z.cross(&(p - o));
            for r in 0..3 {
                j[(r, i)] = lin[r];
                j[(r + 3, i)] = z[r];
            }
        }
        j
    }
}

fn to_isometry(t: &Matrix4<f64>) -> Isometry3<f64> {
    let r = Rotation3::from_matrix_unchecked(t.fixed_view::<3, 3>(0, 0).into_owned());
    Isometry3::from_parts(
        Translation3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_pose_is_straight_up() {
        let arm = Arm::kuka_lwr();
        let frames = arm.forward(&[0.0; 7]);
        let tip = frames[7].translation.vector;
        assert!(
            (tip - Vector3::new(0.0, 0.0, 0.3105 + 0.4 + 0.39 + 0.078)).norm() < 1e-12,
            "{tip}"
        );
        // The elbow (frame 3, after joints 1-3) sits at d1 + d3.
        assert!((frames[3].translation.vector - Vector3::new(0.0, 0.0, 0.7105)).norm() < 1e-12);
    }

    #[test]
    fn hand_computed_poses() {
        use std::f64::consts::FRAC_PI_2;
        let arm = Arm::kuka_lwr();
        // Joint 2 at +90°: everything above the shoulder (0.4 + 0.39 + 0.078) lies horizontal,
        // along the base's −x axis (z_1 = −y_0 for α_1 = +90°, rotating +z towards −x).
        let tip = arm.forward(&[0.0, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0])[7]
            .translation
            .vector;
        assert!(
            (tip - Vector3::new(-0.868, 0.0, 0.3105)).norm() < 1e-9,
            "{tip}"
        );
        // Joint 1 at +90° then turns the base's −x onto −y: the tip goes to (0, −0.868, 0.3105).
        let tip = arm.forward(&[FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0])[7]
            .translation
            .vector;
        assert!(
            (tip - Vector3::new(0.0, -0.868, 0.3105)).norm() < 1e-9,
            "{tip}"
        );
        // Joint 4 at +90°: the forearm (0.39 + 0.078) folds horizontal from the elbow at 0.7105.
        let tip = arm.forward(&[0.0, 0.0, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0])[7]
            .translation
            .vector;
        assert!(
            (tip.z - 0.7105).abs() < 1e-9
                && (tip.norm_squared() - 0.7105f64.powi(2) - 0.468f64.powi(2)).abs() < 1e-9,
            "{tip}"
        );
    }

    #[test]
    fn limits_are_enforced() {
        let arm = Arm::kuka_lwr();
        assert!(
            arm.check_limits(&[2.9, 2.0, -2.9, -2.0, 0.0, 2.0, 2.96])
                .is_ok()
        );
        let err = arm
            .check_limits(&[0.0, 2.2, 0.0, 0.0, 0.0, 0.0, 0.0])
            .unwrap_err();
        assert_eq!((err.joint, err.limit), (1, 2.094));
        assert!(
            arm.check_limits(&[0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0])
                .is_err()
        );
        assert_eq!(
            arm.clamp_to_limits(&[3.5, -3.0, 0.1, 0.0, 0.0, 0.0, 0.0])[..2],
            [2.967, -2.094]
        );
    }
}
