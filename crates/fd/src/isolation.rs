//! Fault isolation by the fault-signature Table II: a pure function of the binary detection
//! vector [r_τ, r_q].
//!
//! | fault | r_τ | r_q |
//! |---|---|---|
//! | none | 0 | 0 |
//! | actuator i | e_i | p (any) |
//! | sensor i | p (any) | e_i |
//!
//! A pattern that fits exactly one row isolates that fault. A pattern that fits no row, or two
//! rows at once (r_τ = e_i and r_q = e_k: "actuator i" and "sensor k" both fit), is
//! [`Isolation::Unknown`]. With the actuator-faults-only hypothesis (Section VII: multiple
//! simultaneous actuator faults can then be isolated) the r_q are ignored and two or more r_τ set
//! are [`Isolation::SeveralActuators`].

#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};

/// The result of isolation. Joint indices are 0-based (joint j is the paper's joint j + 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Isolation {
    /// No fault: all residuals zero. Code 0.
    None,
    /// Actuator j (0-based). Code j + 1.
    Actuator(usize),
    /// Sensor j (0-based). Code N + j + 1.
    Sensor(usize),
    /// Several actuators at once (only under actuator_faults_only); bit j = actuator j.
    /// Code 2N + 1.
    SeveralActuators(u64),
    /// The pattern fits no single row of Table II. Code −1.
    Unknown,
}

impl Isolation {
    /// The integer fault code for N joints: 0 none, j + 1 actuator j, N + j + 1 sensor j,
    /// 2N + 1 several actuators, −1 unknown (all with 0-based j, i.e. the paper's i = j + 1).
    pub fn code(&self, n: usize) -> i32 {
        match *self {
            Isolation::None => 0,
            Isolation::Actuator(j) => (j + 1) as i32,
            Isolation::Sensor(j) => (n + j + 1) as i32,
            Isolation::SeveralActuators(_) => (2 * n + 1) as i32,
            Isolation::Unknown => -1,
        }
    }
}

/// What a row of Table II asks of one entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Entry {
    Zero,
    One,
    /// "p": don't care.
    Any,
}

impl Entry {
    fn admits(self, r: bool) -> bool {
        match self {
            Entry::Zero => !r,
            Entry::One => r,
            Entry::Any => true,
        }
    }
}

/// A column of Table II.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Column {
    /// r_τ,k.
    Tau(usize),
    /// r_q,k.
    Q(usize),
}

/// Table II: the entry the row of `fault` has in `column`.
fn table_ii(fault: Isolation, column: Column) -> Entry {
    let unit = |j: usize, k: usize| if j == k { Entry::One } else { Entry::Zero };
    match (fault, column) {
        (Isolation::None, _) => Entry::Zero,
        (Isolation::Actuator(j), Column::Tau(k)) => unit(j, k),
        (Isolation::Actuator(_), Column::Q(_)) => Entry::Any,
        (Isolation::Sensor(_), Column::Tau(_)) => Entry::Any,
        (Isolation::Sensor(j), Column::Q(k)) => unit(j, k),
        // Not rows of Table II.
        (Isolation::SeveralActuators(_) | Isolation::Unknown, _) => Entry::Zero,
    }
}

/// The rows of Table II for N joints: none, actuator 0..N, sensor 0..N.
fn table_ii_rows<const N: usize>() -> impl Iterator<Item = Isolation> {
    std::iter::once(Isolation::None)
        .chain((0..N).map(Isolation::Actuator))
        .chain((0..N).map(Isolation::Sensor))
}

/// The rows of Table II that [r_τ, r_q] fits: at most two, since an actuator row needs
/// r_τ = e_i and a sensor row r_q = e_k (r_τ = e_i, r_q = e_k fits both "actuator i" and
/// "sensor k"), and the all-zero pattern fits "none" only. With the actuator-faults-only
/// hypothesis the r_q are ignored and the one row is the r_τ mask: none, actuator i, or
/// several actuators. N ≤ 64.
///
/// [`isolate`] is the unique fitting row; the diagnoser's latch also follows each fitting row
/// over time ([`Diagnoser`](super::diagnoser::Diagnoser)).
pub fn fitting_rows<const N: usize>(
    r_tau: &[bool; N],
    r_q: &[bool; N],
    actuator_faults_only: bool,
) -> [Option<Isolation>; 2] {
    if actuator_faults_only {
        let mask = mask_of(r_tau);
        let row = match mask.count_ones() {
            0 => Isolation::None,
            1 => Isolation::Actuator(mask.trailing_zeros() as usize),
            _ => Isolation::SeveralActuators(mask),
        };
        return [Some(row), None];
    }
    let fits = |row: Isolation| {
        (0..N).all(|k| {
            table_ii(row, Column::Tau(k)).admits(r_tau[k])
                && table_ii(row, Column::Q(k)).admits(r_q[k])
        })
    };
    let mut fitting = table_ii_rows::<N>().filter(|&row| fits(row));
    [fitting.next(), fitting.next()]
}

/// Isolate from [r_τ, r_q] by Table II (see the module docs): the row the pattern fits if it
/// fits exactly one, otherwise [`Isolation::Unknown`]. N ≤ 64.
pub fn isolate<const N: usize>(
    r_tau: &[bool; N],
    r_q: &[bool; N],
    actuator_faults_only: bool,
) -> Isolation {
    match fitting_rows(r_tau, r_q, actuator_faults_only) {
        [Some(row), None] => row,
        // No row, or two rows the pattern cannot tell apart.
        _ => Isolation::Unknown,
    }
}

/// Bit mask of a Boolean vector, bit k = entry k.
fn mask_of<const N: usize>(r: &[bool; N]) -> u64 {
    r.iter()
        .enumerate()
        .fold(0, |m, (k, &b)| if b { m | (1 << k) } else { m })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_models::{N, bits};

    fn unit(j: usize) -> u8 {
        1 << j
    }

    fn is_unit(m: u8) -> bool {
        m.count_ones() == 1
    }

    #[test]
    fn codes() {
        assert_eq!(Isolation::None.code(3), 0);
        assert_eq!(Isolation::Actuator(1).code(3), 2);
        assert_eq!(Isolation::Sensor(0).code(3), 4);
        assert_eq!(Isolation::Sensor(2).code(3), 6);
        assert_eq!(Isolation::SeveralActuators(0b101).code(3), 7);
        assert_eq!(Isolation::Unknown.code(3), -1);
    }

    #[test]
    fn every_row_of_table_ii() {
        // (r_τ mask, r_q mask, expected) for every row, with the p entries over all 2^3 values.
        let mut cases: Vec<(u8, u8, Isolation)> = vec![(0, 0, Isolation::None)];
        for j in 0..N {
            for p in 0..8u8 {
                // Actuator j: r_τ = e_j, r_q = p. If p is itself a unit vector, "sensor k"
                // fits as well (r_τ = e_j is a valid p for it): two rows, unknown.
                let exp = if is_unit(p) {
                    Isolation::Unknown
                } else {
                    Isolation::Actuator(j)
                };
                cases.push((unit(j), p, exp));
                // Sensor j: r_q = e_j, r_τ = p; symmetric.
                let exp = if is_unit(p) {
                    Isolation::Unknown
                } else {
                    Isolation::Sensor(j)
                };
                cases.push((p, unit(j), exp));
            }
        }
        assert_eq!(cases.len(), 1 + 2 * N * 8);
        for (t, q, exp) in cases {
            assert_eq!(
                isolate(&bits(t), &bits(q), false),
                exp,
                "r_τ {t:03b} r_q {q:03b}"
            );
        }
    }

    #[test]
    fn patterns_that_fit_no_row() {
        // Two or more in both r_τ and r_q, or several r_τ with no r_q, or several r_q.
        for (t, q) in [
            (0b011, 0),
            (0b111, 0),
            (0, 0b011),
            (0, 0b110),
            (0b101, 0b011),
            (0b110, 0b111),
        ] {
            assert_eq!(
                isolate(&bits(t), &bits(q), false),
                Isolation::Unknown,
                "{t:03b} {q:03b}"
            );
        }
    }

    #[test]
    fn patterns_that_fit_two_rows() {
        assert_eq!(
            isolate(&bits(0b001), &bits(0b010), false),
            Isolation::Unknown
        );
        assert_eq!(
            isolate(&bits(0b100), &bits(0b100), false),
            Isolation::Unknown
        );
    }

    #[test]
    fn several_actuators() {
        // Without the hypothesis: no row fits (unknown). With it: the mask, r_q ignored.
        for q in 0..8u8 {
            assert_eq!(
                isolate(&bits(0b101), &bits(q), true),
                Isolation::SeveralActuators(0b101)
            );
            assert_eq!(
                isolate(&bits(0b111), &bits(q), true),
                Isolation::SeveralActuators(0b111)
            );
            assert_eq!(
                isolate(&bits(0b010), &bits(q), true),
                Isolation::Actuator(1)
            );
            assert_eq!(isolate(&bits(0), &bits(q), true), Isolation::None);
        }
        assert_eq!(isolate(&bits(0b101), &bits(0), false), Isolation::Unknown);
    }

    #[test]
    fn fitting_rows_lists_both_rows_of_an_ambiguous_pattern() {
        assert_eq!(
            fitting_rows(&bits(0b100), &bits(0b100), false),
            [Some(Isolation::Actuator(2)), Some(Isolation::Sensor(2))]
        );
        assert_eq!(
            fitting_rows(&bits(0b001), &bits(0b011), false),
            [Some(Isolation::Actuator(0)), None]
        );
        assert_eq!(
            fitting_rows(&bits(0), &bits(0), false),
            [Some(Isolation::None), None]
        );
        assert_eq!(fitting_rows(&bits(0b011), &bits(0), false), [None, None]);
        assert_eq!(
            fitting_rows(&bits(0b101), &bits(0b010), true),
            [Some(Isolation::SeveralActuators(0b101)), None]
        );
    }

    #[test]
    fn exhaustive_against_the_definition() {
        // Every one of the 64 patterns: count fitting rows by the definition of Table II.
        for t in 0..8u8 {
            for q in 0..8u8 {
                let mut rows = Vec::new();
                if t == 0 && q == 0 {
                    rows.push(Isolation::None);
                }
                if is_unit(t) {
                    rows.push(Isolation::Actuator(t.trailing_zeros() as usize));
                }
                if is_unit(q) {
                    rows.push(Isolation::Sensor(q.trailing_zeros() as usize));
                }
                let exp = if rows.len() == 1 {
                    rows[0]
                } else {
                    Isolation::Unknown
                };
                assert_eq!(isolate(&bits(t), &bits(q), false), exp, "{t:03b} {q:03b}");
            }
        }
    }
}
