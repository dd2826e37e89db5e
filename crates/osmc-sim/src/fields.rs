//! The one list of the fields of a `/state` sample: [`FIELDS`] names what
//! [`crate::RunResult::array`] returns (and the Python `osmc.simulate` result holds);
//! docs/logs.md documents each, and a test checks the two agree.

use crate::log::StateMsg;

/// The logged fields of a `/state` sample, in the log's order.
pub const FIELDS: [&str; 18] = [
    "t",
    "q",
    "qd",
    "tau",
    "tau_ext",
    "x",
    "x_d",
    "x_set",
    "xi",
    "xi_d",
    "xi_set",
    "xdd_err",
    "xdd_curv",
    "xdd_cc",
    "energy",
    "sigma_min",
    "in_domain",
    "limits",
];

/// The values of `field` in one sample (`energy` = kinetic, potential, total; `in_domain`
/// = 1 inside the coordinate model's domain, 0 outside; `limits` = the joints beyond each
/// robot limit, then the joints saturated); `None` for an unknown name.
pub fn values(s: &StateMsg, field: &str) -> Option<Vec<f64>> {
    Some(match field {
        "t" => vec![s.t],
        "q" => s.q.clone(),
        "qd" => s.qd.clone(),
        "tau" => s.tau.clone(),
        "tau_ext" => s.tau_ext.clone(),
        "x" => s.x.clone(),
        "x_d" => s.x_d.clone(),
        "x_set" => s.x_set.clone(),
        "xi" => s.xi.clone(),
        "xi_d" => s.xi_d.clone(),
        "xi_set" => s.xi_set.clone(),
        "xdd_err" => s.xdd_err.clone(),
        "xdd_curv" => s.xdd_curv.clone(),
        "xdd_cc" => s.xdd_cc.clone(),
        "energy" => vec![s.energy.kinetic, s.energy.potential, s.energy.total],
        "sigma_min" => vec![s.sigma_min],
        "in_domain" => vec![if s.in_domain { 1.0 } else { 0.0 }],
        "limits" => s.limits.to_vec(),
        _ => return None,
    })
}

/// `field` over all samples as a row-major (samples × width) array.
pub fn array(samples: &[StateMsg], field: &str) -> Option<(usize, usize, Vec<f64>)> {
    if !FIELDS.contains(&field) {
        return None;
    }
    let width = match samples.first() {
        Some(s) => values(s, field)?.len(),
        None => 0,
    };
    let mut data = Vec::with_capacity(width * samples.len());
    for s in samples {
        data.extend(values(s, field)?);
    }
    Some((samples.len(), width, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `/state` table of docs/logs.md (the rows after "| field ") lists exactly
    /// `timestamp` and [`FIELDS`], in this order.
    #[test]
    fn docs_list_exactly_the_logged_fields() {
        let doc = include_str!("../../../docs/logs.md");
        let rows: Vec<&str> = doc
            .lines()
            .skip_while(|l| !l.starts_with("| field "))
            .skip(2)
            .take_while(|l| l.starts_with('|'))
            .filter_map(|l| l.split('`').nth(1))
            .collect();
        let mut want = vec!["timestamp"];
        want.extend(FIELDS);
        assert_eq!(
            rows, want,
            "docs/logs.md's /state table and fields::FIELDS differ"
        );
        let mut none = Vec::new();
        assert_eq!(array(&none, "q"), Some((0, 0, vec![])));
        none.clear();
        assert_eq!(array(&none, "nope"), None);
    }
}
