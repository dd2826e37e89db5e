//! URDF → [`PlanarChain`], with urdf-rs.
//!
//! Accepted: a serial chain from the root link through revolute or continuous joints
//! whose axes are ±z and whose origins have zero roll and pitch, ending in one or more
//! fixed joints to the tip link (the leaf, or the link named by the caller). Fixed joints
//! before the first revolute joint place the base. Per link, mass, centre of mass and the
//! zz inertia about the centre of mass come from `<inertial>` (rotated into the plane if
//! the inertial origin has an rpy); joint limits where given; z offsets are ignored.
//!
//! The chain's link i points from joint i to joint i+1 (or the tip), so a joint origin
//! that is not on the parent's x axis, or has a yaw, becomes a constant angle offset of
//! the [`Placement`]; a −z axis becomes an axis sign of −1. q is the URDF's joint
//! variable, unchanged.
//!
//! Refused, each with an [`OsmcError::Urdf`] naming the joint or link and the reason:
//! prismatic/floating/planar/spherical joints, branches, tilted axes, rolled or pitched
//! origins, a missing `<inertial>` on a moving link (the planar model has no massless
//! links), mass ≤ 0, an inertia that is not positive semi-definite or violates the
//! triangle inequality, non-finite numbers or numbers beyond [`MAX_URDF_MAGNITUDE`],
//! `<mimic>` joints, limits with lower > upper, fixed joints between revolute joints, mass
//! beyond the last joint, zero-length links, a root element other than `<robot>`, a
//! missing file or one that is not a regular file, XML that does not parse.

use crate::error::{OsmcError, Result};
use crate::planar::chain::{Link, Placement, PlanarChain};
use crate::robot::STANDARD_GRAVITY;
use std::collections::{HashMap, HashSet};
use std::path::Path;

pub use crate::urdf_checks::MAX_URDF_MAGNITUDE;
pub(crate) use crate::urdf_checks::{
    check_inertia, check_limits, check_not_mimic, check_root, finite,
    rate_limits as check_rate_limits,
};

/// Axes and angles closer to zero than this count as zero (URDF files carry rounded decimals).
pub const PLANARITY_TOLERANCE: f64 = 1e-9;

/// Largest URDF accepted (bytes). A planar chain of 16 joints with meshes referenced by file
/// name is a few tens of kB.
pub const MAX_URDF_BYTES: usize = 16 << 20;

/// Deepest element nesting accepted. A URDF nests `robot > link > visual > geometry > mesh`
/// (5 levels) plus a few for extensions (gazebo, transmission); the XML and URDF parsers
/// recurse per level, so a file nested thousands deep would overflow the stack.
pub const MAX_URDF_DEPTH: usize = 64;

/// Refuses a URDF that is too large or nested too deep, before any recursive parser sees
/// it. The scan skips comments, CDATA, processing instructions and the DOCTYPE, and counts
/// open minus closed tags; it does not validate (the parsers do), it only bounds.
pub(crate) fn check_size_and_depth(xml: &str) -> Result<()> {
    if xml.len() > MAX_URDF_BYTES {
        return Err(urdf_err(
            "file",
            format!(
                "{} bytes, more than the limit of {MAX_URDF_BYTES} (osmc_core::planar::urdf::MAX_URDF_BYTES)",
                xml.len()
            ),
        ));
    }
    let b = xml.as_bytes();
    let (mut i, mut depth, mut max_depth) = (0usize, 0usize, 0usize);
    let skip_to = |from: usize, end: &str| -> usize {
        xml[from..]
            .find(end)
            .map(|p| from + p + end.len())
            .unwrap_or(b.len())
    };
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &xml[i..];
        if rest.starts_with("<!--") {
            i = skip_to(i + 4, "-->");
        } else if rest.starts_with("<![CDATA[") {
            i = skip_to(i + 9, "]]>");
        } else if rest.starts_with("<?") {
            i = skip_to(i + 2, "?>");
        } else if rest.starts_with("<!") {
            i = skip_to(i + 2, ">");
        } else if rest.starts_with("</") {
            depth = depth.saturating_sub(1);
            i = skip_to(i + 2, ">");
        } else {
            // An element start: find its end, honouring quoted attribute values.
            let mut j = i + 1;
            let mut quote: Option<u8> = None;
            while j < b.len() {
                match (quote, b[j]) {
                    (Some(q), c) if c == q => quote = None,
                    (None, b'"') | (None, b'\'') => quote = Some(b[j]),
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            let self_closing = j > i + 1 && j <= b.len() && b.get(j - 1) == Some(&b'/');
            if !self_closing {
                depth += 1;
                max_depth = max_depth.max(depth);
                if max_depth > MAX_URDF_DEPTH {
                    return Err(urdf_err(
                        "file",
                        format!(
                            "elements nested more than {MAX_URDF_DEPTH} deep (osmc_core::planar::urdf::MAX_URDF_DEPTH); a URDF needs about 5"
                        ),
                    ));
                }
            }
            i = j + 1;
        }
    }
    Ok(())
}

/// Reads a URDF file; see the module documentation for what is accepted.
/// Gravity is [`STANDARD_GRAVITY`] (a URDF carries none; see [`PlanarChain::with_gravity`]).
pub fn load_urdf(path: &Path, tip: Option<&str>) -> Result<PlanarChain> {
    load_with(path, |xml| parse_urdf(xml, tip))
}

/// Reads the regular file at `path` ([`crate::files::read_regular`]: a FIFO, a device or a
/// file over [`MAX_URDF_BYTES`] is refused before it is read) and parses it
/// with `parse`; URDF errors get the path in front of the element.
pub fn load_with<T>(path: &Path, parse: impl FnOnce(&str) -> Result<T>) -> Result<T> {
    let io = |e: std::io::Error| OsmcError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let xml = crate::files::read_regular_text(
        path,
        MAX_URDF_BYTES as u64,
        "osmc_core::planar::urdf::MAX_URDF_BYTES",
    )
    .map_err(io)?;
    parse(&xml).map_err(|e| match e {
        OsmcError::Urdf { element, reason } => OsmcError::Urdf {
            element: format!("{} {element}", path.display()),
            reason,
        },
        e => e,
    })
}

/// The links by name, after checking what every URDF reader needs: unique link and joint
/// names, and every joint's parent and child link defined.
pub(crate) fn index_links(robot: &urdf_rs::Robot) -> Result<HashMap<&str, &urdf_rs::Link>> {
    let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
    for l in &robot.links {
        if links.insert(l.name.as_str(), l).is_some() {
            return Err(urdf_err(
                link_el(&l.name),
                "defined twice; link names must be unique",
            ));
        }
    }
    let mut joint_names = HashSet::new();
    for j in &robot.joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(urdf_err(
                joint_el(&j.name),
                "defined twice; joint names must be unique",
            ));
        }
        for (role, name) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains_key(name.as_str()) {
                return Err(urdf_err(
                    joint_el(&j.name),
                    format!("{role} link '{name}' does not exist"),
                ));
            }
        }
    }
    Ok(links)
}

/// A planar pose (x, y, yaw).
#[derive(Debug, Clone, Copy)]
struct Pose2 {
    x: f64,
    y: f64,
    yaw: f64,
}

impl Pose2 {
    const IDENTITY: Pose2 = Pose2 {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
    };

    fn then(self, o: Pose2) -> Pose2 {
        let (s, c) = self.yaw.sin_cos();
        Pose2 {
            x: self.x + c * o.x - s * o.y,
            y: self.y + s * o.x + c * o.y,
            yaw: self.yaw + o.yaw,
        }
    }
}

pub(crate) fn urdf_err(element: impl Into<String>, reason: impl Into<String>) -> OsmcError {
    OsmcError::Urdf {
        element: element.into(),
        reason: reason.into(),
    }
}

pub(crate) fn joint_el(name: &str) -> String {
    format!("joint '{name}'")
}

pub(crate) fn link_el(name: &str) -> String {
    format!("link '{name}'")
}

/// The planar part of a joint origin, refusing roll and pitch.
fn planar_origin(joint: &urdf_rs::Joint) -> Result<Pose2> {
    let el = joint_el(&joint.name);
    let (xyz, rpy) = (joint.origin.xyz.0, joint.origin.rpy.0);
    finite(&el, "origin xyz", &xyz)?;
    finite(&el, "origin rpy", &rpy)?;
    if rpy[0].abs() > PLANARITY_TOLERANCE || rpy[1].abs() > PLANARITY_TOLERANCE {
        return Err(urdf_err(
            el,
            format!(
                "origin has roll {} and pitch {}; a planar chain needs both 0",
                rpy[0], rpy[1]
            ),
        ));
    }
    Ok(Pose2 {
        x: xyz[0],
        y: xyz[1],
        yaw: rpy[2],
    })
}

/// A revolute joint on the chain.
struct Revolute<'a> {
    joint: &'a urdf_rs::Joint,
    origin: Pose2,
    sign: f64,
    limit: Option<(f64, f64)>,
}

/// Parses URDF text; see the module documentation.
pub fn parse_urdf(xml: &str, tip: Option<&str>) -> Result<PlanarChain> {
    check_size_and_depth(xml)?;
    // roxmltree only answers what urdf-rs cannot: whether a link has an <inertial> at all
    // (urdf-rs fills a missing one with zeros), and where XML breaks.
    let doc = roxmltree::Document::parse(xml)
        .map_err(|e| urdf_err("file", format!("XML does not parse: {e}")))?;
    check_root(&doc)?;
    let with_inertial: HashSet<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("link"))
        .filter(|n| n.children().any(|c| c.has_tag_name("inertial")))
        .filter_map(|n| n.attribute("name"))
        .collect();
    let robot = urdf_rs::read_from_string(xml)
        .map_err(|e| urdf_err("file", format!("not a valid URDF: {e}")))?;

    let links = index_links(&robot)?;
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    let mut child_links = HashSet::new();
    for j in &robot.joints {
        // Every joint of a planar chain is on its one path.
        check_limits(j)?;
        check_not_mimic(j)?;
        children.entry(j.parent.link.as_str()).or_default().push(j);
        child_links.insert(j.child.link.as_str());
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !child_links.contains(n))
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(urdf_err("file", "no root link: the joints form a loop")),
        many => {
            return Err(urdf_err(
                "file",
                format!("several root links {many:?}: not one connected chain"),
            ));
        }
    };
    if let Some(t) = tip
        && !links.contains_key(t)
    {
        return Err(urdf_err(
            link_el(t),
            "the requested tip link does not exist",
        ));
    }

    // Walk from the root: leading fixed joints, revolute joints, trailing fixed joints.
    let mut base = Pose2::IDENTITY;
    let mut revolutes: Vec<Revolute> = Vec::new();
    let mut trailing: Vec<&urdf_rs::Joint> = Vec::new();
    let mut tip_pose = Pose2::IDENTITY;
    let mut cur = root;
    let mut visited = HashSet::new();
    loop {
        if tip == Some(cur) || !visited.insert(cur) {
            break;
        }
        let kids = children.get(cur).map(Vec::as_slice).unwrap_or(&[]);
        let joint = match kids {
            [] => break,
            [j] => *j,
            many => {
                let names: Vec<&str> = many.iter().map(|j| j.name.as_str()).collect();
                return Err(urdf_err(
                    link_el(cur),
                    format!("branches into joints {names:?}; only serial chains are supported"),
                ));
            }
        };
        let el = joint_el(&joint.name);
        let origin = planar_origin(joint)?;
        use urdf_rs::JointType as T;
        match joint.joint_type {
            T::Revolute | T::Continuous => {
                if let Some(f) = trailing.first() {
                    return Err(urdf_err(
                        joint_el(&f.name),
                        format!(
                            "fixed joint between revolute joints (before '{}') is not supported",
                            joint.name
                        ),
                    ));
                }
                let a = joint.axis.xyz.0;
                finite(&el, "axis", &a)?;
                let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if norm == 0.0
                    || a[0].abs() > PLANARITY_TOLERANCE * norm
                    || a[1].abs() > PLANARITY_TOLERANCE * norm
                {
                    return Err(urdf_err(
                        el,
                        format!(
                            "axis ({}, {}, {}) is tilted; only ±z axes keep the chain planar",
                            a[0], a[1], a[2]
                        ),
                    ));
                }
                let limit = if joint.joint_type == T::Revolute {
                    let (lo, hi) = (joint.limit.lower, joint.limit.upper);
                    if lo.is_nan() || hi.is_nan() {
                        return Err(urdf_err(el, "limit holds NaN"));
                    }
                    (lo.is_finite() && hi.is_finite() && lo < hi).then_some((lo, hi))
                } else {
                    None
                };
                revolutes.push(Revolute {
                    joint,
                    origin,
                    sign: a[2].signum(),
                    limit,
                });
            }
            T::Fixed => {
                if revolutes.is_empty() {
                    base = base.then(origin);
                } else {
                    trailing.push(joint);
                    tip_pose = tip_pose.then(origin);
                }
            }
            ref other => {
                return Err(urdf_err(
                    el,
                    format!(
                        "is a {} joint; only revolute, continuous and fixed joints are supported",
                        format!("{other:?}").to_lowercase()
                    ),
                ));
            }
        }
        cur = joint.child.link.as_str();
    }
    if let Some(t) = tip
        && t != cur
    {
        return Err(urdf_err(
            link_el(t),
            format!("is not on the chain from the root link '{root}' (it ends at '{cur}')"),
        ));
    }
    let Some(last) = revolutes.last() else {
        return Err(urdf_err(
            "file",
            format!("no revolute or continuous joint on the chain from the root link '{root}'"),
        ));
    };
    if trailing.is_empty() {
        return Err(urdf_err(
            joint_el(&last.joint.name),
            format!(
                "is the last joint, so link '{}' has no defined length; end the chain with a \
                 fixed joint to a tip link",
                last.joint.child.link
            ),
        ));
    }
    for f in &trailing {
        let name = f.child.link.as_str();
        let mass = links[name].inertial.mass.value;
        if with_inertial.contains(name) && mass != 0.0 {
            return Err(urdf_err(
                link_el(name),
                format!(
                    "beyond the last joint carries mass {mass}; merge it into link '{}'",
                    last.joint.child.link
                ),
            ));
        }
    }

    // Link vectors dᵢ (frame of link i) towards the next joint or the tip.
    let n = revolutes.len();
    let mut chain_links = Vec::with_capacity(n);
    let mut gammas = Vec::with_capacity(n);
    for (i, r) in revolutes.iter().enumerate() {
        let lname = r.joint.child.link.as_str();
        let lel = link_el(lname);
        let (d, next_joint) = match revolutes.get(i + 1) {
            Some(next) => (next.origin, next.joint.name.as_str()),
            None => (tip_pose, trailing[0].name.as_str()),
        };
        let length = d.x.hypot(d.y);
        if length <= PLANARITY_TOLERANCE {
            return Err(urdf_err(
                joint_el(next_joint),
                format!(
                    "coincides with joint '{}' in the plane: link '{lname}' has zero length",
                    r.joint.name
                ),
            ));
        }
        let gamma = d.y.atan2(d.x);
        if !with_inertial.contains(lname) {
            return Err(urdf_err(
                lel,
                "has no <inertial>; a moving link needs mass and inertia",
            ));
        }
        let inertial = &links[lname].inertial;
        let mass = inertial.mass.value;
        finite(&lel, "mass", &[mass])?;
        if mass <= 0.0 {
            return Err(urdf_err(lel, format!("mass {mass} must be > 0")));
        }
        let (xyz, rpy) = (inertial.origin.xyz.0, inertial.origin.rpy.0);
        let ii = &inertial.inertia;
        finite(
            &lel,
            "inertial origin",
            &[xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]],
        )?;
        finite(
            &lel,
            "inertia",
            &[ii.ixx, ii.ixy, ii.ixz, ii.iyy, ii.iyz, ii.izz],
        )?;
        check_inertia(&lel, mass, ii)?;
        // zz entry of R I Rᵀ: only the third row of R = Rz Ry Rx matters.
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let r3 = [-sp, cp * sr, cp * cr];
        let im = [
            [ii.ixx, ii.ixy, ii.ixz],
            [ii.ixy, ii.iyy, ii.iyz],
            [ii.ixz, ii.iyz, ii.izz],
        ];
        let izz: f64 = (0..3)
            .map(|a| (0..3).map(|b| r3[a] * im[a][b] * r3[b]).sum::<f64>())
            .sum();
        if izz < 0.0 {
            return Err(urdf_err(
                lel,
                format!("inertia about z is {izz}, must be >= 0"),
            ));
        }
        let (sg, cg) = gamma.sin_cos();
        chain_links.push(Link {
            length,
            mass,
            com: [cg * xyz[0] + sg * xyz[1], -sg * xyz[0] + cg * xyz[1]],
            inertia: izz,
        });
        gammas.push(gamma);
    }
    let first = base.then(revolutes[0].origin);
    let offsets: Vec<f64> = (0..n)
        .map(|i| match i {
            0 => first.yaw + gammas[0],
            _ => revolutes[i].origin.yaw + gammas[i] - gammas[i - 1],
        })
        .collect();
    let placement = Placement {
        base: [first.x, first.y],
        offsets,
        signs: revolutes.iter().map(|r| r.sign).collect(),
        phi_offset: tip_pose.yaw - gammas[n - 1],
    };
    let names = revolutes.iter().map(|r| r.joint.name.clone()).collect();
    let limits = revolutes.iter().map(|r| r.limit).collect();
    let rates = revolutes
        .iter()
        .map(|r| check_rate_limits(r.joint))
        .collect::<Result<Vec<_>>>()?;
    PlanarChain::new(chain_links, STANDARD_GRAVITY)?
        .with_placement(placement)?
        .with_joint_info(names, limits)?
        .with_rate_limits(
            rates.iter().map(|r| r.0).collect(),
            rates.iter().map(|r| r.1).collect(),
            vec![crate::limits::data_sheet_effort_rate(&robot.name); n],
        )
}
