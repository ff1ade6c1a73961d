//! The tool-tip velocity task (paper eq. (4)).

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector6};
use pivot_kinematics::{Chain, ChainData, LinkId};

use crate::{find_link, UnknownFrame};

/// Tip task: J = the tip's Jacobian (6 rows, or its 3 linear rows), ẋ = K'_p ẋ_input.
#[derive(Clone, Debug)]
pub struct TipTask {
    tip: LinkId,
    /// Track only the linear part of the input (the paper's 6-DoF hardware test).
    pub translation_only: bool,
    /// K'_p: scaling from the input console's twist to the tip's.
    pub gain: f64,
    jac: Matrix6xX<f64>,
}

impl TipTask {
    pub fn new(
        chain: &Chain,
        tip_link: &str,
        translation_only: bool,
        gain: f64,
    ) -> Result<Self, UnknownFrame> {
        Ok(Self {
            tip: find_link(chain, tip_link, "tool tip")?,
            translation_only,
            gain,
            jac: Matrix6xX::zeros(chain.dof()),
        })
    }

    /// Task rows: 3 or 6.
    pub fn rows(&self) -> usize {
        if self.translation_only {
            3
        } else {
            6
        }
    }

    /// Writes J (rows × n) and ẋ for the commanded input twist `[v; ω]` (base frame).
    pub fn evaluate(
        &mut self,
        chain: &Chain,
        data: &ChainData,
        input: &Vector6<f64>,
        jacobian: &mut DMatrix<f64>,
        target: &mut DVector<f64>,
    ) {
        chain.point_jacobian(data, self.tip, &Point3::origin(), &mut self.jac);
        for r in 0..self.rows() {
            for c in 0..chain.dof() {
                jacobian[(r, c)] = self.jac[(r, c)];
            }
            target[r] = self.gain * input[r];
        }
    }

    /// The twist the task asks of the tip for an input twist: K'_p ẋ_input, its angular
    /// part zero when only the translation is tracked (base frame).
    pub fn commanded(&self, input: &Vector6<f64>) -> Vector6<f64> {
        let mut out = input * self.gain;
        for r in self.rows()..6 {
            out[r] = 0.0;
        }
        out
    }

    /// The acceleration-level task: J q̈ = s ẍ + bias with ẍ = K_a (K'_p ẋ_input − J q̇)
    /// (the commanded acceleration closes the gap to the commanded twist) and
    /// bias = −J̇ q̇ of the tip. Needs forward kinematics at q first.
    pub fn evaluate_acceleration(
        &mut self,
        chain: &Chain,
        data: &ChainData,
        input: &Vector6<f64>,
        dq: &[f64],
        accel_gain: f64,
        rows: crate::BiasedRows,
    ) -> Result<(), pivot_kinematics::KinematicsError> {
        let (target, bias) = (rows.target, rows.bias);
        self.evaluate(chain, data, input, rows.jacobian, target);
        let a = chain.point_bias_acceleration(data, self.tip, &Point3::origin(), dq)?;
        let now = self.achieved(dq);
        for r in 0..self.rows() {
            target[r] = accel_gain * (target[r] - now[r]);
            bias[r] = -a[r];
        }
        Ok(())
    }

    /// The tip's achieved twist J q̇ (all 6 components) from the last evaluation.
    pub fn achieved(&self, dq: &[f64]) -> Vector6<f64> {
        let mut out = Vector6::zeros();
        for r in 0..6 {
            out[r] = (0..dq.len()).map(|c| self.jac[(r, c)] * dq[c]).sum();
        }
        out
    }
}
