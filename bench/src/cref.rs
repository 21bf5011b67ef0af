//! Safe wrapper over the C reference step (bench/c/ref_step.c).

use ts_model::design_file::ControllerGains;
use ts_model::runtime::Injection;
use ts_model::TsModel;

const MAX_NX: usize = 8;
const MAX_NU: usize = 4;
const MAX_S: usize = 2;

/// Mirrors `ref_oc` of bench/c/ref_step.h.
#[repr(C)]
#[derive(Clone)]
pub struct RefOc {
    nx: i32,
    nu: i32,
    s: i32,
    a: [f64; MAX_S * MAX_NX * MAX_NX],
    b: [f64; MAX_S * MAX_NX * MAX_NU],
    c: [f64; MAX_NX],
    g1: [f64; MAX_NX],
    g2: [f64; MAX_NX],
    k: [f64; MAX_S * MAX_NU * MAX_NX],
    m: f64,
    dt: f64,
    eps: f64,
    injection: i32,
}

extern "C" {
    fn ref_comm_step(
        oc: *const RefOc,
        x_hat: *mut f64,
        y: *const f64,
        h: f64,
        u_out: *mut f64,
        e_out: *mut f64,
    );
    fn ref_control(oc: *const RefOc, y: *const f64, x_hat: *const f64, u: *mut f64);
}

impl RefOc {
    /// The reference for the paper's model (memberships (61) are hard-coded in C), with
    /// `gains` and the runtime's options. n_y must be 1 and P21 > 0 (then alpha ||P21|| P21^-1
    /// = alpha).
    pub fn new(
        model: &TsModel,
        gains: &ControllerGains,
        injection: Injection,
        dt: f64,
        eps: f64,
    ) -> Result<RefOc, String> {
        let (nx, nu, ny, s) = (model.nx(), model.nu(), model.ny(), model.s());
        if ny != 1 || nx > MAX_NX || nu > MAX_NU || s > MAX_S {
            return Err(format!(
                "the C reference handles n_y = 1, n_x <= {MAX_NX}, n_u <= {MAX_NU}, s <= {MAX_S}; \
                 model {} has n_y = {ny}, n_x = {nx}, n_u = {nu}, s = {s}",
                model.name
            ));
        }
        let p21 = gains.p21[0][0];
        if p21 <= 0.0 {
            return Err(format!("P21 = {p21} must be > 0"));
        }
        let mut oc = RefOc {
            nx: nx as i32,
            nu: nu as i32,
            s: s as i32,
            a: [0.0; MAX_S * MAX_NX * MAX_NX],
            b: [0.0; MAX_S * MAX_NX * MAX_NU],
            c: [0.0; MAX_NX],
            g1: [0.0; MAX_NX],
            g2: [0.0; MAX_NX],
            k: [0.0; MAX_S * MAX_NU * MAX_NX],
            m: gains.alpha,
            dt,
            eps,
            injection: injection.code(),
        };
        for (i, r) in model.rules.iter().enumerate() {
            for row in 0..nx {
                for col in 0..nx {
                    oc.a[(i * nx + row) * nx + col] = r.a[(row, col)];
                }
                for col in 0..nu {
                    oc.b[(i * nx + row) * nu + col] = r.b[(row, col)];
                }
            }
        }
        for j in 0..nx {
            oc.c[j] = model.c[(0, j)];
            oc.g1[j] = gains.g1[j][0];
            oc.g2[j] = gains.g2[j][0];
        }
        for (i, ki) in gains.k.iter().enumerate() {
            for (l, row) in ki.iter().enumerate() {
                for (j, v) in row.iter().enumerate() {
                    oc.k[(i * nu + l) * nx + j] = *v;
                }
            }
        }
        Ok(oc)
    }

    /// One communication step: u_out = -K_z(y) x_hat (34), e_out = y - C x_hat, then the
    /// observer (31) over h with y, u_out held.
    pub fn comm_step(
        &self,
        x_hat: &mut [f64],
        y: &[f64],
        h: f64,
        u_out: &mut [f64],
        e_out: &mut [f64],
    ) {
        assert!(x_hat.len() == self.nx as usize && y.len() == 1 && e_out.len() == 1);
        assert!(u_out.len() == self.nu as usize);
        // SAFETY: lengths checked above; the C code reads/writes exactly nx, 1 and nu values.
        unsafe {
            ref_comm_step(
                self,
                x_hat.as_mut_ptr(),
                y.as_ptr(),
                h,
                u_out.as_mut_ptr(),
                e_out.as_mut_ptr(),
            )
        }
    }

    /// u = -K_z(y) x_hat (34).
    pub fn control(&self, y: &[f64], x_hat: &[f64], u: &mut [f64]) {
        assert!(x_hat.len() == self.nx as usize && y.len() == 1 && u.len() == self.nu as usize);
        // SAFETY: lengths checked above.
        unsafe { ref_control(self, y.as_ptr(), x_hat.as_ptr(), u.as_mut_ptr()) }
    }
}
