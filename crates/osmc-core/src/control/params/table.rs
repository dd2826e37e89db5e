//! The declarations as a front end shows them: the union over the controllers and the
//! Markdown tables of docs/controllers.md.

use super::Param;
use crate::control::registry::REGISTRY;

/// Every parameter name any controller declares, with the first declaration of each (the
/// union a front end without a chosen controller offers, e.g. the Python stubs).
pub fn all_params() -> Vec<&'static Param> {
    let mut out: Vec<&'static Param> = Vec::new();
    for r in REGISTRY {
        for p in r.params {
            if !out.iter().any(|q| q.name == p.name) {
                out.push(p);
            }
        }
    }
    out
}

/// The parameter table of docs/controllers.md: one section per controller, one row per
/// parameter (generated from the declarations; a test keeps the document equal to it).
pub fn markdown_table() -> String {
    let mut s = String::new();
    for r in REGISTRY {
        s.push_str(&format!("### `{}`\n\n{}\n\n", r.name, r.summary));
        if r.params.is_empty() {
            s.push_str("No parameters.\n\n");
            continue;
        }
        s.push_str("| parameter | shape | unit | default | bounds | what it does |\n");
        s.push_str("|---|---|---|---|---|---|\n");
        for p in r.params {
            let bounds = if p.shape.is_numeric() {
                p.bounds.describe()
            } else {
                "".into()
            };
            s.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} |\n",
                p.name,
                p.shape.describe(),
                p.unit,
                p.default.describe(),
                bounds,
                p.doc
            ));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::params::{Bounds, Default, Shape};

    #[test]
    fn bounds_admit_and_describe() {
        assert!(Bounds::POSITIVE.admits(1e-9));
        assert!(!Bounds::POSITIVE.admits(0.0));
        assert!(Bounds::NON_NEGATIVE.admits(0.0));
        assert!(!Bounds::ANY.admits(f64::NAN));
        assert_eq!(Bounds::POSITIVE.describe(), "> 0");
        assert_eq!(Bounds::NON_NEGATIVE.describe(), ">= 0");
    }

    #[test]
    fn every_declaration_is_sound() {
        for r in REGISTRY {
            for (i, p) in r.params.iter().enumerate() {
                assert!(
                    !r.params[..i].iter().any(|q| q.name == p.name),
                    "{}: {} declared twice",
                    r.name,
                    p.name
                );
                assert!(!p.doc.is_empty(), "{}: {} has no doc", r.name, p.name);
                if let Default::Number(d) = p.default {
                    assert!(
                        p.bounds.admits(d),
                        "{}: {} default out of bounds",
                        r.name,
                        p.name
                    );
                }
                if let (Shape::Choice(c), Default::Choice(d)) = (p.shape, p.default) {
                    assert!(
                        c.contains(&d),
                        "{}: {} default not a choice",
                        r.name,
                        p.name
                    );
                }
            }
            // One kind per name across controllers (a front end offers the union): numeric
            // shapes may differ in length (task or all coordinates), nothing else.
            for p in r.params {
                for q in all_params() {
                    if q.name == p.name {
                        assert!(
                            q.shape == p.shape || (q.shape.is_numeric() && p.shape.is_numeric()),
                            "{} has two kinds of shape",
                            p.name
                        );
                    }
                }
            }
        }
    }
}
