//! Reading and checking a URDF file into a link model.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::{ModelError, FLEXLINK_NS};
use crate::plant::model::{BeamProperties, Body, BoxVisual, ElasticJoint, HubJoint, LinkModel, MassProps};

/// Reads and checks a URDF file.
pub fn load_urdf(path: &Path) -> Result<LinkModel, ModelError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io { file: file.clone(), source })?;
    parse_urdf(&text, &file)
}

struct Extras {
    springs: BTreeMap<String, (f64, f64)>,
    beam: Option<BeamProperties>,
    with_inertial: BTreeSet<String>,
}

fn invalid(file: &str, element: impl Into<String>, reason: impl Into<String>) -> ModelError {
    ModelError::Invalid { file: file.to_string(), element: element.into(), reason: reason.into() }
}

fn read_extras(doc: &roxmltree::Document, file: &str) -> Result<Extras, ModelError> {
    let mut springs = BTreeMap::new();
    let mut beam = None;
    let mut with_inertial = BTreeSet::new();
    let num = |node: roxmltree::Node, element: &str, what: &str, text: &str| -> Result<f64, ModelError> {
        let pos = doc.text_pos_at(node.range().start);
        text.trim()
            .parse::<f64>()
            .map_err(|_| invalid(file, element, format!("{what} {text:?} (line {}) is not a number", pos.row)))
    };
    for node in doc.root_element().children().filter(|n| n.is_element()) {
        let tag = node.tag_name();
        if tag.name() == "gazebo" && tag.namespace().is_none() {
            let Some(reference) = node.attribute("reference") else {
                continue;
            };
            let element = format!("gazebo reference=\"{reference}\"");
            let mut k = None;
            let mut r = 0.0;
            for c in node.children().filter(|n| n.is_element()) {
                match c.tag_name().name() {
                    "springStiffness" => k = Some(num(c, &element, "springStiffness", c.text().unwrap_or(""))?),
                    "springReference" => r = num(c, &element, "springReference", c.text().unwrap_or(""))?,
                    _ => {}
                }
            }
            if let Some(k) = k {
                springs.insert(reference.to_string(), (k, r));
            }
        } else if tag.name() == "beam" && tag.namespace() == Some(FLEXLINK_NS) {
            let mut p = BeamProperties::default_device();
            let mut vals = p.fields().map(|(k, _)| (k, None::<f64>));
            for (k, v) in vals.iter_mut() {
                if let Some(a) = node.attribute(*k) {
                    *v = Some(num(node, "flexlink:beam", k, a)?);
                }
            }
            let get = |name: &str| -> Result<f64, ModelError> {
                vals.iter()
                    .find(|(k, _)| *k == name)
                    .and_then(|(_, v)| *v)
                    .ok_or_else(|| invalid(file, "flexlink:beam", format!("attribute `{name}` is missing")))
            };
            p.length_m = get("length_m")?;
            p.width_m = get("width_m")?;
            p.thickness_m = get("thickness_m")?;
            p.density_kgpm3 = get("density_kgpm3")?;
            p.youngs_modulus_pa = get("youngs_modulus_pa")?;
            p.hub_inertia_kgm2 = get("hub_inertia_kgm2")?;
            p.tip_mass_kg = get("tip_mass_kg").unwrap_or(0.0);
            p.tip_inertia_kgm2 = get("tip_inertia_kgm2").unwrap_or(0.0);
            for (k, v) in p.fields() {
                if !v.is_finite() || v < 0.0 {
                    return Err(invalid(file, "flexlink:beam", format!("`{k}` = {v} must be finite and >= 0")));
                }
            }
            beam = Some(p);
        } else if tag.name() == "link" && node.children().any(|c| c.is_element() && c.tag_name().name() == "inertial") {
            with_inertial.insert(node.attribute("name").unwrap_or("").to_string());
        }
    }
    Ok(Extras { springs, beam, with_inertial })
}

fn iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, pi, ya))
}

/// The largest magnitude any number of a link model may have (kg, m, kg m^2, N m/rad, N m s/rad):
/// far beyond any bench-top link, and small enough that the model's products stay finite.
const MAX_MAGNITUDE: f64 = 1e6;

fn check_finite(file: &str, element: &str, what: &str, vals: &[f64]) -> Result<(), ModelError> {
    if !vals.iter().all(|v| v.is_finite()) {
        Err(invalid(file, element, format!("{what} has a non-finite number: {vals:?}")))
    } else if vals.iter().any(|v| v.abs() > MAX_MAGNITUDE) {
        Err(invalid(file, element, format!("{what} has a number beyond +-{MAX_MAGNITUDE:e}: {vals:?}")))
    } else {
        Ok(())
    }
}

fn is_movable(t: &urdf_rs::JointType) -> bool {
    matches!(t, urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous)
}

/// Parses and checks URDF text; `file` names the source in errors.
pub fn parse_urdf(text: &str, file: &str) -> Result<LinkModel, ModelError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let pos = e.pos();
        ModelError::Xml { file: file.to_string(), line: pos.row, column: pos.col, reason: e.to_string() }
    })?;
    if doc.root_element().tag_name().name() != "robot" {
        return Err(invalid(file, doc.root_element().tag_name().name(), "the root element must be <robot>"));
    }
    let extras = read_extras(&doc, file)?;
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| ModelError::Urdf { file: file.to_string(), reason: e.to_string() })?;
    let chain = serial_chain(&robot, file)?;
    let walked = walk_chain(&robot, &chain, &extras, file)?;
    let model = walked.into_plane_frame(robot.name.clone(), extras.beam, file)?;
    // Each number in range does not make the whole well posed: masses 1e12 apart give a mass
    // matrix no factorisation can use.
    let lumped = crate::plant::lumped::LumpedModel::from_model(&model);
    if lumped.mass.clone().cholesky().is_none() {
        return Err(invalid(
            file,
            "robot",
            "the link's mass matrix is not positive definite (masses or inertias too far apart to model)",
        ));
    }
    Ok(model)
}

/// The joints of the one serial chain, from the root outwards: every link a child of at most one
/// joint and the parent of at most one, every joint naming links the file defines, one root.
fn serial_chain<'a>(robot: &'a urdf_rs::Robot, file: &str) -> Result<Vec<&'a urdf_rs::Joint>, ModelError> {
    // The tree: every link a child of at most one joint, every link the parent of at most one.
    let links: BTreeMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut child_of: BTreeMap<&str, &urdf_rs::Joint> = BTreeMap::new();
    let mut leaving: BTreeMap<&str, Vec<&urdf_rs::Joint>> = BTreeMap::new();
    for j in &robot.joints {
        let element = format!("joint \"{}\"", j.name);
        for l in [&j.parent.link, &j.child.link] {
            if !links.contains_key(l.as_str()) {
                return Err(invalid(file, &element, format!("names link \"{l}\", which the file does not define")));
            }
        }
        if child_of.insert(j.child.link.as_str(), j).is_some() {
            return Err(invalid(file, &element, format!("link \"{}\" has two parent joints", j.child.link)));
        }
        leaving.entry(j.parent.link.as_str()).or_default().push(j);
    }
    for (l, js) in &leaving {
        if js.len() > 1 {
            let names: Vec<&str> = js.iter().map(|j| j.name.as_str()).collect();
            return Err(invalid(
                file,
                format!("link \"{l}\""),
                format!(
                    "the tree branches here (joints {}): flexlink simulates a single serial chain",
                    names.join(", ")
                ),
            ));
        }
    }
    let roots: Vec<&str> = links.keys().copied().filter(|l| !child_of.contains_key(l)).collect();
    if roots.len() != 1 {
        return Err(invalid(
            file,
            "robot",
            format!("needs exactly one root link, found {}: {}", roots.len(), roots.join(", ")),
        ));
    }

    let mut chain = Vec::new();
    let mut cur = roots[0];
    while let Some(j) = leaving.get(cur).map(|v| v[0]) {
        chain.push(j);
        cur = j.child.link.as_str();
    }
    Ok(chain)
}

/// A body as the walk finds it, in the URDF's world frame.
struct RawBody {
    name: String,
    mass: MassProps,
    visuals: Vec<BoxVisual>,
}

/// The chain walked from the root with every joint at zero, in the URDF's world frame.
struct Walked {
    hub: HubJoint,
    /// The hub joint's position and axis.
    hub_pos: Vector3<f64>,
    hub_axis: Vector3<f64>,
    bodies: Vec<RawBody>,
    elastic: Vec<ElasticJoint>,
    /// The last massless frame fixed to the last body, if any.
    tip: Option<Vector3<f64>>,
}

/// Mass properties of a link in the world frame, `None` if it has no `<inertial>`.
fn body_mass(
    link: &urdf_rs::Link,
    world_from_link: &Isometry3<f64>,
    extras: &Extras,
    file: &str,
) -> Result<Option<MassProps>, ModelError> {
    let element = format!("link \"{}\"", link.name);
    if !extras.with_inertial.contains(&link.name) {
        return Ok(None);
    }
    let inl = &link.inertial;
    let i = &inl.inertia;
    check_finite(file, &element, "<inertial>", &[inl.mass.value, i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz])?;
    check_finite(file, &element, "<inertial><origin>", &[inl.origin.xyz.0, inl.origin.rpy.0].concat())?;
    if inl.mass.value <= 0.0 {
        return Err(invalid(file, &element, format!("mass {} kg must be > 0", inl.mass.value)));
    }
    let t = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    // Sylvester: all leading principal minors positive.
    let m1 = t[(0, 0)];
    let m2 = t[(0, 0)] * t[(1, 1)] - t[(0, 1)] * t[(1, 0)];
    if !(m1 > 0.0 && m2 > 0.0 && t.determinant() > 0.0) {
        return Err(invalid(
            file,
            &element,
            format!("inertia tensor {:?} is not positive definite", [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz]),
        ));
    }
    let world_from_inertial = world_from_link * iso(&inl.origin);
    let r = world_from_inertial.rotation.to_rotation_matrix();
    let tw = r.matrix() * t * r.matrix().transpose();
    let c = world_from_inertial.translation.vector;
    let mut inertia = [[0.0; 3]; 3];
    for (a, row) in inertia.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = tw[(a, b)];
        }
    }
    Ok(Some(MassProps { mass_kg: inl.mass.value, com_m: [c.x, c.y, c.z], inertia_kgm2: inertia }))
}

/// The box visuals of a link, in the world frame.
fn boxes(link: &urdf_rs::Link, world_from_link: &Isometry3<f64>) -> Vec<BoxVisual> {
    link.visual
        .iter()
        .filter_map(|v| match &v.geometry {
            urdf_rs::Geometry::Box { size } => {
                let c = (world_from_link * iso(&v.origin)).translation.vector;
                Some(BoxVisual { center_m: [c.x, c.y, c.z], size_m: size.0 })
            }
            _ => None,
        })
        .collect()
}

/// A movable joint after the hub, as the walk found it.
struct Movable<'a> {
    joint: &'a urdf_rs::Joint,
    /// How errors name it.
    element: &'a str,
    /// Its position at rest (world frame).
    position: Vector3<f64>,
    /// Its axis (world frame, unit).
    axis: Vector3<f64>,
    /// Its damping (N m s/rad).
    damping: f64,
}

/// An elastic joint: it turns about the hub's axis, in the same sense, and carries a spring.
fn elastic_joint(
    m: &Movable,
    hub_axis: &Vector3<f64>,
    extras: &Extras,
    file: &str,
) -> Result<ElasticJoint, ModelError> {
    let (aw, element) = (m.axis, m.element);
    if aw.cross(hub_axis).norm() > 1e-9 || aw.dot(hub_axis) < 0.0 {
        return Err(invalid(
            file,
            element,
            format!(
                "turns about {:?}, the hub about {:?}: every joint must turn about one common axis, in the same sense",
                aw.as_slice(),
                hub_axis.as_slice()
            ),
        ));
    }
    let Some(&(k, r)) = extras.springs.get(&m.joint.name) else {
        return Err(invalid(
            file,
            element,
            "elastic joint has no spring: add <gazebo reference=\"...\"><springStiffness>",
        ));
    };
    check_finite(file, element, "springStiffness/springReference", &[k, r])?;
    if k < 0.0 {
        return Err(invalid(file, element, format!("spring stiffness {k} N m/rad must be >= 0")));
    }
    let pos = m.position;
    Ok(ElasticJoint {
        name: m.joint.name.clone(),
        position_m: [pos.x, pos.y, pos.z],
        stiffness_nm_per_rad: k,
        damping_nms_per_rad: m.damping,
        spring_reference_rad: r,
    })
}

/// Walks the chain, composing rest poses (all joint angles zero): the first movable joint is the
/// hub, every later one elastic (a spring, the hub's axis); fixed joints merge their link into the
/// body before them.
fn walk_chain(
    robot: &urdf_rs::Robot,
    chain: &[&urdf_rs::Joint],
    extras: &Extras,
    file: &str,
) -> Result<Walked, ModelError> {
    let links: BTreeMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut world_from_cur = Isometry3::identity();
    let mut hub: Option<(HubJoint, Vector3<f64>)> = None;
    let mut bodies: Vec<RawBody> = Vec::new();
    let mut elastic: Vec<ElasticJoint> = Vec::new();
    let mut tip: Option<Vector3<f64>> = None;
    let mut hub_axis = Vector3::z();
    for &j in chain {
        let element = format!("joint \"{}\"", j.name);
        check_finite(file, &element, "<origin>", &[j.origin.xyz.0, j.origin.rpy.0].concat())?;
        check_finite(file, &element, "<axis>", &j.axis.xyz.0)?;
        let world_from_child = world_from_cur * iso(&j.origin);
        let child = links[j.child.link.as_str()];
        let damping = j.dynamics.as_ref().map_or(0.0, |d| d.damping);
        check_finite(file, &element, "<dynamics damping>", &[damping])?;
        if damping < 0.0 {
            return Err(invalid(file, &element, format!("damping {damping} N m s/rad must be >= 0")));
        }
        if is_movable(&j.joint_type) {
            let a = Vector3::from(j.axis.xyz.0);
            if a.norm() == 0.0 {
                return Err(invalid(file, &element, "<axis> is the zero vector"));
            }
            let aw = world_from_child.rotation * a.normalize();
            let pos = world_from_child.translation.vector;
            if hub.is_none() {
                hub_axis = aw;
                hub = Some((HubJoint { name: j.name.clone(), damping_nms_per_rad: damping }, pos));
                if extras.springs.contains_key(&j.name) {
                    return Err(invalid(
                        file,
                        &element,
                        "the hub joint has a spring; the hub is driven, its only elasticity is in the link",
                    ));
                }
            } else {
                let joint = Movable { joint: j, element: &element, position: pos, axis: aw, damping };
                elastic.push(elastic_joint(&joint, &hub_axis, extras, file)?);
            }
            let mass = body_mass(child, &world_from_child, extras, file)?.ok_or_else(|| {
                invalid(
                    file,
                    format!("link \"{}\"", child.name),
                    "a moving link needs an <inertial> with a positive mass",
                )
            })?;
            bodies.push(RawBody { name: child.name.clone(), mass, visuals: boxes(child, &world_from_child) });
            tip = None;
        } else if matches!(j.joint_type, urdf_rs::JointType::Fixed) {
            if let Some(body) = bodies.last_mut() {
                // Rigidly attached: its mass belongs to the body it is fixed to; a massless frame
                // is a candidate tip point.
                match body_mass(child, &world_from_child, extras, file)? {
                    Some(m) => body.mass = body.mass.combine(&m),
                    None => tip = Some(world_from_child.translation.vector),
                }
                body.visuals.extend(boxes(child, &world_from_child));
            }
        } else {
            return Err(invalid(
                file,
                &element,
                format!("type {:?}: only revolute, continuous and fixed joints can be simulated", j.joint_type),
            ));
        }
        world_from_cur = world_from_child;
    }
    let Some((hub, hub_pos)) = hub else {
        return Err(invalid(file, "robot", "no revolute or continuous joint: there is no hub"));
    };
    if elastic.is_empty() {
        return Err(invalid(file, "robot", "no elastic joint after the hub: the link must have at least one spring"));
    }

    Ok(Walked { hub, hub_pos, hub_axis, bodies, elastic, tip })
}

impl Walked {
    /// The model in the plane frame: hub joint at the origin, common axis along +z.
    fn into_plane_frame(self, name: String, beam: Option<BeamProperties>, file: &str) -> Result<LinkModel, ModelError> {
        let Walked { hub, hub_pos, hub_axis, bodies, elastic, tip } = self;
        let to_z = UnitQuaternion::rotation_between(&hub_axis, &Vector3::z())
            .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
        let rp: Rotation3<f64> = to_z.to_rotation_matrix();
        let plane = |v: Vector3<f64>| -> [f64; 3] {
            let p = rp * Point3::from(v - hub_pos);
            [p.x, p.y, p.z]
        };
        let tip_m = match (tip, &beam) {
            (Some(t), _) => plane(t),
            (None, Some(b)) => [b.length_m, 0.0, 0.0],
            (None, None) => return Err(invalid(
                file,
                "robot",
                "no tip point: add a fixed joint to a link without <inertial> at the tip, or a <flexlink:beam> element",
            )),
        };
        let bodies = bodies
            .into_iter()
            .map(|b| {
                let r = rp.matrix();
                let i = Matrix3::from_fn(|a, c| b.mass.inertia_kgm2[a][c]);
                let ip = r * i * r.transpose();
                let mut inertia = [[0.0; 3]; 3];
                for (a, row) in inertia.iter_mut().enumerate() {
                    for (c, v) in row.iter_mut().enumerate() {
                        *v = ip[(a, c)];
                    }
                }
                Body {
                    name: b.name,
                    mass: MassProps {
                        mass_kg: b.mass.mass_kg,
                        com_m: plane(Vector3::from(b.mass.com_m)),
                        inertia_kgm2: inertia,
                    },
                    visuals: b
                        .visuals
                        .into_iter()
                        .map(|v| BoxVisual { center_m: plane(Vector3::from(v.center_m)), size_m: v.size_m })
                        .collect(),
                }
            })
            .collect();
        let elastic = elastic
            .into_iter()
            .map(|mut j| {
                j.position_m = plane(Vector3::from(j.position_m));
                j
            })
            .collect();
        Ok(LinkModel { name, hub_joint: hub, bodies, elastic, tip_m, beam })
    }
}
