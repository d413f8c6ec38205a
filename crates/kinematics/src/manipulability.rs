//! Yoshikawa's manipulability `w = sqrt(det(J J^T))` and the gradient of `ln w`.
//!
//! The gradient uses the Jacobian's own derivative (no finite differences): with `z_i` the
//! joint axes and `Jv_i` the linear columns, `dJ_i/dq_k = [z_k x Jv_i; z_k x z_i]` for `k < i`
//! and `[z_i x Jv_k; 0]` for `k >= i`; then `d ln w / dq_k = sum_i J_i . ((J J^T)^-1 dJ_i/dq_k)`.

use lissom_math::Real;
use nalgebra::{Matrix6, Vector3, Vector6};

use crate::jacobian::Jacobian;

/// `J J^T` (6 x 6), summed column by column (no allocation).
pub fn jjt(jacobian: &Jacobian) -> Matrix6<Real> {
    let mut a = Matrix6::zeros();
    for column in jacobian.column_iter() {
        let c: Vector6<Real> = column.fixed_rows::<6>(0).into_owned();
        a += c * c.transpose();
    }
    a
}

/// `sqrt(det(J J^T))`, zero at a singularity (and always for fewer than 6 joints).
pub fn manipulability(jacobian: &Jacobian) -> Real {
    jjt(jacobian).determinant().max(0.0).sqrt()
}

/// Gradient of `ln w` with respect to `q`, written to `gradient` (length = columns). Returns
/// `false` (and writes zeros) when `J J^T` is singular.
pub fn log_manipulability_gradient(jacobian: &Jacobian, gradient: &mut [Real]) -> bool {
    gradient.iter_mut().for_each(|g| *g = 0.0);
    let Some(cholesky) = jjt(jacobian).cholesky() else {
        return false;
    };
    let n = jacobian.ncols().min(gradient.len());
    let linear = |i: usize| -> Vector3<Real> { jacobian.fixed_view::<3, 1>(0, i).into_owned() };
    let axis = |i: usize| -> Vector3<Real> { jacobian.fixed_view::<3, 1>(3, i).into_owned() };
    for i in 0..n {
        let column: Vector6<Real> = jacobian.fixed_view::<6, 1>(0, i).into_owned();
        let a_column = cholesky.solve(&column);
        let (zi, jvi) = (axis(i), linear(i));
        for (k, g) in gradient.iter_mut().enumerate().take(n) {
            let (dv, dw) = if k < i {
                let zk = axis(k);
                (zk.cross(&jvi), zk.cross(&zi))
            } else {
                (zi.cross(&linear(k)), Vector3::zeros())
            };
            *g += a_column.fixed_rows::<3>(0).dot(&dv) + a_column.fixed_rows::<3>(3).dot(&dw);
        }
    }
    true
}
