//! The scenario plan: a pure function of the spec (its vary entries, method, samples, seed),
//! drawn once before any run, so that the table does not depend on the thread count, on resuming,
//! or on who runs it (`tsfmu sweep --plan-only` hands the same plan to the Dask path).

use super::rng::{normal_quantile, SplitMix64};
use super::spec::{Method, Spec, Values};

/// One run: the controller variant (index into the spec's controllers) and one value per
/// `[[vary]]` entry, in the spec's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub id: usize,
    pub variant: usize,
    pub values: Vec<f64>,
}

/// Maps u in (0, 1) to a value of `v`.
fn quantile(v: &Values, u: f64) -> f64 {
    match v {
        Values::Discrete(d) => d[((u * d.len() as f64) as usize).min(d.len() - 1)],
        Values::Uniform { low, high } => low + u * (high - low),
        Values::Normal { mean, std } => mean + std * normal_quantile(u),
        Values::LogUniform { low, high } => (low.ln() + u * (high.ln() - low.ln())).exp(),
    }
}

/// All scenarios, ids 0..n in order (see docs/sweeps.md, "The plan").
pub fn plan(spec: &Spec, variants: usize) -> Vec<Scenario> {
    let mut rng = SplitMix64::new(spec.seed);
    match spec.method {
        Method::Grid => grid(spec, variants, &mut rng),
        Method::Random => (0..spec.samples)
            .map(|id| Scenario {
                id,
                variant: if variants > 1 {
                    rng.below(variants as u64) as usize
                } else {
                    0
                },
                values: spec
                    .vary
                    .iter()
                    .map(|v| match &v.values {
                        Values::Discrete(d) => d[rng.below(d.len() as u64) as usize],
                        c => quantile(c, rng.open01()),
                    })
                    .collect(),
            })
            .collect(),
        Method::Lhs => lhs(spec, variants, &mut rng),
    }
}

/// Every combination of the variants and the discrete entries (the first entry outermost, the
/// last fastest); a distribution entry is drawn once per scenario, in scenario order.
fn grid(spec: &Spec, variants: usize, rng: &mut SplitMix64) -> Vec<Scenario> {
    let mut sizes = vec![variants];
    for v in &spec.vary {
        if let Values::Discrete(d) = &v.values {
            sizes.push(d.len());
        }
    }
    let n: usize = sizes.iter().product();
    let mut out = Vec::with_capacity(n);
    let mut idx = vec![0usize; sizes.len()];
    for id in 0..n {
        let mut k = 1;
        let values = spec
            .vary
            .iter()
            .map(|v| match &v.values {
                Values::Discrete(d) => {
                    k += 1;
                    d[idx[k - 1]]
                }
                c => quantile(c, rng.open01()),
            })
            .collect();
        out.push(Scenario {
            id,
            variant: idx[0],
            values,
        });
        // Odometer, last digit fastest.
        for j in (0..idx.len()).rev() {
            idx[j] += 1;
            if idx[j] < sizes[j] {
                break;
            }
            idx[j] = 0;
        }
    }
    out
}

/// Latin hypercube: per dimension (the variant when there are several, then each entry) a
/// random permutation of the n strata and one jitter per stratum, u = (stratum + jitter) / n.
fn lhs(spec: &Spec, variants: usize, rng: &mut SplitMix64) -> Vec<Scenario> {
    let n = spec.samples;
    let strata = |rng: &mut SplitMix64| -> Vec<f64> {
        let p = rng.permutation(n);
        p.iter()
            .map(|&s| (s as f64 + rng.open01()) / n as f64)
            .collect()
    };
    let variant_u = if variants > 1 {
        Some(strata(rng))
    } else {
        None
    };
    let cols: Vec<Vec<f64>> = spec
        .vary
        .iter()
        .map(|v| {
            let u = strata(rng);
            u.into_iter().map(|u| quantile(&v.values, u)).collect()
        })
        .collect();
    (0..n)
        .map(|id| Scenario {
            id,
            variant: variant_u.as_ref().map_or(0, |u| {
                ((u[id] * variants as f64) as usize).min(variants - 1)
            }),
            values: cols.iter().map(|c| c[id]).collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn spec(text: &str) -> Spec {
        Spec::parse(text, Path::new("t.toml")).unwrap()
    }

    const FMUS: &str = "[fmus]\nplant = \"p.fmu\"\ncontroller = \"c.fmu\"\n";

    #[test]
    fn grid_is_row_major_with_exact_endpoints() {
        let s = spec(&format!(
            "{FMUS}[[vary]]\nfmu = \"plant\"\nname = \"a\"\nrange = [-1.0, 1.0]\npoints = 3\n\
             [[vary]]\nfmu = \"controller\"\nname = \"b\"\nvalues = [4.0, 8.0]\n"
        ));
        let p = plan(&s, 1);
        let v: Vec<Vec<f64>> = p.iter().map(|s| s.values.clone()).collect();
        assert_eq!(
            v,
            [
                [-1.0, 4.0],
                [-1.0, 8.0],
                [0.0, 4.0],
                [0.0, 8.0],
                [1.0, 4.0],
                [1.0, 8.0]
            ]
        );
        assert_eq!(plan(&s, 2).len(), 12);
        assert_eq!(plan(&s, 2)[6].variant, 1);
    }

    #[test]
    fn lhs_puts_one_sample_in_each_stratum_and_depends_on_the_seed() {
        let text = |seed: u64| {
            format!(
                "{FMUS}[sampling]\nmethod = \"lhs\"\nsamples = 20\nseed = {seed}\n\
                 [[vary]]\nfmu = \"plant\"\nname = \"c\"\ndistribution = \"uniform\"\nlow = 0.0\nhigh = 1.0\n"
            )
        };
        let p = plan(&spec(&text(1)), 1);
        let mut cells: Vec<usize> = p.iter().map(|s| (s.values[0] * 20.0) as usize).collect();
        cells.sort_unstable();
        assert_eq!(cells, (0..20).collect::<Vec<_>>());
        assert_eq!(p, plan(&spec(&text(1)), 1));
        assert_ne!(p, plan(&spec(&text(2)), 1));
    }

    #[test]
    fn random_normal_and_log_uniform_stay_in_their_support() {
        let s = spec(&format!(
            "{FMUS}[sampling]\nmethod = \"random\"\nsamples = 500\nseed = 3\n\
             [[vary]]\nfmu = \"plant\"\nname = \"a\"\ndistribution = \"log-uniform\"\nlow = 0.01\nhigh = 100.0\n\
             [[vary]]\nfmu = \"plant\"\nname = \"b\"\ndistribution = \"normal\"\nmean = 2.0\nstd = 0.5\n"
        ));
        let p = plan(&s, 1);
        assert!(p
            .iter()
            .all(|s| s.values[0] >= 0.01 && s.values[0] <= 100.0));
        let mean: f64 = p.iter().map(|s| s.values[1]).sum::<f64>() / 500.0;
        assert!((mean - 2.0).abs() < 0.1, "{mean}");
        // About half of log-uniform(0.01, 100) is below 1.
        let below = p.iter().filter(|s| s.values[0] < 1.0).count();
        assert!((200..300).contains(&below), "{below}");
    }
}
