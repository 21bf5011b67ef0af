//! [`reliability_suite!`]: the reliability tests of one FMU crate in one line.

/// Defines the reliability tests of the FMU crate `$lib` (linked into the test binary), whose
/// built-in model is `$data` (a value with `.description()`, giving its GUID and variable table):
/// the MISUSE.md matrix (at least `$min_cases` cases must run), numerical faults, FMU state round
/// trips and damaged bytes, and parallel instances.
#[macro_export]
macro_rules! reliability_suite {
    ($lib:ident, $data:expr, min_cases = $min_cases:expr) => {
        fn target() -> $crate::Target {
            let d = $data.description().unwrap();
            $crate::Target::new(
                $crate::fmi_api!($lib),
                stringify!($lib),
                d.info.guid,
                &d.variables,
            )
        }

        /// The misuse matrix of tests/reliability/MISUSE.md, in-process.
        #[test]
        fn every_misuse_returns_the_documented_status_and_logs_why() {
            let (ran, skipped) = $crate::misuse::run_all(&target());
            eprintln!(
                "{}: {ran} misuse cases passed; skipped: {skipped:#?}",
                stringify!($lib)
            );
            assert!(ran > $min_cases, "only {ran} cases ran");
        }

        /// Huge inputs: a step is fmi2OK with finite outputs, or fmi2Discard with a message and
        /// fmi2LastSuccessfulTime where it stopped; never NaN outputs with fmi2OK.
        #[test]
        fn huge_inputs_are_stepped_or_discarded_never_nan() {
            let tally = $crate::checks::huge_inputs(&target());
            eprintln!("{} huge inputs: {tally:?}", stringify!($lib));
            assert!(tally.discard > 0 && tally.ok > 0, "{tally:?}");
        }

        #[test]
        fn extreme_tunable_parameters_never_give_nan_as_ok() {
            let tally = $crate::checks::extreme_parameters(&target());
            eprintln!("{} extreme parameters: {tally:?}", stringify!($lib));
        }

        #[test]
        fn random_input_sequences_never_give_nan_as_ok() {
            let (steps, discards) = $crate::checks::random_inputs(&target(), 0x7a11_5eed, 3000);
            eprintln!(
                "{} random inputs: {steps} steps, {discards} discarded and restored",
                stringify!($lib)
            );
            assert!(discards > 0, "no input was large enough to fail a step");
        }

        /// Get/set and serialize/deserialize round trips continue bit for bit.
        #[test]
        fn state_round_trips_continue_bit_for_bit() {
            let n = $crate::checks::state_round_trips(&target());
            eprintln!("{}: {n} state round trips bit-identical", stringify!($lib));
        }

        /// Truncated, bit-flipped and edited bytes give fmi2Error (or a usable state).
        #[test]
        fn damaged_state_bytes_are_rejected_without_effect() {
            let (rejected, accepted) = $crate::checks::damaged_state_bytes(&target(), 3000);
            eprintln!(
                "{}: damaged state bytes: {rejected} rejected, {accepted} edits accepted",
                stringify!($lib)
            );
            assert!(rejected > 1000);
        }

        /// 64 instances in parallel threads, one after the other and round-robin in one thread:
        /// bit-identical results (no state shared between instances).
        #[test]
        fn sixty_four_parallel_instances_equal_sequential_bit_for_bit() {
            let n = $crate::checks::parallel_equals_sequential(&target(), 64, 200);
            eprintln!(
                "{}: 64 instances x 200 steps, {n} values bit-identical",
                stringify!($lib)
            );
        }
    };
}
