//! The design's region-of-attraction estimate drawn on the success map.

use serde_json::Value;

/// The ellipse `{x0 : V(x0, e = x0) <= level}` for x_hat(0) = 0 (e_v = T x0):
/// `x0' (H^-1 + T' blkdiag(P11, P21) T) x0 <= level` (docs/certificate.md, section 5 (b)),
/// for two-state models; None when the certificate lacks a field or is not positive definite.
pub fn roa_ellipse(cert: &Value) -> Option<Vec<(f64, f64)>> {
    let mat = |v: &Value| -> Option<Vec<Vec<f64>>> {
        v.as_array()?
            .iter()
            .map(|r| r.as_array()?.iter().map(Value::as_f64).collect())
            .collect()
    };
    let level = cert.pointer("/validity/level")?.as_f64()?;
    let h = mat(cert.pointer("/controller/H")?)?;
    let t = mat(cert.get("T")?)?;
    let p11 = mat(cert.pointer("/observer/P11")?).unwrap_or_default();
    let p21 = mat(cert.pointer("/observer/P21")?)?;
    if h.len() != 2 || t.len() != 2 || level.is_nan() || level <= 0.0 {
        return None;
    }
    let n1 = p11.len();
    let pv = |i: usize, j: usize| -> f64 {
        if i < n1 && j < n1 {
            p11[i][j]
        } else if i >= n1 && j >= n1 {
            p21[i - n1][j - n1]
        } else {
            0.0
        }
    };
    let det = h[0][0] * h[1][1] - h[0][1] * h[1][0];
    if det.is_nan() || det <= 0.0 {
        return None;
    }
    let hinv = [
        [h[1][1] / det, -h[0][1] / det],
        [-h[1][0] / det, h[0][0] / det],
    ];
    let mut m = hinv;
    for (a, row) in m.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            for i in 0..2 {
                for j in 0..2 {
                    *v += t[i][a] * pv(i, j) * t[j][b];
                }
            }
        }
    }
    // x = sqrt(level) L^-T w, M = L L' (Cholesky), |w| = 1.
    let l11 = m[0][0].sqrt();
    let l21 = 0.5 * (m[0][1] + m[1][0]) / l11;
    let l22 = (m[1][1] - l21 * l21).sqrt();
    if !(l11 > 0.0 && l22 > 0.0) {
        return None;
    }
    let r = level.sqrt();
    Some(
        (0..=360)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 180.0;
                let x2 = r * a.sin() / l22;
                let x1 = (r * a.cos() - l21 * x2) / l11;
                (x1, x2)
            })
            .collect(),
    )
}
