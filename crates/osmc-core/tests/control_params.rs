//! The declared controller parameters: resolution (broadcast, parts, bounds, defaults, joint
//! lists, unknown names with the controllers that take them) and the generated table of
//! docs/controllers.md.

use osmc_core::control::params::{self, Context, ControllerSpec, RawValue};
use osmc_core::control::{self, REGISTRY, registration};
use osmc_core::coords::Coordinates;
use osmc_core::{PlanarChain, Task};

fn task(s: &str) -> Task {
    Task::parse(s).expect("task")
}

#[test]
fn broadcast_parts_and_defaults() {
    let reg = registration("augmented_impedance").expect("registered");
    // n = 3, task "x": stiffness of 3 entries, task first.
    let spec = ControllerSpec::new(task("x")).with("stiffness", 50.0);
    let p = params::resolve(reg, 3, &spec, Context::default()).expect("resolves");
    assert_eq!(p.numbers(&params::STIFFNESS).expect("k"), &[50.0; 3]);
    assert_eq!(
        p.numbers(&params::DAMPING_RATIO).expect("zeta"),
        &[params::DEFAULT_DAMPING_RATIO; 3]
    );
    assert_eq!(
        p.choice(&control::augmented::DAMPING_DESIGN)
            .expect("design"),
        control::DampingStructure::DEFAULT.name()
    );
    // The two parts of a per-coordinate parameter.
    let spec = ControllerSpec::new(task("x"))
        .with("stiffness_x", 50.0)
        .with("stiffness_xi", vec![5.0, 6.0]);
    let p = params::resolve(reg, 3, &spec, Context::default()).expect("resolves");
    assert_eq!(p.numbers(&params::STIFFNESS).expect("k"), &[50.0, 5.0, 6.0]);
    // Whole and part together are refused, naming the part.
    let spec = ControllerSpec::new(task("x"))
        .with("stiffness", 50.0)
        .with("stiffness_xi", 5.0);
    let e = params::resolve(reg, 3, &spec, Context::default()).expect_err("both");
    assert_eq!(e.key, "stiffness_xi");
}

#[test]
fn refusals_name_the_parameter() {
    let reg = registration("augmented_impedance").expect("registered");
    let cases: Vec<(ControllerSpec, &str, &str)> = vec![
        (ControllerSpec::new(task("x")), "stiffness", "needs it"),
        (
            ControllerSpec::new(task("x")).with("stiffness", vec![1.0, 2.0]),
            "stiffness",
            "expected 3",
        ),
        (
            ControllerSpec::new(task("x")).with("stiffness", -1.0),
            "stiffness",
            ">= 0",
        ),
        (
            ControllerSpec::new(task("x")).with("stiffness", f64::NAN),
            "stiffness",
            "not finite",
        ),
        (
            ControllerSpec::new(task("x"))
                .with("stiffness", 1.0)
                .with("damping_design", "sideways"),
            "damping_design",
            "augmented, independent",
        ),
        (
            ControllerSpec::new(task("x"))
                .with("stiffness", 1.0)
                .with("projection", "on"),
            "projection",
            "projected_osmc",
        ),
        (
            ControllerSpec::new(task("x"))
                .with("stiffness", 1.0)
                .with("zeta", 1.0),
            "zeta",
            "no controller takes it",
        ),
        (
            ControllerSpec::new(task("x"))
                .with("stiffness", 1.0)
                .with("singular_threshold", 0.0),
            "singular_threshold",
            "> 0",
        ),
        (
            ControllerSpec::new(task("x"))
                .with("stiffness", 1.0)
                .with("compensate_velocity", 1.0),
            "compensate_velocity",
            "expected bool",
        ),
    ];
    for (spec, key, says) in cases {
        let e = params::resolve(reg, 3, &spec, Context::default()).expect_err(key);
        assert_eq!(e.key, key);
        let msg = e.into_error().to_string();
        assert!(msg.starts_with(key), "{msg}");
        assert!(msg.contains(says), "{key}: {msg}");
    }
}

#[test]
fn joint_lists_and_the_initial_configuration() {
    let reg = registration("nullspace").expect("registered");
    let spec = ControllerSpec::new(task("x"))
        .with("stiffness", 5.0)
        .with("joints", vec![1usize, 1]);
    let e = params::resolve(reg, 3, &spec, Context::default()).expect_err("twice");
    assert!(e.into_error().to_string().contains("twice"));
    let spec = ControllerSpec::new(task("x"))
        .with("stiffness", 5.0)
        .with("joints", vec![3usize]);
    let e = params::resolve(reg, 3, &spec, Context::default()).expect_err("n = 3");
    assert!(e.into_error().to_string().contains("not a joint"));
    // joint_gains_at defaults to the front end's initial configuration.
    let spec = ControllerSpec::new(task("x")).with("stiffness", 5.0);
    let q0 = [0.1, 0.2, 0.3];
    let ctx = Context {
        initial_configuration: Some(&q0),
    };
    let p = params::resolve(reg, 3, &spec, ctx).expect("resolves");
    assert_eq!(
        p.numbers_opt(&control::nullspace::JOINT_GAINS_AT)
            .expect("declared"),
        Some(&q0[..])
    );
    let p = params::resolve(reg, 3, &spec, Context::default()).expect("resolves");
    assert_eq!(
        p.numbers_opt(&control::nullspace::JOINT_GAINS_AT)
            .expect("declared"),
        None
    );
}

/// Every registered controller builds from its declared parameters alone (required ones
/// given), and a parameter it does not declare is refused by every build.
#[test]
fn every_controller_builds_from_its_declaration() {
    let chain = PlanarChain::thesis(3).expect("chain");
    let coords = Coordinates::analytic("joint_subset", &chain, Some(&[1, 2])).expect("coords");
    for reg in REGISTRY {
        let mut spec = ControllerSpec::new(task("x"));
        for p in reg.params {
            if p.default == params::Default::Required {
                spec.set(p.name, RawValue::Number(10.0));
            }
        }
        if reg.name == "nullspace" {
            spec.set("joint_gains_at", vec![0.3, 0.6, 0.4]);
        }
        let ctl = control::build(reg.name, &chain, Some(&coords), &spec)
            .unwrap_or_else(|e| panic!("{}: {e}", reg.name));
        assert_eq!(ctl.name(), reg.name);
        spec.set("not_a_parameter", 1.0);
        let e = control::build(reg.name, &chain, Some(&coords), &spec).expect_err("unknown");
        assert!(e.to_string().starts_with("not_a_parameter"), "{e}");
    }
}

/// Checks that the text between `begin` and `end` in `path` (relative to the repository)
/// is `generated`; with `OSMC_BLESS` set, writes it there instead.
fn generated_section(path: &str, begin: &str, end: &str, generated: &str) {
    let path = format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(&path).expect("generated file");
    let a = doc.find(begin).expect("begin marker") + begin.len();
    let b = a + doc[a..].find(end).expect("end marker");
    if doc[a..b] != *generated {
        if std::env::var_os("OSMC_BLESS").is_some() {
            let new = format!("{}{generated}{}", &doc[..a], &doc[b..]);
            std::fs::write(&path, new).expect("write");
            return;
        }
        panic!(
            "{path} is not what the declarations generate; run \
             OSMC_BLESS=1 cargo test -p osmc-core --test suite control_params"
        );
    }
}

/// docs/controllers.md holds the table generated from the declarations.
#[test]
fn docs_table_is_generated_from_the_declarations() {
    generated_section(
        "docs/controllers.md",
        "<!-- parameters:begin -->\n",
        "<!-- parameters:end -->",
        &params::markdown_table(),
    );
}

/// The `.pyi` stub of `osmc.Controller` lists every declared parameter (and the `_x`/`_xi`
/// parts of the per-coordinate ones) as a keyword-only argument of its type.
#[test]
fn python_stub_is_generated_from_the_declarations() {
    use osmc_core::control::params::Shape;
    let mut s = String::new();
    for p in params::all_params() {
        let ty = match p.shape {
            Shape::Scalar => "float",
            Shape::Task | Shape::Coordinates => "_Gain",
            Shape::Joints => "_Gain",
            Shape::Flag => "bool",
            Shape::Choice(_) => "str",
            Shape::JointList => "Sequence[int]",
        };
        s.push_str(&format!("        {}: {ty} | None = None,\n", p.name));
        if p.shape == Shape::Coordinates {
            for part in ["_x", "_xi"] {
                s.push_str(&format!("        {}{part}: {ty} | None = None,\n", p.name));
            }
        }
    }
    generated_section(
        "crates/osmc-py/python/osmc/_osmc.pyi",
        "control_params\n",
        "        # </parameters>",
        &s,
    );
}
