//! The value arrays the layer owns (one per base type, in table order) and the vr -> slot maps.

use model_description::{BaseType, Kind, ScalarVariable, Start};

/// vr -> slot for one base type: a dense table for small value references, else a sorted list.
#[derive(Clone, Debug)]
enum Slots {
    Dense(Vec<u32>),
    Sparse(Vec<(u32, u32)>),
}

const NONE: u32 = u32::MAX;
const DENSE_LIMIT: u32 = 1 << 16;

impl Slots {
    fn new(vrs: &[u32]) -> Slots {
        match vrs.iter().max() {
            Some(&max) if max >= DENSE_LIMIT => {
                let mut s: Vec<(u32, u32)> = vrs
                    .iter()
                    .enumerate()
                    .map(|(i, &vr)| (vr, i as u32))
                    .collect();
                s.sort_unstable();
                Slots::Sparse(s)
            }
            max => {
                let mut d = vec![NONE; max.map_or(0, |m| *m as usize + 1)];
                for (i, &vr) in vrs.iter().enumerate() {
                    d[vr as usize] = i as u32;
                }
                Slots::Dense(d)
            }
        }
    }

    #[inline]
    fn get(&self, vr: u32) -> Option<usize> {
        match self {
            Slots::Dense(d) => d
                .get(vr as usize)
                .filter(|&&s| s != NONE)
                .map(|&s| s as usize),
            Slots::Sparse(s) => s
                .binary_search_by_key(&vr, |p| p.0)
                .ok()
                .map(|i| s[i].1 as usize),
        }
    }
}

/// All variable values of an instance. Models read and write them by value reference; an
/// unknown value reference is a bug in the model and panics (the layer turns a panic into
/// fmi2Fatal).
#[derive(Clone, Debug)]
pub struct Values {
    real: Vec<f64>,
    integer: Vec<i32>,
    boolean: Vec<bool>,
    real_slots: Slots,
    integer_slots: Slots,
    boolean_slots: Slots,
    /// `real_run[s]`: how many Reals from slot s on have consecutive value references in
    /// consecutive slots (precomputed, so a block access validates in O(1)).
    real_run: Vec<u32>,
}

/// The getter and setter of one variable type by value reference (the model's own variables: a
/// missing one is a model bug, [`Values::no_slot`]).
macro_rules! typed_accessors {
    ($($get:ident, $set:ident, $slot:ident: $t:ty, $name:literal;)*) => {$(
        #[doc = concat!("The ", $name, " with value reference `vr`.")]
        #[inline]
        pub fn $get(&self, vr: u32) -> $t {
            self.$get[Self::slot(self.$slot(vr), $name, vr)]
        }
        #[doc = concat!("Sets the ", $name, " with value reference `vr`.")]
        #[inline]
        pub fn $set(&mut self, vr: u32, x: $t) {
            let s = Self::slot(self.$slot(vr), $name, vr);
            self.$get[s] = x;
        }
    )*};
}

impl Values {
    /// Arrays for `vars` holding their start values (0 / false where there is none).
    pub fn from_table(vars: &[ScalarVariable]) -> Values {
        let vrs = |t: BaseType| -> Vec<u32> {
            vars.iter()
                .filter(|v| v.base_type() == t)
                .map(|v| v.value_reference)
                .collect()
        };
        let real_vrs = vrs(BaseType::Real);
        let mut real_run = vec![1u32; real_vrs.len()];
        for s in (0..real_vrs.len().saturating_sub(1)).rev() {
            if real_vrs[s].checked_add(1) == Some(real_vrs[s + 1]) {
                real_run[s] = real_run[s + 1] + 1;
            }
        }
        let mut values = Values {
            real: Vec::new(),
            integer: Vec::new(),
            boolean: Vec::new(),
            real_run,
            real_slots: Slots::new(&real_vrs),
            integer_slots: Slots::new(&vrs(BaseType::Integer)),
            boolean_slots: Slots::new(&vrs(BaseType::Boolean)),
        };
        for v in vars {
            match (&v.kind, v.start_value()) {
                (Kind::Real(_), s) => {
                    values
                        .real
                        .push(if let Some(Start::Real(x)) = s { x } else { 0.0 })
                }
                (Kind::Integer(_), s) => values.integer.push(if let Some(Start::Integer(x)) = s {
                    x
                } else {
                    0
                }),
                (Kind::Boolean { .. }, s) => {
                    values.boolean.push(matches!(s, Some(Start::Boolean(true))))
                }
            }
        }
        values
    }

    #[inline]
    pub fn real_slot(&self, vr: u32) -> Option<usize> {
        self.real_slots.get(vr)
    }
    #[inline]
    pub fn integer_slot(&self, vr: u32) -> Option<usize> {
        self.integer_slots.get(vr)
    }
    #[inline]
    pub fn boolean_slot(&self, vr: u32) -> Option<usize> {
        self.boolean_slots.get(vr)
    }

    #[inline]
    fn slot(slot: Option<usize>, t: &str, vr: u32) -> usize {
        slot.unwrap_or_else(|| Self::no_slot(t, vr))
    }

    #[cold]
    #[inline(never)]
    fn no_slot(t: &str, vr: u32) -> ! {
        panic!("model bug: no {t} variable has value reference {vr}")
    }

    typed_accessors! {
        real, set_real, real_slot: f64, "Real";
        integer, set_integer, integer_slot: i32, "Integer";
        boolean, set_boolean, boolean_slot: bool, "Boolean";
    }

    /// Slot range of the Reals with value references `first_vr .. first_vr + n`, which must be
    /// consecutive in the table (as a vector or a row-major matrix declared in one loop is).
    #[inline]
    fn real_block(&self, first_vr: u32, n: usize) -> std::ops::Range<usize> {
        let s = Self::slot(self.real_slot(first_vr), "Real", first_vr);
        if n > 1 && (self.real_run[s] as usize) < n {
            Self::not_a_block(first_vr, n, first_vr + self.real_run[s]);
        }
        s..s + n
    }

    #[cold]
    #[inline(never)]
    fn not_a_block(first_vr: u32, n: usize, at: u32) -> ! {
        panic!("model bug: Real value references {first_vr}..{} are not consecutive table entries (at {at})", first_vr + n as u32);
    }

    /// The `n` Reals with value references `first_vr, first_vr + 1, ...` as a slice.
    #[inline]
    pub fn reals(&self, first_vr: u32, n: usize) -> &[f64] {
        let r = self.real_block(first_vr, n);
        &self.real[r]
    }
    #[inline]
    pub fn reals_mut(&mut self, first_vr: u32, n: usize) -> &mut [f64] {
        let r = self.real_block(first_vr, n);
        &mut self.real[r]
    }

    /// Copies the `out.len()` Reals with value references `first_vr, first_vr + 1, ...` into
    /// `out`: [`Values::reals`] without a call to memcpy for a model's few elements.
    #[inline]
    pub fn read_reals(&self, first_vr: u32, out: &mut [f64]) {
        copy_few(out, self.reals(first_vr, out.len()));
    }

    /// Writes `src` to the Reals with value references `first_vr, first_vr + 1, ...`.
    #[inline]
    pub fn write_reals(&mut self, first_vr: u32, src: &[f64]) {
        copy_few(self.reals_mut(first_vr, src.len()), src);
    }

    /// All Reals in table order (the order of Real variables in the table).
    #[inline]
    pub fn real_values(&self) -> &[f64] {
        &self.real
    }
    #[inline]
    pub fn integer_values(&self) -> &[i32] {
        &self.integer
    }
    #[inline]
    pub fn boolean_values(&self) -> &[bool] {
        &self.boolean
    }

    #[inline]
    pub(crate) fn arrays_mut(&mut self) -> (&mut Vec<f64>, &mut Vec<i32>, &mut Vec<bool>) {
        (&mut self.real, &mut self.integer, &mut self.boolean)
    }

    /// Copies the values (not the maps) of `other`, a Values of the same table.
    pub(crate) fn copy_from(&mut self, other: &Values) {
        self.real.copy_from_slice(&other.real);
        self.integer.copy_from_slice(&other.integer);
        self.boolean.copy_from_slice(&other.boolean);
    }
}

/// `dst.copy_from_slice(src)`, element by element up to 4 (a call to memcpy costs more than
/// copying the 1-4 numbers of a model's y, u or x; the master copies them on every step).
#[inline]
fn copy_few(dst: &mut [f64], src: &[f64]) {
    match (dst, src) {
        ([d], [s]) => *d = *s,
        ([d0, d1], [s0, s1]) => (*d0, *d1) = (*s0, *s1),
        ([d0, d1, d2], [s0, s1, s2]) => (*d0, *d1, *d2) = (*s0, *s1, *s2),
        ([d0, d1, d2, d3], [s0, s1, s2, s3]) => (*d0, *d1, *d2, *d3) = (*s0, *s1, *s2, *s3),
        (d, s) => d.copy_from_slice(s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Vec<ScalarVariable> {
        vec![
            ScalarVariable::real("a", 7).parameter().start(1.5),
            ScalarVariable::integer("n", 7).parameter().start(3),
            ScalarVariable::real("x[1]", 100_000)
                .initial(model_description::Initial::Exact)
                .start(2.0),
            ScalarVariable::real("x[2]", 100_001)
                .initial(model_description::Initial::Exact)
                .start(3.0),
            ScalarVariable::boolean("b", 0).parameter().start(true),
            ScalarVariable::real("y", 1).output(),
        ]
    }

    #[test]
    fn start_values_by_value_reference_per_type() {
        let v = Values::from_table(&table());
        assert_eq!(v.real(7), 1.5);
        assert_eq!(v.integer(7), 3);
        assert!(v.boolean(0));
        assert_eq!(v.real(1), 0.0);
        assert_eq!(v.reals(100_000, 2), [2.0, 3.0]);
        assert_eq!(v.real_values(), [1.5, 2.0, 3.0, 0.0]);
        assert_eq!(v.real_slot(8), None);
    }

    #[test]
    fn dense_and_sparse_maps_agree() {
        let vrs = [5, 0, 9, 3];
        let (d, s) = (Slots::new(&vrs), Slots::new(&[5, 0, 9, 3, DENSE_LIMIT + 1]));
        assert!(matches!(d, Slots::Dense(_)) && matches!(s, Slots::Sparse(_)));
        for vr in 0..12 {
            assert_eq!(d.get(vr), s.get(vr), "vr {vr}");
        }
        assert_eq!(s.get(DENSE_LIMIT + 1), Some(4));
    }

    #[test]
    fn read_and_write_blocks_of_every_length() {
        let vars: Vec<ScalarVariable> = (0..6)
            .map(|i| {
                ScalarVariable::real(format!("x[{}]", i + 1), 10 + i)
                    .parameter()
                    .start(i as f64)
            })
            .collect();
        let mut v = Values::from_table(&vars);
        for n in 1..=6 {
            let mut out = vec![-1.0; n];
            v.read_reals(10, &mut out);
            assert_eq!(out, (0..n).map(|i| i as f64).collect::<Vec<_>>());
            let src: Vec<f64> = (0..n).map(|i| 100.0 * n as f64 + i as f64).collect();
            v.write_reals(10, &src);
            assert_eq!(v.reals(10, n), src);
            v.write_reals(10, &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0][..n]);
        }
    }

    #[test]
    #[should_panic(expected = "not consecutive")]
    fn non_consecutive_block_panics() {
        let v = Values::from_table(&table());
        let _ = v.reals(7, 2);
    }
}
