//! Joint numbers as users write them — 1..=n, as the thesis's q₁…qₙ and a URDF's joint
//! names (panda_joint1…panda_joint7) count — turned into the 0-based indices the algorithms
//! take. A scenario's `coordinates.joints` and `[controller] joints` and every `joints=`
//! argument in Python go through [`joint_indices`], so they accept and refuse the same lists
//! with the same message.

use crate::error::{OsmcError, Result};

/// The 0-based indices of the joint numbers `numbers` (each in 1..=n, none twice) of a robot
/// with `n` joints. A refusal is [`OsmcError::InvalidParameter`] naming `what[k]`, the
/// number and n.
pub fn joint_indices(what: &str, numbers: &[i64], n: usize) -> Result<Vec<usize>> {
    let mut out = Vec::with_capacity(numbers.len());
    for (k, &j) in numbers.iter().enumerate() {
        let invalid = |reason: String| OsmcError::InvalidParameter {
            what: what.to_string(),
            index: k,
            value: j as f64,
            reason,
        };
        let Some(index) = usize::try_from(j)
            .ok()
            .filter(|&i| (1..=n).contains(&i))
            .map(|i| i - 1)
        else {
            return Err(invalid(format!(
                "not a joint number in 1..={n} (joints are numbered from 1, as q1..q{n})"
            )));
        };
        if let Some(p) = numbers[..k].iter().position(|&i| i == j) {
            return Err(invalid(format!(
                "joint {j} is listed twice (also at {what}[{p}])"
            )));
        }
        out.push(index);
    }
    Ok(out)
}

/// The joint numbers (1..=n) of 0-based indices: what a message or a repr shows.
pub fn joint_numbers(indices: &[usize]) -> Vec<usize> {
    indices.iter().map(|i| i + 1).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_become_indices_and_bad_ones_are_named() {
        assert_eq!(joint_indices("joints", &[3, 1, 7], 7), Ok(vec![2, 0, 6]));
        assert_eq!(joint_numbers(&[2, 0, 6]), vec![3, 1, 7]);
        assert_eq!(joint_indices("joints", &[], 3), Ok(vec![]));
        for (numbers, k, words) in [
            (
                &[0_i64][..],
                0,
                "joints[0] = 0 is invalid: not a joint number in 1..=7",
            ),
            (
                &[2, 8],
                1,
                "joints[1] = 8 is invalid: not a joint number in 1..=7",
            ),
            (&[-1], 0, "joints[0] = -1 is invalid"),
            (&[2, 4, 2], 2, "joint 2 is listed twice (also at joints[0])"),
        ] {
            let e = joint_indices("joints", numbers, 7).expect_err("refused");
            assert!(
                matches!(e, OsmcError::InvalidParameter { index, .. } if index == k),
                "{e:?}"
            );
            assert!(e.to_string().contains(words), "{e}");
        }
    }
}
