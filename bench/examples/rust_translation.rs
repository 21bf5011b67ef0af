//! Experiment: a line-by-line Rust translation of bench/c/ref_step.c (implicit, n_y = 1),
//! to see what plain Rust reaches against the same C.
#![allow(clippy::needless_range_loop)]
use ts_model::runtime::Injection;
use tsfmu_bench::replay::{self, Fig1};
use tsfmu_bench::timing::adaptive_secs;

struct T {
    nx: usize,
    nu: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    g1: Vec<f64>,
    g2: Vec<f64>,
    k: Vec<f64>,
    m: f64,
    dt: f64,
    az: Vec<f64>,
    bz: Vec<f64>,
    bu: Vec<f64>,
    xd: Vec<f64>,
    w: Vec<f64>,
}

impl T {
    fn comm_step(&mut self, x: &mut [f64], y: f64, h: f64, u: &mut [f64]) {
        let (nx, nu) = (self.nx, self.nu);
        let h1 = (y.sin() + 1.0) / 2.0;
        let hm = [h1, 1.0 - h1];
        self.az.fill(0.0);
        self.bz.fill(0.0);
        for i in 0..2 {
            for j in 0..nx * nx {
                self.az[j] += hm[i] * self.a[i * nx * nx + j];
            }
            for j in 0..nx * nu {
                self.bz[j] += hm[i] * self.b[i * nx * nu + j];
            }
        }
        for l in 0..nu {
            u[l] = 0.0;
        }
        for i in 0..2 {
            for l in 0..nu {
                let mut kx = 0.0;
                for j in 0..nx {
                    kx += self.k[(i * nu + l) * nx + j] * x[j];
                }
                u[l] -= hm[i] * kx;
            }
        }
        for i in 0..nx {
            let mut acc = 0.0;
            for l in 0..nu {
                acc += self.bz[i * nu + l] * u[l];
            }
            self.bu[i] = acc;
        }
        let n = ((h / self.dt - 1e-9).ceil() as usize).max(1);
        let dt = h / n as f64;
        let (az, bu, c, g1, g2, xd, w) = (
            &self.az[..nx * nx],
            &self.bu[..nx],
            &self.c[..nx],
            &self.g1[..nx],
            &self.g2[..nx],
            &mut self.xd[..nx],
            &mut self.w[..nx],
        );
        let x = &mut x[..nx];
        for _ in 0..n {
            let mut cx = 0.0;
            for j in 0..nx {
                cx += c[j] * x[j];
            }
            let e = y - cx;
            for i in 0..nx {
                let mut acc = bu[i] + g1[i] * e;
                for j in 0..nx {
                    acc += az[i * nx + j] * x[j];
                }
                xd[i] = acc;
            }
            let mut cw = 0.0;
            for i in 0..nx {
                w[i] = x[i] + dt * xd[i];
                cw += c[i] * w[i];
            }
            let r = y - cw;
            let dm = dt * self.m;
            let en = if r.abs() <= dm {
                0.0
            } else {
                r - dm.copysign(r)
            };
            for i in 0..nx {
                x[i] = w[i] + g2[i] * (r - en);
            }
        }
    }
}

fn main() {
    let fig = Fig1::record();
    let m = &fig.model;
    let g = &fig.gains;
    let nx = m.nx();
    let mut t = T {
        nx,
        nu: 1,
        a: m.rules
            .iter()
            .flat_map(|r| (0..nx).flat_map(move |i| (0..nx).map(move |j| r.a[(i, j)])))
            .collect(),
        b: m.rules
            .iter()
            .flat_map(|r| (0..nx).map(move |i| r.b[(i, 0)]))
            .collect(),
        c: (0..nx).map(|j| m.c[(0, j)]).collect(),
        g1: g.g1.iter().map(|r| r[0]).collect(),
        g2: g.g2.iter().map(|r| r[0]).collect(),
        k: g.k.iter().flat_map(|k| k[0].clone()).collect(),
        m: g.alpha,
        dt: 1e-4,
        az: vec![0.0; nx * nx],
        bz: vec![0.0; nx],
        bu: vec![0.0; nx],
        xd: vec![0.0; nx],
        w: vec![0.0; nx],
    };
    let n = fig.steps() as f64;
    for dt in [1e-3, 1e-4, 1e-5] {
        t.dt = dt;
        let rc = fig.c_ref(Injection::Implicit, dt, 1e-3);
        let mut oc = fig.runtime(Injection::Implicit, dt, 1e-3);
        let c = adaptive_secs(0.05, 0.3, || replay::c_ref(&fig, &rc, |_, _, _| {})) / n * 1e9;
        let tr = adaptive_secs(0.05, 0.3, || {
            let mut x = vec![0.0; nx];
            let mut u = [0.0];
            let mut acc = 0.0;
            for k in 0..fig.steps() {
                t.comm_step(&mut x, fig.y(k)[0], fig.h, &mut u);
                acc += u[0];
            }
            acc
        }) / n
            * 1e9;
        let r = adaptive_secs(0.05, 0.3, || replay::runtime(&fig, &mut oc, |_, _, _| {})) / n * 1e9;
        print!("dt {dt:e}: ");
        println!(
            "C {c:.0} ns, Rust translation {tr:.0} ns ({:.2}), runtime {r:.0} ns ({:.2})",
            tr / c,
            r / c
        );
    }
}
